# yaml-language-server: $schema=../../../tpsopt/schemas/design.schema.json
# The paper's Table 2, row 15: CP~-CD~-C (FDP).
# Paper: ROF 200 deg at 5 N, 250 deg at 8 N; Bw 13.6 mm at PIP; PS 2.4 MPa at A4.
name: 'Table 2 row 15: CP~-CD~-C (e = 10%, h_a = 0.5, w_a = 1, h_c = 2)'
pulleys:
  - {name: A2, phalanx: proximal, at: C}
  - {name: C1, phalanx: proximal, at: P, offset: 10%, kind: flexible, height_mm: 2.0}
  - {name: A4, phalanx: middle, at: C}
  - {name: C3, phalanx: middle, at: D, offset: 10%, kind: flexible, height_mm: 2.0}
tendons:
  FDP: {insertion: {phalanx: distal, at: C}}
loading: {tension_N: 8.0, steps: 200}
