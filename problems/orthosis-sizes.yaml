# yaml-language-server: $schema=../tpsopt/schemas/problem.schema.json
# One orthosis layout for a range of hand sizes: the orthosis example (A2, A4 and the FDP
# insertion free, max ROF at 8 N, Bw at most 9 mm) on the paper's finger scaled by 0.85, 1.0 and
# 1.15 (phalanges, flexures, bone width, ground pulley and positions scale; pulley bars, joint
# stiffnesses and angles do not). The positions are free as fractions of their phalanges, so the
# layout is one for every size; the ROF is the worst over the sizes and Bw holds on each.
name: orthosis-sizes
pulleys:
  - {name: A2, phalanx: proximal, at_fraction: {free: [0.06, 0.94], start: 0.5}}
  - {name: A4, phalanx: middle, at_fraction: {free: [0.1, 0.9], start: 0.5}}
tendons:
  FDP: {insertion: {phalanx: distal, at_fraction: {free: [0.13, 0.87], start: 0.5}}}
loading: {tension_N: 8.0}
population: {sizes: [0.85, 1.0, 1.15]}
objective: {maximize: rof}
constraints: {bowstringing_mm_max: 9.0}
