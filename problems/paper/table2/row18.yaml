# yaml-language-server: $schema=../../../tpsopt/schemas/design.schema.json
# The paper's Table 2, row 18: CD~-CD~-C (FDP).
# Paper: ROF 176 deg at 5 N, 246 deg at 8 N; Bw 8.9 mm at PIP; PS 2.2 MPa at C1.
name: 'Table 2 row 18: CD~-CD~-C (e = 10%, h_a = 3.5, w_a = 1, h_c = 2)'
pulleys:
  - {name: A2, phalanx: proximal, at: C, height_mm: 3.5}
  - {name: C1, phalanx: proximal, at: D, offset: 10%, kind: flexible, height_mm: 2.0}
  - {name: A4, phalanx: middle, at: C, height_mm: 3.5}
  - {name: C3, phalanx: middle, at: D, offset: 10%, kind: flexible, height_mm: 2.0}
tendons:
  FDP: {insertion: {phalanx: distal, at: C}}
loading: {tension_N: 8.0, steps: 200}
