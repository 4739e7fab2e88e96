# yaml-language-server: $schema=../../tpsopt/schemas/sweep.schema.json
# The paper's orthosis design space (one FDP tendon, one annular pulley on each of the proximal and
# middle phalanges), with continuous positions of A2, A4 and the FDP insertion instead of the
# paper's P/C/D grid: 100,000 Sobol samples, ROF at 5 and 8 N, best designs within Bw <= 9 mm.
name: orthosis-positions
pulleys:
  - {name: A2, phalanx: proximal, at: {uniform: [2.5, 39.5]}}
  - {name: A4, phalanx: middle, at: {uniform: [2.5, 24.5]}}
tendons:
  FDP: {insertion: {phalanx: distal, at: {uniform: [2.5, 17.0]}}}
loading: {tension_N: 8.0}
samples: {count: 100000, method: sobol, seed: 0}
tensions_N: [5.0, 8.0]
constraints: {bowstringing_mm_max: 9.0}
