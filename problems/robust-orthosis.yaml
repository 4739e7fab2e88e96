# yaml-language-server: $schema=../tpsopt/schemas/problem.schema.json
# The orthosis example designed for a band of fingers: every joint stiffness anywhere within
# 0.85-1.15 of Table 1's (the paper notes its conclusions depend on the stiffnesses). The program
# holds an equilibrium for the nominal finger and each corner of the band, and maximises the worst
# ROF at 8 N with bowstringing at most 9.5 mm (MCP left out, as the paper sometimes does) for all.
name: robust-orthosis
pulleys:
  - {name: A2, phalanx: proximal, at: {free: [2.5, 39.5], start: C}}
  - {name: A4, phalanx: middle, at: {free: [2.5, 24.5], start: C}}
tendons:
  FDP: {insertion: {phalanx: distal, at: {free: [2.5, 17.0], start: C}}}
loading: {tension_N: 8.0}
objective: {maximize: rof}
constraints: {bowstringing_mm_max: 9.5, bowstringing_joints: [PIP, DIP]}
robust: {stiffness_band: [0.85, 1.15]}
starts: {count: 2, grid: false}
