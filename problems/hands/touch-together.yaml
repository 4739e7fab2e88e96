# yaml-language-server: $schema=../../tpsopt/schemas/hand.schema.json
# The two-finger glove of two-finger-differential.yaml for a hand whose middle finger is spastic
# (its joints twice as stiff as Table 1's, an illustrative value): with an even whiffletree its
# fingertip reaches the 60 mm cylinder 4.6 mm of the motor's stroke after the index's. The
# whiffletree's ratio is free: the index's share r of the motor's tension (the middle's 1 - r),
# chosen so that both fingertips touch at the same stroke (the spread of the two touches least),
# within 1 mm of each other in any case, each finger's bowstringing at most 11 mm.
name: touch-together
fingers:
  index:
    base_mm: [0.0, 0.0, 0.0]
    finger: {hand: {length_mm: 182.0}, digit: index, extension_limits_deg: [0, 0, 0]}
    pulleys: [{name: A2, phalanx: proximal, at: C}, {name: A4, phalanx: middle, at: C}]
    tendons: {FDP: {insertion: {phalanx: distal, at: C}}}
  middle:
    base_mm: [2.0, 0.0, 21.0]
    finger: {hand: {length_mm: 182.0}, digit: middle, extension_limits_deg: [0, 0, 0],
             stiffness_Nmm_per_deg: [1.9, 1.2, 1.2]}
    pulleys: [{name: A2, phalanx: proximal, at: C}, {name: A4, phalanx: middle, at: C}]
    tendons: {FDP: {insertion: {phalanx: distal, at: C}}}
actuators:
  motor:
    routing: differential
    tendons:
      - {finger: index, tendon: FDP, ratio: {free: [0.2, 0.8], start: 0.5}}
      - {finger: middle, tendon: FDP}
    tension_N_max: 40.0
    stroke_mm_max: 40.0
object: {kind: cylinder, diameter_mm: 60.0, centre_mm: [40.0, -40.0]}
loading: {control: tension, tension_N: {motor: 20.0}, steps: 200}
objective: {minimize: fingertip_touch_spread}
constraints: {fingertip_touch_spread_mm_max: 1.0, bowstringing_mm_max: 11.0}
