# yaml-language-server: $schema=../../../tpsopt/schemas/design.schema.json
# FDS with one pulley (the paper's Fig. 10): A2 at P, FDS-TAP at D on the middle phalanx.
# Defaults: h0 = 0.5 mm, w0 = 1 mm, e0 = 4 mm.
name: P-D-
pulleys:
  - {name: A2, phalanx: proximal, at: P}
tendons:
  FDS: {insertion: {phalanx: middle, at: D}}
loading: {tension_N: 8.0, steps: 200}
