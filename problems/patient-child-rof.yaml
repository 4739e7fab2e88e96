# yaml-language-server: $schema=../tpsopt/schemas/problem.schema.json
# The same child's spastic finger, both tendons at 10 N: the greatest range of flexion with
# tight limits, bowstringing at most 7.5 mm and pulley stress at most 2.5 MPa (2 mm wide A2 and
# A4); A2, A4, the FDS insertion and the FDS share free.
name: patient-child-rof
finger:
  lengths_mm: [32.0, 20.0, 16.0]
  bone_width_mm: 6.0
  stiffness_Nmm_per_deg: [1.2, 0.8, 0.8]
  neutral_deg: [10.0, 15.0, 5.0]
pulleys:
  - {name: A2, phalanx: proximal, at: {free: [2.5, 29.5], start: C}, width_mm: 2.0}
  - {name: A4, phalanx: middle, at: {free: [2.5, 17.5], start: C}, width_mm: 2.0}
tendons:
  FDP: {insertion: {phalanx: distal, at: C}}
  FDS: {insertion: {phalanx: middle, at: {free: [6.0, 17.5], start: 14.0}}}
loading: {tension_N: 10.0, fds_share: {free: [0.1, 0.9], start: 0.5}}
objective: {maximize: rof}
constraints: {bowstringing_mm_max: 7.5, pulley_stress_MPa_max: 2.5}
