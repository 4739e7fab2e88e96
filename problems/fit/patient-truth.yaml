# yaml-language-server: $schema=../../tpsopt/schemas/design.schema.json
# The finger behind the shipped measurements (problems/fit/patient-measurements.csv): a stiff,
# flexed index finger (stiffness 1.3, 0.9, 0.7 N mm/deg, neutral 8, 18, 6 deg: values a fit should
# recover) on the orthosis layout, C-C with the FDP inserted at C. Not read by the fit.
name: patient (truth)
finger:
  stiffness_Nmm_per_deg: [1.3, 0.9, 0.7]
  neutral_deg: [8.0, 18.0, 6.0]
pulleys:
  - {name: A2, phalanx: proximal, at: C}
  - {name: A4, phalanx: middle, at: C}
tendons:
  FDP: {insertion: {phalanx: distal, at: C}}
loading: {tension_N: 5.0}
