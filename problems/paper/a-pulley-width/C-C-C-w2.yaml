# yaml-language-server: $schema=../../../tpsopt/schemas/design.schema.json
# The paper's Fig. 8c: C-C-C with A-pulley width 2 mm (Table 2 rows 7, 8, 11).
name: C-C-C, w_a = 2 mm
pulleys:
  - {name: A2, phalanx: proximal, at: C, width_mm: 2.0}
  - {name: A4, phalanx: middle, at: C, width_mm: 2.0}
tendons:
  FDP: {insertion: {phalanx: distal, at: C}}
loading: {tension_N: 8.0, steps: 200}
