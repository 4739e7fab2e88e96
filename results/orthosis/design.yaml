# The optimum of problems/orthosis.yaml, as a plain design file.
name: orthosis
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
pulleys:
- name: A2
  phalanx: proximal
  at: 14.279459335085884
  kind: annular
  height_mm: 0.5
  width_mm: 1.0
  depth_mm: 10.0
- name: A4
  phalanx: middle
  at: 8.562247801855747
  kind: annular
  height_mm: 0.5
  width_mm: 1.0
  depth_mm: 10.0
tendons:
  FDP:
    insertion:
      phalanx: distal
      at: 5.57298968469123
      height_mm: 0.5
      width_mm: 1.0
loading:
  tension_N: 8.0
  steps: 200
