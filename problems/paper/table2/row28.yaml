# yaml-language-server: $schema=../../../tpsopt/schemas/design.schema.json
# The paper's Table 2, row 28: CD~-D- (FDS).
# Paper: ROF 114 deg at 5 N, 174 deg at 8 N; Bw 9.0 mm at MCP; PS 2.8 MPa at C1.
name: 'Table 2 row 28: CD~-D- (e = 10%, h_a = 0.5, w_a = 2, h_c = 2)'
pulleys:
  - {name: A2, phalanx: proximal, at: C, width_mm: 2.0}
  - {name: C1, phalanx: proximal, at: D, offset: 10%, kind: flexible, height_mm: 2.0}
tendons:
  FDS: {insertion: {phalanx: middle, at: D, offset: 10%}}
loading: {tension_N: 8.0, steps: 200}
