# yaml-language-server: $schema=../../tpsopt/schemas/design.schema.json
# A valid design (four flexible pulleys, both tendons; found by a seeded random search) whose
# loading stops near 2.25 N: past there Newton finds no equilibrium next to the last state, even
# with steps 256 times smaller (the equilibrium path may fold). Used to test how a solver failure
# is reported and written; if tpsopt learns to pass this point, pick another such design.
name: folding design
pulleys:
- {name: P0, phalanx: proximal, at: 13.22, kind: flexible, height_mm: 4.61, width_mm: 2.44}
- {name: P1, phalanx: proximal, at: 32.63, kind: flexible, height_mm: 1.83, width_mm: 1.99}
- {name: P2, phalanx: proximal, at: 36.51, kind: flexible, height_mm: 3.81, width_mm: 1.98}
- {name: M0, phalanx: middle, at: 15.92, kind: flexible, height_mm: 1.0, width_mm: 0.9}
tendons:
  FDP:
    insertion: {phalanx: distal, at: 7.63}
  FDS:
    insertion: {phalanx: middle, at: 22.96}
