# yaml-language-server: $schema=../../../tpsopt/schemas/design.schema.json
# The paper's Fig. 8a: CD~-CD~-C with flexible C-pulleys of height 2 mm, e = e0 = 4 mm, w = w0, h_a = h0.
name: CD~-CD~-C, flexible C-pulleys, h_c = 2 mm
pulleys:
  - {name: A2, phalanx: proximal, at: C}
  - {name: C1, phalanx: proximal, at: D, kind: flexible, height_mm: 2.0}
  - {name: A4, phalanx: middle, at: C}
  - {name: C3, phalanx: middle, at: D, kind: flexible, height_mm: 2.0}
tendons:
  FDP: {insertion: {phalanx: distal, at: C}}
loading: {tension_N: 8.0, steps: 200}
