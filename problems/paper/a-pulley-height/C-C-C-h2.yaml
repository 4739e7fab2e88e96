# yaml-language-server: $schema=../../../tpsopt/schemas/design.schema.json
# The paper's Fig. 8d: C-C-C with A-pulley height 2 mm (Table 2 rows 10, 12, 13).
name: C-C-C, h_a = 2 mm
pulleys:
  - {name: A2, phalanx: proximal, at: C, height_mm: 2.0}
  - {name: A4, phalanx: middle, at: C, height_mm: 2.0}
tendons:
  FDP: {insertion: {phalanx: distal, at: C}}
loading: {tension_N: 8.0, steps: 200}
