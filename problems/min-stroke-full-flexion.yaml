# yaml-language-server: $schema=../tpsopt/schemas/problem.schema.json
# The least actuator stroke for full flexion of the orthosis layout (one FDP, a pulley on each of
# the proximal and middle phalanges) with bowstringing at most 9 mm, on an actuator of at most
# 15 N. A short stroke wants the tendon close to the joints (small moment arms: the excursion is
# the integral of the moment arm over the flexion, Brand's relation), which asks for more tension;
# the bowstringing limit and the 15 N bound how close it may come. Pulley heights are free.
name: min-stroke-full-flexion
pulleys:
  - {name: A2, phalanx: proximal, at: {free: [2.5, 39.5], start: C}, height_mm: {free: [0.2, 2.0], start: 0.5}}
  - {name: A4, phalanx: middle, at: {free: [2.5, 24.5], start: C}, height_mm: {free: [0.2, 2.0], start: 0.5}}
tendons:
  FDP: {insertion: {phalanx: distal, at: {free: [2.5, 17.0], start: C}}}
loading: {tension_N: {free: [2.0, 15.0], start: 8.0}}
objective: {minimize: stroke}
constraints: {rof_deg_min: 270, bowstringing_mm_max: 9.0}
