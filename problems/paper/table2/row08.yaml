# yaml-language-server: $schema=../../../tpsopt/schemas/design.schema.json
# The paper's Table 2, row 8: C-C-C (FDP).
# Paper: ROF 223 deg at 5 N, 256 deg at 8 N; Bw 13.1 mm at PIP; PS 0.9 MPa at A4.
name: 'Table 2 row 8: C-C-C (h_a = 0.5, w_a = 2)'
pulleys:
  - {name: A2, phalanx: proximal, at: C, width_mm: 2.0}
  - {name: A4, phalanx: middle, at: C, width_mm: 2.0}
tendons:
  FDP: {insertion: {phalanx: distal, at: C}}
loading: {tension_N: 8.0, steps: 200}
