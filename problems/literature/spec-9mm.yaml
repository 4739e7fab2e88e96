# yaml-language-server: $schema=../../tpsopt/schemas/spec.schema.json
# The paper's limits for a small-bowstringing design (its Discussion): Bw <= 9 mm, "a limit obtained
# as the sum of bone semi-width 3.5 mm, pulley height 2 mm and 3 mm of clearance", with a high ROF
# at 8 N and full flexion by 10.1 N (what its recommended CD~-CD~-C needs).
name: paper's 9 mm bowstringing limit
tension_N: 8.0
requirements:
  rof_deg_min: 240.0
  bowstringing_mm_max: 9.0
  pulley_stress_MPa_max: 2.5
  full_flexion_tension_N_max: 10.5
