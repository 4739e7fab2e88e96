# yaml-language-server: $schema=../../tpsopt/schemas/sweep.schema.json
# Two pulleys per phalanx, an annular A-pulley and a flexible cruciate C-pulley on each of the
# proximal and middle phalanges (the layout of problems/two-pulley-flexible.yaml): positions of
# all four and the heights of the C-pulleys drawn by Sobol; best designs within Bw <= 9 mm and
# PS <= 2.5 MPa, as the problem asks.
name: two-pulley-flexible
pulleys:
  - {name: A2, phalanx: proximal, at: {uniform: [2.5, 30.0]}}
  - {name: C1, phalanx: proximal, at: {uniform: [31.0, 39.5]}, kind: flexible, height_mm: {uniform: [0.5, 4.5]}}
  - {name: A4, phalanx: middle, at: {uniform: [2.5, 14.0]}}
  - {name: C3, phalanx: middle, at: {uniform: [15.0, 24.5]}, kind: flexible, height_mm: {uniform: [0.5, 4.5]}}
tendons:
  FDP: {insertion: {phalanx: distal, at: C}}
loading: {tension_N: 8.0}
samples: {count: 20000, method: sobol, seed: 0}
tensions_N: [5.0, 8.0]
constraints: {bowstringing_mm_max: 9.0, pulley_stress_MPa_max: 2.5}
