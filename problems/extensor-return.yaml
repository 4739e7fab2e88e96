# yaml-language-server: $schema=../tpsopt/schemas/problem.schema.json
# The spastic finger of patient-spastic.yaml rests flexed (neutral 10, 20, 10 deg: 40 deg of ROF
# with no pull), on an orthosis whose stops keep it from hyperextending (extension_limits_deg).
# A dorsal elastic band (tendons.extensor: 4 mm over each joint's dorsum, 0.05 N/mm) with a free
# preload must open the finger to within 10 deg when the actuator lets go, and the band resists
# flexion: the most flexion at 8 N over C-C (the band just strong enough).
name: extensor-return
finger:
  stiffness_Nmm_per_deg: [1.4, 0.9, 0.9]
  neutral_deg: [10.0, 20.0, 10.0]
  extension_limits_deg: [0.0, 0.0, 0.0]
pulleys:
  - {name: A2, phalanx: proximal, at: C}
  - {name: A4, phalanx: middle, at: C}
tendons:
  FDP: {insertion: {phalanx: distal, at: C}}
  extensor: {insertion: {phalanx: distal}, preload_N: {free: [0.0, 10.0], start: 1.0}, stiffness_N_per_mm: 0.05,
             moment_arm_mm: 4.0}
loading: {tension_N: 8.0, release: true}
objective: {maximize: rof}
constraints: {residual_flexion_deg_max: 10.0}
