# yaml-language-server: $schema=../../tpsopt/schemas/problem.schema.json
# The last step of the README's worked example: the orthosis solved for the fitted finger. Its
# finger block is the fit's estimate (python -m tpsopt fit problems/fit/patient-measurements.csv
# problems/fit/patient-start.yaml --out results/fit/patient-fitted.yaml), rounded to what the data
# support (every value inside its 95 % interval: tests/test_fit.py checks it); the layout and the
# limits are the orthosis example's (max ROF at 8 N, Bw at most 9 mm).
name: orthosis-for-patient
finger:
  stiffness_Nmm_per_deg: [1.294, 0.897, 0.701]
  neutral_deg: [7.73, 17.80, 5.81]
pulleys:
  - {name: A2, phalanx: proximal, at: {free: [2.5, 39.5], start: C}}
  - {name: A4, phalanx: middle, at: {free: [2.5, 24.5], start: C}}
tendons:
  FDP: {insertion: {phalanx: distal, at: {free: [2.5, 17.0], start: C}}}
loading: {tension_N: 8.0}
objective: {maximize: rof}
constraints: {bowstringing_mm_max: 9.0}
