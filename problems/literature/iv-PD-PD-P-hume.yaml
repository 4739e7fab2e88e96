# yaml-language-server: $schema=../../tpsopt/schemas/design.schema.json
# The paper's Fig. 13 case (iv): PD-PD-P after Hume et al. (1991): w_a = w_c = 2 mm,
# offsets e_k = x_k (l_j - l_f) + l_f/2 with x = (0.21, 0.31, 0.25, 0.21, 0.27): the N% offsets below.
name: (iv) PD-PD-P, Hume offsets
pulleys:
  - {name: A2, phalanx: proximal, at: P, offset: 21%, width_mm: 2.0}
  - {name: C1, phalanx: proximal, at: D, offset: 31%, width_mm: 2.0}
  - {name: A4, phalanx: middle, at: P, offset: 25%, width_mm: 2.0}
  - {name: C3, phalanx: middle, at: D, offset: 21%, width_mm: 2.0}
tendons:
  FDP: {insertion: {phalanx: distal, at: P, offset: 27%}}
loading: {tension_N: 10.0, steps: 200}
