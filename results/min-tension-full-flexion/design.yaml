# The optimum of problems/min-tension-full-flexion.yaml, as a plain design file.
name: min-tension-full-flexion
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
  at: 10.666493446360278
  kind: annular
  height_mm: 0.5
  width_mm: 2.0
  depth_mm: 10.0
- name: C1
  phalanx: proximal
  at: 35.208699126819
  kind: flexible
  height_mm: 2.0
  width_mm: 1.0
  depth_mm: 10.0
- name: A4
  phalanx: middle
  at: 9.227718041477887
  kind: annular
  height_mm: 0.5
  width_mm: 2.0
  depth_mm: 10.0
- name: C3
  phalanx: middle
  at: 15.108578742918736
  kind: flexible
  height_mm: 2.0
  width_mm: 1.0
  depth_mm: 10.0
tendons:
  FDP:
    insertion:
      phalanx: distal
      at: 4.729350331594066
      height_mm: 0.5
      width_mm: 1.0
loading:
  tension_N: 9.500009344799501
  steps: 200
