# The optimum of problems/patient-child-rof.yaml, as a plain design file.
name: patient-child-rof
finger:
  lengths_mm:
  - 32.0
  - 20.0
  - 16.0
  flexure_length_mm: 5.0
  bone_width_mm: 6.0
  stiffness_Nmm_per_deg:
  - 1.2
  - 0.8
  - 0.8
  neutral_deg:
  - 10.0
  - 15.0
  - 5.0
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
  at: 7.633241127901745
  kind: annular
  height_mm: 0.5
  width_mm: 2.0
  depth_mm: 10.0
- name: A4
  phalanx: middle
  at: 7.633241175968696
  kind: annular
  height_mm: 0.5
  width_mm: 2.0
  depth_mm: 10.0
tendons:
  FDP:
    insertion:
      phalanx: distal
      at: 8.0
      height_mm: 0.5
      width_mm: 1.0
  FDS:
    insertion:
      phalanx: middle
      at: 13.266533947365003
      height_mm: 0.5
      width_mm: 1.0
loading:
  tension_N: 10.0
  fds_share: 0.6221262794038256
  steps: 200
