# yaml-language-server: $schema=../../tpsopt/schemas/design.schema.json
# The paper's Fig. 13 case (ii): D-D-C with w_a = 2 mm (Bajaj et al.).
name: (ii) D-D-C, w_a = 2 mm
pulleys:
  - {name: A2, phalanx: proximal, at: D, width_mm: 2.0}
  - {name: A4, phalanx: middle, at: D, width_mm: 2.0}
tendons:
  FDP: {insertion: {phalanx: distal, at: C}}
loading: {tension_N: 10.0, steps: 200}
