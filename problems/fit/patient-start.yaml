# yaml-language-server: $schema=../../tpsopt/schemas/design.schema.json
# The same orthosis on the paper's average finger (Table 1: stiffness 0.95, 0.60, 0.60 N mm/deg,
# neutral 0 deg): the start of `python -m tpsopt fit problems/fit/patient-measurements.csv
# problems/fit/patient-start.yaml`, which estimates the patient's stiffnesses and neutral angles.
name: patient
pulleys:
  - {name: A2, phalanx: proximal, at: C}
  - {name: A4, phalanx: middle, at: C}
tendons:
  FDP: {insertion: {phalanx: distal, at: C}}
loading: {tension_N: 5.0}
