# yaml-language-server: $schema=../../tpsopt/schemas/design.schema.json
# A valid design (from tests/random_designs.py, seed 0, draw 88) in which the flexible pulley P1
# and the annular M0 meet across the flexed PIP near 8.4 N: their bars block the joint, which
# tpsopt then locks there (``pulley_contacts`` in the summary).
name: pulleys that meet
finger:
  stiffness_Nmm_per_deg: [1.259, 0.651, 0.592]
pulleys:
- {name: P0, phalanx: proximal, at: 17.328, kind: flexible, height_mm: 0.656, width_mm: 1.129}
- {name: P1, phalanx: proximal, at: 36.698, kind: flexible, height_mm: 1.9, width_mm: 0.874}
- {name: M0, phalanx: middle, at: 5.827, kind: annular, height_mm: 1.194, width_mm: 1.521}
tendons:
  FDP:
    insertion: {phalanx: distal, at: 6.874}
  FDS:
    insertion: {phalanx: middle, at: 8.588}
loading: {tension_N: 8.89, steps: 200, fds_share: 0.272}

