# yaml-language-server: $schema=../../../tpsopt/schemas/design.schema.json
# The paper's Table 2, row 26: C-C- (FDS).
# Paper: ROF 143 deg at 5 N, 176 deg at 8 N; Bw 13.6 mm at PIP; PS 0.8 MPa at A2.
name: 'Table 2 row 26: C-C- (h_a = 0.5, w_a = 1)'
pulleys:
  - {name: A2, phalanx: proximal, at: C}
tendons:
  FDS: {insertion: {phalanx: middle, at: C}}
loading: {tension_N: 8.0, steps: 200}
