# yaml-language-server: $schema=../../tpsopt/schemas/hand.schema.json
# A two-finger glove: one motor pulls the index and middle fingers' FDP tendons through a
# whiffletree (a differential: each tendon carries half the motor's tension, the motor's stroke is
# the mean of the tendons' strokes), closing on a 60 mm cylinder held across the hand in front of
# the palm. Fingers from a 182 mm hand (Buchholz, Armstrong and Goldstein 1992), the glove's
# A2 and A4 rings at the middle of their phalanges. The middle finger is longer: it reaches the
# cylinder first, and the differential lets the index close on after it is blocked.
name: two-finger-differential
fingers:
  index:
    base_mm: [0.0, 0.0, 0.0]
    finger: {hand: {length_mm: 182.0}, digit: index, extension_limits_deg: [0, 0, 0]}
    pulleys:
      - {name: A2, phalanx: proximal, at: C}
      - {name: A4, phalanx: middle, at: C}
    tendons:
      FDP: {insertion: {phalanx: distal, at: C}}
  middle:
    base_mm: [2.0, 0.0, 21.0]
    finger: {hand: {length_mm: 182.0}, digit: middle, extension_limits_deg: [0, 0, 0]}
    pulleys:
      - {name: A2, phalanx: proximal, at: C}
      - {name: A4, phalanx: middle, at: C}
    tendons:
      FDP: {insertion: {phalanx: distal, at: C}}
actuators:
  motor:
    routing: differential
    tendons:
      - {finger: index, tendon: FDP, ratio: 0.5}
      - {finger: middle, tendon: FDP, ratio: 0.5}
    tension_N_max: 40.0
    stroke_mm_max: 40.0
object: {kind: cylinder, diameter_mm: 60.0, centre_mm: [40.0, -40.0]}
loading: {control: tension, tension_N: {motor: 20.0}, steps: 200}
