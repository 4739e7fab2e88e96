# yaml-language-server: $schema=../../../tpsopt/schemas/design.schema.json
# The paper's Table 2, row 2: CD~=CD~=D (FDP+FDS).
# Paper: ROF 252 deg at 5 N, 270 deg at 6.4 N; Bw 9.0 mm at MCP; PS 3.0 MPa at C1.
# Both tendons pull with equal tension; the FDS inserts where A4 sits.
name: 'Table 2 row 2: CD~=CD~=D (e = 10%, h_a = 0.5, w_a = 2, h_c = 2)'
pulleys:
  - {name: A2, phalanx: proximal, at: C, width_mm: 2.0}
  - {name: C1, phalanx: proximal, at: D, offset: 10%, kind: flexible, height_mm: 2.0}
  - {name: A4, phalanx: middle, at: C, width_mm: 2.0}
  - {name: C3, phalanx: middle, at: D, offset: 10%, kind: flexible, height_mm: 2.0}
tendons:
  FDP: {insertion: {phalanx: distal, at: D, offset: 10%}}
  FDS: {insertion: {phalanx: middle, at: C}}
loading: {tension_N: 6.4, fds_share: 0.5, steps: 200}
