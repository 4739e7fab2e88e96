# yaml-language-server: $schema=../../../tpsopt/schemas/design.schema.json
# The paper's Table 2, row 4: CD~-CD~-C (FDP).
# Paper: ROF 176 deg at 5 N, 256 deg at 8 N; Bw 9.0 mm at MCP; PS 2.2 MPa at C1.
name: 'Table 2 row 4: CD~-CD~-C (e = 10%, h_a = 0.5, w_a = 2, h_c = 2)'
pulleys:
  - {name: A2, phalanx: proximal, at: C, width_mm: 2.0}
  - {name: C1, phalanx: proximal, at: D, offset: 10%, kind: flexible, height_mm: 2.0}
  - {name: A4, phalanx: middle, at: C, width_mm: 2.0}
  - {name: C3, phalanx: middle, at: D, offset: 10%, kind: flexible, height_mm: 2.0}
tendons:
  FDP: {insertion: {phalanx: distal, at: C}}
loading: {tension_N: 8.0, steps: 200}
