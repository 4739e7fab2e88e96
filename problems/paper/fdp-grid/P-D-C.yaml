# yaml-language-server: $schema=../../../tpsopt/schemas/design.schema.json
# FDP with one pulley per phalanx (the paper's Figs. 7-9): A2 at P, A4 at D, FDP-TAP at C.
# Defaults: h0 = 0.5 mm, w0 = 1 mm, e0 = 4 mm.
name: P-D-C
pulleys:
  - {name: A2, phalanx: proximal, at: P}
  - {name: A4, phalanx: middle, at: D}
tendons:
  FDP: {insertion: {phalanx: distal, at: C}}
loading: {tension_N: 8.0, steps: 200}
