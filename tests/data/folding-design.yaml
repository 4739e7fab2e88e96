# A valid design whose equilibrium path folds near 4.8 N (found by a seeded random search of
# two-pulley layouts): tension-controlled loading cannot pass the fold, so `simulate` stops there
# and reports a solver failure. Used to test how a failure is reported and written.
name: folding design
pulleys:
  - {name: P0, phalanx: proximal, at: 34.98, height_mm: 4.57}
  - {name: M0, phalanx: middle, at: 5.05, height_mm: 4.51, kind: flexible}
  - {name: M1, phalanx: middle, at: 10.9, height_mm: 1.69, kind: flexible}
tendons:
  FDP: {insertion: {phalanx: distal, at: 3.26}}
loading: {tension_N: 8.0}
