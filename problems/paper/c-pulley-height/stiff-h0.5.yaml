# yaml-language-server: $schema=../../../tpsopt/schemas/design.schema.json
# The paper's Fig. 8a: CD-CD-C with stiff C-pulleys of height 0.5 mm, e = e0 = 4 mm, w = w0, h_a = h0.
name: CD-CD-C, stiff C-pulleys, h_c = 0.5 mm
pulleys:
  - {name: A2, phalanx: proximal, at: C}
  - {name: C1, phalanx: proximal, at: D}
  - {name: A4, phalanx: middle, at: C}
  - {name: C3, phalanx: middle, at: D}
tendons:
  FDP: {insertion: {phalanx: distal, at: C}}
loading: {tension_N: 8.0, steps: 200}
