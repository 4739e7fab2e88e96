# The optimum of problems/both-tendons.yaml, as a plain design file.
name: both-tendons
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
  at: 11.343986088192695
  kind: annular
  height_mm: 0.5
  width_mm: 2.0
  depth_mm: 10.0
- name: C1
  phalanx: proximal
  at: 35.8
  kind: flexible
  height_mm: 2.0
  width_mm: 1.0
  depth_mm: 10.0
- name: A4
  phalanx: middle
  at: 16.988872151155192
  kind: annular
  height_mm: 0.5
  width_mm: 2.0
  depth_mm: 10.0
- name: C3
  phalanx: middle
  at: 22.3
  kind: flexible
  height_mm: 2.0
  width_mm: 1.0
  depth_mm: 10.0
tendons:
  FDP:
    insertion:
      phalanx: distal
      at: 9.75
      height_mm: 0.5
      width_mm: 1.0
  FDS:
    insertion:
      phalanx: middle
      at: 19.0
      height_mm: 0.5
      width_mm: 1.0
loading:
  tension_N: 6.323401111118884
  fds_share: 0.33337462524481376
  steps: 200
