# yaml-language-server: $schema=../../tpsopt/schemas/design.schema.json
# One spool for flexor and extensor: the extensor-return finger (spastic, on stops at 0 deg), its
# dorsal return cable (0.5 N/mm at 4 mm, 2 N preload) wound on the FDP's spool at radius ratio
# 0.45: as the motor pulls the FDP in, it pays the extensor out by 0.45 times as much, so the
# extensor's tension follows from its stiffness and the mismatch of the two excursions (a cable:
# never below 0). simulate reports the extensor's tension over the motion.
name: spool flexor-extensor (ratio 0.45)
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
             spool_ratio: 0.45}
loading: {tension_N: 12.0}
actuator: {stiffness_N_per_mm: 50.0}
