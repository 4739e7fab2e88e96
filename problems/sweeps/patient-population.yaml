# yaml-language-server: $schema=../../tpsopt/schemas/sweep.schema.json
# The orthosis optimum (results/orthosis/design.yaml: A2 at 14.28, A4 at 8.56, the FDP insertion
# at 5.56 mm) on a population of fingers: phalanx lengths drawn around Table 1 (sd 5%) and joint
# stiffnesses around it (sd 20%), as patients' fingers vary. The ROF at 8 N over the population,
# with its 5th, 50th and 95th percentiles; pulleys that fall off a short phalanx are counted.
name: patient-population
finger:
  lengths_mm: [{normal: [42.0, 2.1]}, {normal: [27.0, 1.35]}, {normal: [19.5, 0.98]}]
  stiffness_Nmm_per_deg: [{normal: [0.95, 0.19]}, {normal: [0.60, 0.12]}, {normal: [0.60, 0.12]}]
pulleys:
  - {name: A2, phalanx: proximal, at: 14.27996636}
  - {name: A4, phalanx: middle, at: 8.562257849}
tendons:
  FDP: {insertion: {phalanx: distal, at: 5.562441980}}
loading: {tension_N: 8.0}
samples: {count: 5000, method: sobol, seed: 0}
tensions_N: [5.0, 8.0]
