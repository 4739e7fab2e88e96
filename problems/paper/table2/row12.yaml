# yaml-language-server: $schema=../../../tpsopt/schemas/design.schema.json
# The paper's Table 2, row 12: C-C-C (FDP).
# Paper: ROF 224 deg at 5 N, 255 deg at 8 N; Bw 14.1 mm at PIP; PS 7.3 MPa at A4.
name: 'Table 2 row 12: C-C-C (h_a = 2, w_a = 1)'
pulleys:
  - {name: A2, phalanx: proximal, at: C, height_mm: 2.0}
  - {name: A4, phalanx: middle, at: C, height_mm: 2.0}
tendons:
  FDP: {insertion: {phalanx: distal, at: C}}
loading: {tension_N: 8.0, steps: 200}
