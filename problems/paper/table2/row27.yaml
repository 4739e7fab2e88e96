# yaml-language-server: $schema=../../../tpsopt/schemas/design.schema.json
# The paper's Table 2, row 27: C-D- (FDS).
# Paper: ROF 143 deg at 5 N, 176 deg at 8 N; Bw 18.9 mm at PIP; PS 1.8 MPa at A2.
name: 'Table 2 row 27: C-D- (e = 4mm, h_a = 0.5, w_a = 1)'
pulleys:
  - {name: A2, phalanx: proximal, at: C}
tendons:
  FDS: {insertion: {phalanx: middle, at: D}}
loading: {tension_N: 8.0, steps: 200}
