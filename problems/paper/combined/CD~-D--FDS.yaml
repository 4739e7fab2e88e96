# yaml-language-server: $schema=../../../tpsopt/schemas/design.schema.json
# The paper's Fig. 11: w_a = 2 mm, flexible C-pulleys h_c = 2 mm, 10% offsets; TAP at D; the FDS-TAP sits where A4 is.
# FDS alone, inserted at D on the middle phalanx (A4 and C3 left out: the FDS does not reach them).
name: CD~-D-, FDS alone
pulleys:
  - {name: A2, phalanx: proximal, at: C, width_mm: 2.0}
  - {name: C1, phalanx: proximal, at: D, offset: 10%, kind: flexible, height_mm: 2.0}
tendons:
  FDS: {insertion: {phalanx: middle, at: D, offset: 10%}}
loading: {tension_N: 8.0, steps: 200}
