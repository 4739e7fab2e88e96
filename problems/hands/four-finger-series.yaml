# yaml-language-server: $schema=../../tpsopt/schemas/hand.schema.json
# A four-finger glove on one cable: the motor's cable runs through the index, middle, ring and
# little fingers' FDP channels in turn (a series routing: the same tension in each finger, the
# motor's stroke the sum of the four excursions), loaded by the motor's stroke (a position-
# controlled servo), closing on an 80 mm ball held in front of the palm. Fingers from a 182 mm hand
# (Buchholz, Armstrong and Goldstein 1992), 20 mm apart across the hand, the little finger set
# back 8 mm; each with A2 and A4 rings at the middle of its phalanges and an MCP stop at straight.
# The ball's section in each finger's plane is smaller for the outer fingers (53 mm against
# 77 mm): they close further before they touch.
name: four-finger-series
fingers:
  index:
    base_mm: [0.0, 0.0, 0.0]
    finger: {hand: {length_mm: 182.0}, digit: index, extension_limits_deg: [0, 0, 0]}
    pulleys: [{name: A2, phalanx: proximal, at: C}, {name: A4, phalanx: middle, at: C}]
    tendons: {FDP: {insertion: {phalanx: distal, at: C}}}
  middle:
    base_mm: [2.0, 0.0, 20.0]
    finger: {hand: {length_mm: 182.0}, digit: middle, extension_limits_deg: [0, 0, 0]}
    pulleys: [{name: A2, phalanx: proximal, at: C}, {name: A4, phalanx: middle, at: C}]
    tendons: {FDP: {insertion: {phalanx: distal, at: C}}}
  ring:
    base_mm: [0.0, 0.0, 40.0]
    finger: {hand: {length_mm: 182.0}, digit: ring, extension_limits_deg: [0, 0, 0]}
    pulleys: [{name: A2, phalanx: proximal, at: C}, {name: A4, phalanx: middle, at: C}]
    tendons: {FDP: {insertion: {phalanx: distal, at: C}}}
  little:
    base_mm: [-8.0, 0.0, 60.0]
    finger: {hand: {length_mm: 182.0}, digit: little, extension_limits_deg: [0, 0, 0]}
    pulleys: [{name: A2, phalanx: proximal, at: C}, {name: A4, phalanx: middle, at: C}]
    tendons: {FDP: {insertion: {phalanx: distal, at: C}}}
actuators:
  servo:
    routing: series
    tendons:
      - {finger: index, tendon: FDP}
      - {finger: middle, tendon: FDP}
      - {finger: ring, tendon: FDP}
      - {finger: little, tendon: FDP}
    tension_N_max: 30.0
    stroke_mm_max: 60.0
object: {kind: sphere, diameter_mm: 80.0, centre_mm: [40.0, -52.0, 30.0]}
loading: {control: stroke, stroke_mm: {servo: 40.0}, steps: 200}
