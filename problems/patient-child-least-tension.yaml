# yaml-language-server: $schema=../tpsopt/schemas/problem.schema.json
# A child's spastic finger (short phalanges 32/20/16 mm, 6 mm bone, stiff joints 1.2/0.8/0.8
# N mm/deg resting flexed at 10/15/5 deg), both tendons: the least tension in the more loaded
# tendon for full flexion (270 deg) with bowstringing at most 8.5 mm; A2, A4, the FDS insertion
# and the FDS share free. Its full flexion is an equilibrium at 3-4 N that the loading from zero
# never reaches (the finger stops at 90-150 deg there): solved by loading each design at its own
# least tension and polishing on the loading (README, "Patients' fingers").
name: patient-child-least-tension
finger:
  lengths_mm: [32.0, 20.0, 16.0]
  bone_width_mm: 6.0
  stiffness_Nmm_per_deg: [1.2, 0.8, 0.8]
  neutral_deg: [10.0, 15.0, 5.0]
pulleys:
  - {name: A2, phalanx: proximal, at: {free: [2.5, 29.5], start: C}}
  - {name: A4, phalanx: middle, at: {free: [2.5, 17.5], start: C}}
tendons:
  FDP: {insertion: {phalanx: distal, at: C}}
  FDS: {insertion: {phalanx: middle, at: {free: [6.0, 17.5], start: 14.0}}}
loading: {tension_N: {free: [1.0, 20.0], start: 8.0}, fds_share: {free: [0.1, 0.9], start: 0.5}}
objective: {minimize: tension}
constraints: {rof_deg_min: 270.0, bowstringing_mm_max: 8.5}
