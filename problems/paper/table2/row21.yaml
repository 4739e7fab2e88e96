# yaml-language-server: $schema=../../../tpsopt/schemas/design.schema.json
# The paper's Table 2, row 21: CD~-CD~-C (FDP).
# Paper: ROF 151 deg at 5 N, 245 deg at 8 N; Bw 9.0 mm at MCP; PS 1.6 MPa at C1.
name: 'Table 2 row 21: CD~-CD~-C (e = 10%, h_a = 0.5, w_a = 0.5, h_c = 0.5)'
pulleys:
  - {name: A2, phalanx: proximal, at: C, width_mm: 0.5}
  - {name: C1, phalanx: proximal, at: D, offset: 10%, kind: flexible}
  - {name: A4, phalanx: middle, at: C, width_mm: 0.5}
  - {name: C3, phalanx: middle, at: D, offset: 10%, kind: flexible}
tendons:
  FDP: {insertion: {phalanx: distal, at: C}}
loading: {tension_N: 8.0, steps: 200}
