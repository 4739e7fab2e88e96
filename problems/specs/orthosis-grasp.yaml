# yaml-language-server: $schema=../../tpsopt/schemas/spec.schema.json
# A designer's spec for a hand orthosis (the issue's example): at 8 N, ROF of 240 deg or more,
# bowstringing at most 9 mm, pulley stress at most 2.5 MPa, and a grasp posture at 5 N.
name: orthosis grasp spec
tension_N: 8.0
requirements:
  rof_deg_min: 240.0
  bowstringing_mm_max: 9.0
  pulley_stress_MPa_max: 2.5
  posture: {tension_N: 5.0, theta_deg_min: {MCP: 30.0, PIP: 60.0}}
