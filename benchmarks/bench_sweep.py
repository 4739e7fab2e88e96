"""A sweep on local processes and on a Dask LocalCluster, in one run (python benchmarks/bench_sweep.py
[samples]): wall and CPU time of ``sweep problems/sweeps/orthosis-positions.yaml`` with that many
samples (default 10,000), each into a fresh folder, the compiled functions already cached."""

from __future__ import annotations

import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SWEEP = ROOT / "problems" / "sweeps" / "orthosis-positions.yaml"


def run(samples: int, out: Path, *extra) -> tuple[float, float]:
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    subprocess.run([sys.executable, "-m", "tpsopt", "sweep", str(SWEEP), "--samples", str(samples), "--out", str(out),
                    *extra], check=True, cwd=ROOT, capture_output=True)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime


def main(samples: int = 10_000) -> None:
    subprocess.run([sys.executable, "-m", "tpsopt", "compile", str(SWEEP)], check=True, cwd=ROOT, capture_output=True)
    with tempfile.TemporaryDirectory() as tmp:
        local = run(samples, Path(tmp) / "local")
        dask = run(samples, Path(tmp) / "dask", "--scheduler", "local")
    for label, (wall, cpu) in (("local processes", local), ("Dask LocalCluster", dask)):
        print(f"{samples:,} designs on {label}: {wall:.1f} s wall, {cpu:.1f} s CPU ({samples / wall:.0f} designs/s)")
    print(f"LocalCluster / local processes, wall time: {dask[0] / local[0]:.2f}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 10_000)
