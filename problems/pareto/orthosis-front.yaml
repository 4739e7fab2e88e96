# yaml-language-server: $schema=../../tpsopt/schemas/problem.schema.json
# The trade-off of the paper's orthosis design space: ROF at 8 N against the bowstringing limit,
# one FDP tendon, one annular pulley on each of the proximal and middle phalanges. The paper reads
# its P/C/D grid (210 deg within 9 mm, "225 deg" within 10 mm: only suboptimal designs); the front
# shows how far continuous positions lie above that grid, which `pareto` plots on the same axes.
name: orthosis-front
pulleys:
  - {name: A2, phalanx: proximal, at: {free: [2.5, 39.5], start: C}}
  - {name: A4, phalanx: middle, at: {free: [2.5, 24.5], start: C}}
tendons:
  FDP: {insertion: {phalanx: distal, at: {free: [2.5, 17.0], start: C}}}
loading: {tension_N: 8.0}
objective: {maximize: rof}
constraints: {bowstringing_mm_max: 9.0}
pareto: {vary: {bowstringing_mm_max: [5.5, 14.0, 18]}}
