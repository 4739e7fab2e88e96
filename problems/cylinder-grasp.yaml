# yaml-language-server: $schema=../tpsopt/schemas/problem.schema.json
# A wrap grasp: a 40 mm cylinder (a can, held in place by the palm and the other fingers) in front
# of the palm, touched by the phalanges' palmar surfaces (frictionless contacts, one per phalanx).
# The most grasp force (the sum of the cylinder's normal pushes) at 8 N with bowstringing at most
# 9 mm, the A-pulley positions free.
name: cylinder-grasp
pulleys:
  - {name: A2, phalanx: proximal, at: {free: [2.5, 39.5], start: C}}
  - {name: A4, phalanx: middle, at: {free: [2.5, 24.5], start: C}}
tendons:
  FDP: {insertion: {phalanx: distal, at: C}}
object: {kind: cylinder, diameter_mm: 40.0, centre_mm: [30.0, -26.0], friction: 0.5}
loading: {tension_N: 8.0}
objective: {maximize: grasp_force}
constraints: {bowstringing_mm_max: 9.0}
