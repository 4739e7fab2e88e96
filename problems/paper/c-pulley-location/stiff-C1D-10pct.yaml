# yaml-language-server: $schema=../../../tpsopt/schemas/design.schema.json
# The paper's Fig. 8b: CD-CD-C with stiff C-pulleys, h_c = 2 mm, offset 10%.
name: CD-CD-C, stiff, h_c = 2 mm, e = 10%
pulleys:
  - {name: A2, phalanx: proximal, at: C}
  - {name: C1, phalanx: proximal, at: D, offset: 10%, height_mm: 2.0}
  - {name: A4, phalanx: middle, at: C}
  - {name: C3, phalanx: middle, at: D, offset: 10%, height_mm: 2.0}
tendons:
  FDP: {insertion: {phalanx: distal, at: C}}
loading: {tension_N: 8.0, steps: 200}
