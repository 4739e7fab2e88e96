# yaml-language-server: $schema=../tpsopt/schemas/problem.schema.json
# One orthosis layout for adult hands from the 5th to the 95th percentile of hand length: the
# orthosis example (A2, A4 and the FDP insertion free, max ROF at 8 N, Bw at most 9 mm) on an index
# finger from a hand's length (phalanges by Buchholz, Armstrong and Goldstein 1992; flexures, bone
# width and ground pulley scaled from the paper's Table 1 finger). The population is stated here:
# hand length normal with mean 182 mm and SD 12 mm, an illustrative mix of adult hands of the order
# published in anthropometric surveys; put your own population's values. The positions are free as
# fractions of their phalanges, so one layout serves every hand; the ROF is the worst over the hands
# (the 5th, 25th, 50th, 75th and 95th percentiles: 162 to 202 mm) and Bw holds on each.
name: orthosis-hands
finger: {hand: {length_mm: 182.0}, digit: index}
pulleys:
  - {name: A2, phalanx: proximal, at_fraction: {free: [0.06, 0.94], start: 0.5}}
  - {name: A4, phalanx: middle, at_fraction: {free: [0.1, 0.9], start: 0.5}}
tendons:
  FDP: {insertion: {phalanx: distal, at_fraction: {free: [0.15, 0.85], start: 0.5}}}
loading: {tension_N: 8.0}
population:
  hand_length_mm: {normal: {mean: 182.0, sd: 12.0}, percentiles: [5, 25, 50, 75, 95]}
objective: {maximize: rof}
constraints: {bowstringing_mm_max: 9.0}
