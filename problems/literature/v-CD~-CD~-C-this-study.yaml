# yaml-language-server: $schema=../../tpsopt/schemas/design.schema.json
# The paper's Fig. 13 case (v): CD~-CD~-C of the paper itself, flexible C-pulleys h_c = 2 mm, 10% offsets, w_a = 2 mm.
name: (v) CD~-CD~-C, the paper
pulleys:
  - {name: A2, phalanx: proximal, at: C, width_mm: 2.0}
  - {name: C1, phalanx: proximal, at: D, offset: 10%, kind: flexible, height_mm: 2.0}
  - {name: A4, phalanx: middle, at: C, width_mm: 2.0}
  - {name: C3, phalanx: middle, at: D, offset: 10%, kind: flexible, height_mm: 2.0}
tendons:
  FDP: {insertion: {phalanx: distal, at: C}}
loading: {tension_N: 10.0, steps: 200}
