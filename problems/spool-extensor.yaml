# yaml-language-server: $schema=../tpsopt/schemas/problem.schema.json
# One spool for flexor and extensor, its radius ratio chosen by solve: the spool-flexor-extensor
# finger (problems/actuator/spool-flexor-extensor.yaml: spastic, on stops, a 0.5 N/mm return cable
# preloaded to 2 N) at 12 N. A larger ratio pays the extensor out faster, so it fights the flexor
# less (more ROF) but may go slack; the extensor must stay at least 1.5 N taut over the whole
# motion and pull at most 4 N. Maximise the ROF over the ratio.
name: spool-extensor
finger:
  stiffness_Nmm_per_deg: [1.4, 0.9, 0.9]
  neutral_deg: [10.0, 20.0, 10.0]
  extension_limits_deg: [0.0, 0.0, 0.0]
pulleys:
  - {name: A2, phalanx: proximal, at: C}
  - {name: A4, phalanx: middle, at: C}
tendons:
  FDP: {insertion: {phalanx: distal, at: C}}
  extensor: {insertion: {phalanx: distal}, preload_N: 2.0, stiffness_N_per_mm: 0.5, moment_arm_mm: 4.0,
             spool_ratio: {free: [0.2, 0.8], start: 0.4}}
loading: {tension_N: 12.0}
actuator: {stiffness_N_per_mm: 50.0}
objective: {maximize: rof}
constraints: {extensor_least_tension_N_min: 1.5, extensor_greatest_tension_N_max: 4.0}
