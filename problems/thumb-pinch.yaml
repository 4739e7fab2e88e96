# yaml-language-server: $schema=../tpsopt/schemas/problem.schema.json
# A pinch against the thumb: a 20 mm pad (a cylinder, the thumb's tip held still) in the
# fingertip's way, with friction 0.8 (skin on skin). The fingertip sticks where it first touches
# (tpsopt.solvers.pinch), and the object pushes back with whatever force holding it needs. The
# least actuator tension for a 5 N pinch force (normal to the pad) held within the friction cone,
# A2's position free. (A plane that faced the fingertip's path would cut the straight finger: a
# plane extends without end; and a frictionless fingertip slides off a plane.)
name: thumb-pinch
pulleys:
  - {name: A2, phalanx: proximal, at: {free: [15.0, 30.0], start: C}}
  - {name: A4, phalanx: middle, at: C}
tendons:
  FDP: {insertion: {phalanx: distal, at: C}}
object: {kind: cylinder, diameter_mm: 20.0, centre_mm: [-3.28, -23.26], friction: 0.8}
loading: {tension_N: {free: [5.0, 40.0], start: 12.0}}
objective: {minimize: tension}
constraints: {pinch_force_N_min: 5.0}
