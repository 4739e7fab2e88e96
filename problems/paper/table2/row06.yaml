# yaml-language-server: $schema=../../../tpsopt/schemas/design.schema.json
# The paper's Table 2, row 6: CD~-CD~-C (FDP).
# Paper: ROF 200 deg at 5 N, 256 deg at 8 N; Bw 9.8 mm at PIP; PS 1.8 MPa at C1.
name: 'Table 2 row 6: CD~-CD~-C (e = 4mm, h_a = 0.5, w_a = 1, h_c = 4.5)'
pulleys:
  - {name: A2, phalanx: proximal, at: C}
  - {name: C1, phalanx: proximal, at: D, kind: flexible, height_mm: 4.5}
  - {name: A4, phalanx: middle, at: C}
  - {name: C3, phalanx: middle, at: D, kind: flexible, height_mm: 4.5}
tendons:
  FDP: {insertion: {phalanx: distal, at: C}}
loading: {tension_N: 8.0, steps: 200}
