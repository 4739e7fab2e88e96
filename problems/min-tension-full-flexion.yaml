# yaml-language-server: $schema=../tpsopt/schemas/problem.schema.json
# The least FDP tension for full flexion (270 deg) with bowstringing at most 9 mm at every joint.
# Start: the paper's recommended CD~-CD~-C (w_a = 2 mm, flexible C-pulleys h_c = 2 mm, 10% offsets),
# which needs 10.1 N and bowstrings 9.01 mm at the MCP.
name: min-tension-full-flexion
pulleys:
  - {name: A2, phalanx: proximal, at: {free: [2.5, 30.0], start: 21.0}, width_mm: 2.0}
  - {name: C1, phalanx: proximal, at: {free: [25.0, 39.5], start: 35.8}, kind: flexible, height_mm: 2.0}
  - {name: A4, phalanx: middle, at: {free: [2.5, 18.0], start: 13.5}, width_mm: 2.0}
  - {name: C3, phalanx: middle, at: {free: [15.0, 24.5], start: 22.3}, kind: flexible, height_mm: 2.0}
tendons:
  FDP: {insertion: {phalanx: distal, at: {free: [3.0, 17.0], start: 9.75}}}
loading: {tension_N: {free: [2.0, 15.0], start: 10.5}}
objective: {minimize: tension}
constraints: {rof_deg_min: 270.0, bowstringing_mm_max: 9.0}
starts: {count: 4, seed: 2}
