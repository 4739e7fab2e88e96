# yaml-language-server: $schema=../tpsopt/schemas/problem.schema.json
# A glove-like routing with friction: the tendon runs through guides (annular pulleys) on each
# phalanx and over the ground pulley, each with a Coulomb coefficient of 0.2 (fabric on a PTFE
# tube; the paper's model has none). The least actuator tension for full flexion (270 deg) with
# the guides' positions free and bowstringing at most 10 mm, and a limit on the release: let go,
# the finger must start to open again above 9 N (friction holds it flexed while the pull falls;
# unlimited, the optimum holds until 8.27 N). `simulate` of the solved design releases it
# (loading.release) and reports the hysteresis.
name: friction-glove
finger: {ground_friction: 0.2}
pulleys:
  - {name: A2, phalanx: proximal, at: {free: [2.5, 39.5], start: C}, width_mm: 2.0, friction: 0.2}
  - {name: A4, phalanx: middle, at: {free: [2.5, 24.5], start: C}, width_mm: 2.0, friction: 0.2}
tendons:
  FDP: {insertion: {phalanx: distal, at: {free: [2.5, 17.0], start: C}}}
loading: {tension_N: {free: [2.0, 30.0], start: 12.0}, release: true}
objective: {minimize: tension}
constraints: {rof_deg_min: 270.0, bowstringing_mm_max: 10.0, release_extends_N_min: 9.0}
