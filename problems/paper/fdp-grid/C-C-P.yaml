# yaml-language-server: $schema=../../../tpsopt/schemas/design.schema.json
# FDP with one pulley per phalanx (the paper's Figs. 7-9): A2 at C, A4 at C, FDP-TAP at P.
# Defaults: h0 = 0.5 mm, w0 = 1 mm, e0 = 4 mm.
name: C-C-P
pulleys:
  - {name: A2, phalanx: proximal, at: C}
  - {name: A4, phalanx: middle, at: C}
tendons:
  FDP: {insertion: {phalanx: distal, at: P}}
loading: {tension_N: 8.0, steps: 200}
