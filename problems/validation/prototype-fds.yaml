# yaml-language-server: $schema=../../tpsopt/schemas/design.schema.json
# The paper's validation prototype (its Appendix B), FDS tendon: C-C- with A2 on the proximal
# phalanx and the FDS-TAP at the middle of the middle phalanx. Same finger as prototype-fdp.yaml.
name: validation prototype, FDS (C-C-)
finger:
  lengths_mm: [42.0, 27.0, 19.5]
  bone_width_mm: 6.0
  bone_depth_mm: 20.0
  bone_youngs_modulus_MPa: 2000.0
  flexures: [{length_mm: 5.0, width_mm: 11.6, thickness_mm: 2.1, youngs_modulus_MPa: 9.0}]
  ground_pulley_mm: [-10.0, -7.5]
pulleys:
  - {name: A2, phalanx: proximal, at: C, height_mm: 4.5}
tendons:
  FDS: {insertion: {phalanx: middle, at: C, height_mm: 4.5}}
loading: {tension_N: 2.0, steps: 200}
