# yaml-language-server: $schema=../tpsopt/schemas/problem.schema.json
# A patient-specific finger, as the paper's Discussion suggests: stiffer joints and non-zero
# neutral angles (a spastic finger rests flexed). One FDP tendon over CD~-CD~-C with free A- and
# C-pulley positions: the most flexion at 8 N with bowstringing at most 9.5 mm.
name: patient-spastic
finger:
  stiffness_Nmm_per_deg: [1.4, 0.9, 0.9]
  neutral_deg: [10.0, 20.0, 10.0]
pulleys:
  - {name: A2, phalanx: proximal, at: {free: [2.5, 30.0], start: 21.0}}
  - {name: C1, phalanx: proximal, at: {free: [25.0, 39.5], start: 35.8}, kind: flexible, height_mm: 2.0}
  - {name: A4, phalanx: middle, at: {free: [2.5, 18.0], start: 13.5}}
  - {name: C3, phalanx: middle, at: {free: [15.0, 24.5], start: 22.3}, kind: flexible, height_mm: 2.0}
tendons:
  FDP: {insertion: {phalanx: distal, at: C}}
loading: {tension_N: 8.0}
objective: {maximize: rof}
constraints: {bowstringing_mm_max: 9.5}
starts: {count: 4, seed: 4}
