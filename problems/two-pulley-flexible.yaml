# yaml-language-server: $schema=../tpsopt/schemas/problem.schema.json
# Two pulleys per phalanx: an annular A-pulley and a flexible C-pulley on each of the proximal and
# middle phalanges (the paper's CD~-CD~-C family), with free positions and C-pulley heights.
# Maximise the ROF at 8 N with bowstringing at most 9 mm and pulley stress at most 2.5 MPa.
name: two-pulley-flexible
pulleys:
  - {name: A2, phalanx: proximal, at: {free: [2.5, 30.0], start: 21.0}}
  - {name: C1, phalanx: proximal, at: {free: [25.0, 39.5], start: 35.8}, kind: flexible,
     height_mm: {free: [0.5, 4.5], start: 2.0}}
  - {name: A4, phalanx: middle, at: {free: [2.5, 18.0], start: 13.5}}
  - {name: C3, phalanx: middle, at: {free: [15.0, 24.5], start: 22.3}, kind: flexible,
     height_mm: {free: [0.5, 4.5], start: 2.0}}
tendons:
  FDP: {insertion: {phalanx: distal, at: C}}
loading: {tension_N: 8.0}
objective: {maximize: rof}
constraints: {bowstringing_mm_max: 9.0, pulley_stress_MPa_max: 2.5}
starts: {count: 6, seed: 1}
