# The optimum of problems/orthosis-hands.yaml, as a plain design file.
name: orthosis-hands
finger:
  lengths_mm:
  - 44.589999999999996
  - 26.025999999999996
  - 17.654
  flexure_length_mm: 4.9870056497175135
  bone_width_mm: 6.981807909604518
  stiffness_Nmm_per_deg:
  - 0.95
  - 0.6
  - 0.6
  neutral_deg:
  - 0.0
  - 0.0
  - 0.0
  limits_deg:
  - 90.0
  - 100.0
  - 80.0
  ground_pulley_mm:
  - -7.480508474576269
  - -4.9870056497175135
  hand:
    length_mm: 182.0
  digit: index
pulleys:
- name: A2
  phalanx: proximal
  at: 7.997454179031975
  kind: annular
  height_mm: 0.5
  width_mm: 1.0
  depth_mm: 10.0
- name: A4
  phalanx: middle
  at: 7.548711835044709
  kind: annular
  height_mm: 0.5
  width_mm: 1.0
  depth_mm: 10.0
tendons:
  FDP:
    insertion:
      phalanx: distal
      at: 6.292509517649359
      height_mm: 0.5
      width_mm: 1.0
loading:
  tension_N: 8.0
  steps: 200
