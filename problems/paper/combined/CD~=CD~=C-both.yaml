# yaml-language-server: $schema=../../../tpsopt/schemas/design.schema.json
# The paper's Fig. 11: w_a = 2 mm, flexible C-pulleys h_c = 2 mm, 10% offsets; TAP at C; the FDS-TAP sits where A4 is.
# Both tendons with equal tension; tensions are per tendon.
name: CD~=CD~=C, both tendons
pulleys:
  - {name: A2, phalanx: proximal, at: C, width_mm: 2.0}
  - {name: C1, phalanx: proximal, at: D, offset: 10%, kind: flexible, height_mm: 2.0}
  - {name: A4, phalanx: middle, at: C, width_mm: 2.0}
  - {name: C3, phalanx: middle, at: D, offset: 10%, kind: flexible, height_mm: 2.0}
tendons:
  FDP: {insertion: {phalanx: distal, at: C}}
  FDS: {insertion: {phalanx: middle, at: C}}
loading: {tension_N: 8.0, fds_share: 0.5, steps: 200}
