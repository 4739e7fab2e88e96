# yaml-language-server: $schema=../../../tpsopt/schemas/design.schema.json
# The paper's Fig. 8d: CD~-CD~-C with A-pulley height 3.5 mm, flexible C-pulleys h_c = 2 mm, 10% offsets (Table 2 rows 3, 14, 18).
name: CD~-CD~-C, h_a = 3.5 mm, h_c = 2 mm
pulleys:
  - {name: A2, phalanx: proximal, at: C, height_mm: 3.5}
  - {name: C1, phalanx: proximal, at: D, offset: 10%, kind: flexible, height_mm: 2.0}
  - {name: A4, phalanx: middle, at: C, height_mm: 3.5}
  - {name: C3, phalanx: middle, at: D, offset: 10%, kind: flexible, height_mm: 2.0}
tendons:
  FDP: {insertion: {phalanx: distal, at: C}}
loading: {tension_N: 8.0, steps: 200}
