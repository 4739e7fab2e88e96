# The optimum of problems/fit/orthosis-for-patient.yaml, as a plain design file.
name: orthosis-for-patient
finger:
  lengths_mm:
  - 42.0
  - 27.0
  - 19.5
  flexure_length_mm: 5.0
  bone_width_mm: 7.0
  stiffness_Nmm_per_deg:
  - 1.294
  - 0.897
  - 0.701
  neutral_deg:
  - 7.73
  - 17.8
  - 5.81
  limits_deg:
  - 90.0
  - 100.0
  - 80.0
  ground_pulley_mm:
  - -7.5
  - -5.0
pulleys:
- name: A2
  phalanx: proximal
  at: 28.97816958543586
  kind: annular
  height_mm: 0.5
  width_mm: 1.0
  depth_mm: 10.0
- name: A4
  phalanx: middle
  at: 8.56161888905392
  kind: annular
  height_mm: 0.5
  width_mm: 1.0
  depth_mm: 10.0
tendons:
  FDP:
    insertion:
      phalanx: distal
      at: 6.030247539234312
      height_mm: 0.5
      width_mm: 1.0
loading:
  tension_N: 8.0
  steps: 200
