# yaml-language-server: $schema=../../tpsopt/schemas/design.schema.json
# The paper's Fig. 13 case (i): C-C-C with w_a = 4 mm (Delph et al. 2013; Nycz et al. 2015).
name: (i) C-C-C, w_a = 4 mm
pulleys:
  - {name: A2, phalanx: proximal, at: C, width_mm: 4.0}
  - {name: A4, phalanx: middle, at: C, width_mm: 4.0}
tendons:
  FDP: {insertion: {phalanx: distal, at: C}}
loading: {tension_N: 10.0, steps: 200}
