# yaml-language-server: $schema=../tpsopt/schemas/problem.schema.json
# The paper's orthosis example (its Discussion): one FDP tendon, one annular pulley on each of the
# proximal and middle phalanges, default heights and widths, 8 N, bowstringing at most 9 mm.
# The paper's best P/C/D grid design reaches 210 deg; here the positions are continuous.
name: orthosis
pulleys:
  - {name: A2, phalanx: proximal, at: {free: [2.5, 39.5], start: C}}
  - {name: A4, phalanx: middle, at: {free: [2.5, 24.5], start: C}}
tendons:
  FDP: {insertion: {phalanx: distal, at: {free: [2.5, 17.0], start: C}}}
loading: {tension_N: 8.0}
objective: {maximize: rof}
constraints: {bowstringing_mm_max: 9.0}
