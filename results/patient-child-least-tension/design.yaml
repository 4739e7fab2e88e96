# The optimum of problems/patient-child-least-tension.yaml, as a plain design file.
name: patient-child-least-tension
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
  at: 8.499982468110641
  kind: annular
  height_mm: 0.5
  width_mm: 1.0
  depth_mm: 10.0
- name: A4
  phalanx: middle
  at: 5.658978170877608
  kind: annular
  height_mm: 0.5
  width_mm: 1.0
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
      at: 12.672438639229448
      height_mm: 0.5
      width_mm: 1.0
loading:
  tension_N: 7.2893961326850665
  fds_share: 0.4969358235580462
  steps: 200
