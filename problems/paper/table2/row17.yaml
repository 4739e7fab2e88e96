# yaml-language-server: $schema=../../../tpsopt/schemas/design.schema.json
# The paper's Table 2, row 17: CD-CD-C (FDP).
# Paper: ROF 166 deg at 5 N, 246 deg at 8 N; Bw 7.9 mm at PIP; PS 8.1 MPa at C1.
name: 'Table 2 row 17: CD-CD-C (e = 10%, h_a = 0.5, w_a = 1, h_c = 2, stiff C-pulleys)'
pulleys:
  - {name: A2, phalanx: proximal, at: C}
  - {name: C1, phalanx: proximal, at: D, offset: 10%, height_mm: 2.0}
  - {name: A4, phalanx: middle, at: C}
  - {name: C3, phalanx: middle, at: D, offset: 10%, height_mm: 2.0}
tendons:
  FDP: {insertion: {phalanx: distal, at: C}}
loading: {tension_N: 8.0, steps: 200}
