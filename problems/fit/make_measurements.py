"""Write patient-measurements.csv: the truth design (patient-truth.yaml) loaded to 0.5-5 N in
0.5 N steps, its joint angles as a goniometer reads them (Gaussian noise, 0.5 deg standard
deviation) and the actuator's stroke (0.05 mm), seed 7. Run from the repository:
``python problems/fit/make_measurements.py``."""

from pathlib import Path

import numpy as np

import tpsopt

HERE = Path(__file__).resolve().parent
TENSIONS_N = [0.5 * k for k in range(1, 11)]
ANGLE_NOISE_DEG, STROKE_NOISE_MM, SEED = 0.5, 0.05, 7

result = tpsopt.simulate(tpsopt.load_design(HERE / "patient-truth.yaml"), tension_N=5.0, at=TENSIONS_N)
rng = np.random.default_rng(SEED)
rows = ["tension_N,theta_MCP_deg,theta_PIP_deg,theta_DIP_deg,stroke_mm"]
for t in TENSIONS_N:
    k = result.index_at(t)
    angles = [result.column(f"theta_{j}_deg")[k] + rng.normal(0, ANGLE_NOISE_DEG) for j in ("MCP", "PIP", "DIP")]
    stroke = result.column("stroke_mm")[k] + rng.normal(0, STROKE_NOISE_MM)
    rows.append(",".join(f"{v:.3f}" for v in (t, *angles, stroke)))
(HERE / "patient-measurements.csv").write_text("\n".join(rows) + "\n")
