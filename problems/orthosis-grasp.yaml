# yaml-language-server: $schema=../tpsopt/schemas/problem.schema.json
# The orthosis example solved for exactly what its designer will check: the constraints are the
# spec file's requirements (ROF >= 240 deg, Bw <= 9 mm, PS <= 2.5 MPa at 8 N, and a grasp posture
# at 5 N: MCP >= 30 deg, PIP >= 60 deg), so `check specs/orthosis-grasp.yaml` of the optimum passes.
# With 1 mm pulleys no design meets 2.5 MPa and 9 mm together; the pulley widths are free too.
name: orthosis-grasp
pulleys:
  - {name: A2, phalanx: proximal, at: {free: [2.5, 39.5], start: C}, width_mm: {free: [1.0, 4.0], start: 2.0}}
  - {name: A4, phalanx: middle, at: {free: [2.5, 24.5], start: C}, width_mm: {free: [1.0, 4.0], start: 2.0}}
tendons:
  FDP: {insertion: {phalanx: distal, at: {free: [2.5, 17.0], start: C}}}
loading: {tension_N: 8.0}
objective: {maximize: rof}
constraints: {spec: specs/orthosis-grasp.yaml}
