# yaml-language-server: $schema=../../tpsopt/schemas/design.schema.json
# The paper's validation prototype (its Appendix B), FDP tendon: C-C-C with one pulley per phalanx.
# Phalanges 3D-printed in ABS (2000 MPa), 20 x 6 mm; neoprene flexures (9 MPa), 11.6 x 2.1 mm,
# 5 mm long, whose 1R stiffness E I / L is 0.28 N mm/deg (the paper states about 0.27).
# Pulleys and TAP at 7.5 mm from the bone axis: 4.5 mm above the 6 mm bone's surface.
# Guiding pulley at (-10, -7.5) mm; phalanx lengths from the paper's Table 1.
name: validation prototype, FDP (C-C-C)
finger:
  lengths_mm: [42.0, 27.0, 19.5]
  bone_width_mm: 6.0
  bone_depth_mm: 20.0
  bone_youngs_modulus_MPa: 2000.0
  flexures: [{length_mm: 5.0, width_mm: 11.6, thickness_mm: 2.1, youngs_modulus_MPa: 9.0}]
  ground_pulley_mm: [-10.0, -7.5]
pulleys:
  - {name: A2, phalanx: proximal, at: C, height_mm: 4.5}
  - {name: A4, phalanx: middle, at: C, height_mm: 4.5}
tendons:
  FDP: {insertion: {phalanx: distal, at: C, height_mm: 4.5}}
loading: {tension_N: 2.0, steps: 200}
