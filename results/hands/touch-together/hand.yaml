# touch-together at its solved ratio (python -m tpsopt solve): a tpsopt hand file
name: touch-together
fingers:
  index:
    finger:
      hand:
        length_mm: 182.0
      digit: index
      extension_limits_deg:
      - 0
      - 0
      - 0
    pulleys:
    - name: A2
      phalanx: proximal
      at: C
    - name: A4
      phalanx: middle
      at: C
    tendons:
      FDP:
        insertion:
          phalanx: distal
          at: C
    base_mm:
    - 0.0
    - 0.0
    - 0.0
  middle:
    finger:
      hand:
        length_mm: 182.0
      digit: middle
      extension_limits_deg:
      - 0
      - 0
      - 0
      stiffness_Nmm_per_deg:
      - 1.9
      - 1.2
      - 1.2
    pulleys:
    - name: A2
      phalanx: proximal
      at: C
    - name: A4
      phalanx: middle
      at: C
    tendons:
      FDP:
        insertion:
          phalanx: distal
          at: C
    base_mm:
    - 2.0
    - 0.0
    - 21.0
actuators:
  motor:
    routing: differential
    tendons:
    - finger: index
      tendon: FDP
      ratio: 0.3246750432852352
    - finger: middle
      tendon: FDP
      ratio: 0.6753249567147648
    tension_N_max: 40.0
    stroke_mm_max: 40.0
object:
  kind: cylinder
  diameter_mm: 60.0
  centre_mm:
  - 40.0
  - -40.0
loading:
  control: tension
  tension_N:
    motor: 20.0
  steps: 200
