# The optimum of problems/friction-glove.yaml, as a plain design file.
name: friction-glove
finger:
  lengths_mm:
  - 42.0
  - 27.0
  - 19.5
  flexure_length_mm: 5.0
  bone_width_mm: 7.0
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
  - -7.5
  - -5.0
  ground_friction: 0.2
pulleys:
- name: A2
  phalanx: proximal
  at: 8.461136826036002
  kind: annular
  height_mm: 0.5
  width_mm: 2.0
  depth_mm: 10.0
  friction: 0.2
- name: A4
  phalanx: middle
  at: 10.165140583376747
  kind: annular
  height_mm: 0.5
  width_mm: 2.0
  depth_mm: 10.0
  friction: 0.2
tendons:
  FDP:
    insertion:
      phalanx: distal
      at: 8.132234482384256
      height_mm: 0.5
      width_mm: 1.0
loading:
  tension_N: 11.50025109324648
  release: true
  steps: 200
