# yaml-language-server: $schema=../../tpsopt/schemas/design.schema.json
# A snap-through that tension control cannot pass: the paper's C-C-C layout (Table 2 row 10)
# pressing a spring-loaded lever at its fingertip, a fixed 0.3 N pushing dorsally there. The
# lever's resisting moment shrinks as the finger flexes (its arm about the joints shortens), so
# past about 3.5 N the finger needs less tension to flex further: a tension-controlled loading
# stops at the fold; a position-controlled actuator (control: stroke) goes straight through it,
# and the summary says where tension control would jump.
name: snap-through lever (C-C-C, 0.3 N at the fingertip)
pulleys:
  - {name: A2, phalanx: proximal, at: C}
  - {name: A4, phalanx: middle, at: C}
tendons:
  FDP: {insertion: {phalanx: distal, at: C}}
loads:
  - {phalanx: distal, at: D, force_N: [0.0, 0.3]}
loading: {control: stroke, stroke_mm: [10, 20, 36], steps: 200}
actuator: {tension_N_max: 10, stroke_mm_max: 40}
