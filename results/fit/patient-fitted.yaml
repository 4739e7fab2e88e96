# patient: a tpsopt design file (mm, N, deg, MPa)
name: patient
finger:
  lengths_mm:
  - 42.0
  - 27.0
  - 19.5
  flexure_length_mm: 5.0
  bone_width_mm: 7.0
  stiffness_Nmm_per_deg:
  - 1.2940246027499256
  - 0.8968806050286826
  - 0.7008551063361708
  neutral_deg:
  - 7.732632496661652
  - 17.80043849891672
  - 5.811533451306113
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
  at: 21.0
  kind: annular
  height_mm: 0.5
  width_mm: 1.0
  depth_mm: 10.0
- name: A4
  phalanx: middle
  at: 13.5
  kind: annular
  height_mm: 0.5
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
  tension_N: 5.0
  steps: 200
