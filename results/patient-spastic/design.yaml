# The optimum of problems/patient-spastic.yaml, as a plain design file.
name: patient-spastic
finger:
  lengths_mm:
  - 42.0
  - 27.0
  - 19.5
  flexure_length_mm: 5.0
  bone_width_mm: 7.0
  stiffness_Nmm_per_deg:
  - 1.4
  - 0.9
  - 0.9
  neutral_deg:
  - 10.0
  - 20.0
  - 10.0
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
  at: 30.0
  kind: annular
  height_mm: 0.5
  width_mm: 1.0
  depth_mm: 10.0
- name: C1
  phalanx: proximal
  at: 35.09312160864162
  kind: flexible
  height_mm: 2.0
  width_mm: 1.0
  depth_mm: 10.0
- name: A4
  phalanx: middle
  at: 12.171007312257883
  kind: annular
  height_mm: 0.5
  width_mm: 1.0
  depth_mm: 10.0
- name: C3
  phalanx: middle
  at: 21.847598761248932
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
loading:
  tension_N: 8.0
  steps: 200
