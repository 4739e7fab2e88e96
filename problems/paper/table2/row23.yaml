# yaml-language-server: $schema=../../../tpsopt/schemas/design.schema.json
# The paper's Table 2, row 23: C-C-P (FDP).
# Paper: ROF 187 deg at 5 N, 242 deg at 8 N; Bw 13.6 mm at PIP; PS 2.4 MPa at A4.
name: 'Table 2 row 23: C-C-P (e = 4mm, h_a = 0.5, w_a = 1)'
pulleys:
  - {name: A2, phalanx: proximal, at: C}
  - {name: A4, phalanx: middle, at: C}
tendons:
  FDP: {insertion: {phalanx: distal, at: P}}
loading: {tension_N: 8.0, steps: 200}
