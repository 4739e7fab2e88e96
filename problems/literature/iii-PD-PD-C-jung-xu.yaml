# yaml-language-server: $schema=../../tpsopt/schemas/design.schema.json
# The paper's Fig. 13 case (iii): PD-PD-C with w_a = 2 mm, h_c = h0, e = e0, all pulleys stiff,
# C-pulleys of width w0 = 1 mm (Jung 2009; Xu 2012, 2016).
name: (iii) PD-PD-C, w_a = 2 mm
pulleys:
  - {name: A2, phalanx: proximal, at: P, width_mm: 2.0}
  - {name: C1, phalanx: proximal, at: D}
  - {name: A4, phalanx: middle, at: P, width_mm: 2.0}
  - {name: C3, phalanx: middle, at: D}
tendons:
  FDP: {insertion: {phalanx: distal, at: C}}
loading: {tension_N: 10.0, steps: 200}
