# yaml-language-server: $schema=../../../tpsopt/schemas/design.schema.json
# The paper's Fig. 8c: CD~-CD~-C with A-pulley width 2 mm, flexible C-pulleys h_c = h0 = 0.5 mm as its Table 2 (rows 16, 20, 21) gives, 10% offsets.
name: CD~-CD~-C, w_a = 2 mm, h_c = 0.5 mm
pulleys:
  - {name: A2, phalanx: proximal, at: C, width_mm: 2.0}
  - {name: C1, phalanx: proximal, at: D, offset: 10%, kind: flexible}
  - {name: A4, phalanx: middle, at: C, width_mm: 2.0}
  - {name: C3, phalanx: middle, at: D, offset: 10%, kind: flexible}
tendons:
  FDP: {insertion: {phalanx: distal, at: C}}
loading: {tension_N: 8.0, steps: 200}
