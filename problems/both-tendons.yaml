# yaml-language-server: $schema=../tpsopt/schemas/problem.schema.json
# Both tendons over the paper's CD~=CD~=C (w_a = 2 mm, flexible C-pulleys h_c = 2 mm, 10% offsets):
# the least tension in the more loaded tendon for full flexion (270 deg), with a free FDS share
# gamma = T_FDS / (T_FDP + T_FDS) and free A-pulley positions, bowstringing at most 9.5 mm.
# The paper's equal shares need 6.4 N in each tendon.
name: both-tendons
pulleys:
  - {name: A2, phalanx: proximal, at: {free: [2.5, 30.0], start: 21.0}, width_mm: 2.0}
  - {name: C1, phalanx: proximal, at: D, offset: 10%, kind: flexible, height_mm: 2.0}
  - {name: A4, phalanx: middle, at: {free: [2.5, 17.0], start: 13.5}, width_mm: 2.0}
  - {name: C3, phalanx: middle, at: D, offset: 10%, kind: flexible, height_mm: 2.0}
tendons:
  FDP: {insertion: {phalanx: distal, at: C}}
  FDS: {insertion: {phalanx: middle, at: 19.0}}
loading: {tension_N: {free: [2.0, 12.0], start: 8.0}, fds_share: {free: [0.1, 0.9], start: 0.5}}
objective: {minimize: tension}
constraints: {rof_deg_min: 270.0, bowstringing_mm_max: 9.5}
starts: {count: 8, seed: 3}
