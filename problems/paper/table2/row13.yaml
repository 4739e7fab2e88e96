# yaml-language-server: $schema=../../../tpsopt/schemas/design.schema.json
# The paper's Table 2, row 13: C-C-C (FDP).
# Paper: ROF 226 deg at 5 N, 254 deg at 8 N; Bw 14.8 mm at PIP; PS 13.7 MPa at A4.
name: 'Table 2 row 13: C-C-C (h_a = 3.5, w_a = 1)'
pulleys:
  - {name: A2, phalanx: proximal, at: C, height_mm: 3.5}
  - {name: A4, phalanx: middle, at: C, height_mm: 3.5}
tendons:
  FDP: {insertion: {phalanx: distal, at: C}}
loading: {tension_N: 8.0, steps: 200}
