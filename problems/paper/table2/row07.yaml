# yaml-language-server: $schema=../../../tpsopt/schemas/design.schema.json
# The paper's Table 2, row 7: C-C-C (FDP).
# Paper: ROF 200 deg at 5 N, 256 deg at 8 N; Bw 10.3 mm at PIP; PS 0.2 MPa at A4.
name: 'Table 2 row 7: C-C-C (h_a = 0.5, w_a = 8)'
pulleys:
  - {name: A2, phalanx: proximal, at: C, width_mm: 8.0}
  - {name: A4, phalanx: middle, at: C, width_mm: 8.0}
tendons:
  FDP: {insertion: {phalanx: distal, at: C}}
loading: {tension_N: 8.0, steps: 200}
