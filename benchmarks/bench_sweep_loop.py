"""A sweep's CPU per design against a ``simulate`` loop's and the bare compiled loading's, in one
run (python benchmarks/bench_sweep_loop.py [--samples 20000] [--loop 300]).

The designs are those of ``problems/sweeps/orthosis-positions.yaml`` (A2, A4 and the FDP
insertion at Sobol positions, ROF at 5 and 8 N). Reported, CPU per design, the compiled functions
already cached (``tpsopt compile`` first):
- ``sweep`` of ``--samples`` designs as a process (start-up, workers, merge and figures included);
- a warm ``simulate(design, at=[5, 8])`` loop over the first ``--loop`` of them in this process;
- the bare 200-step compiled loading of the same designs (``design_loading_function`` mapped, from
  their unloaded states, best of three): what any evaluation of a design costs at least.
The sweep's ratio to the loop can be at most the loop's over the bare loading.
"""

from __future__ import annotations

import argparse
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bench_floor import bare_cpu  # noqa: E402

from tpsopt import simulate  # noqa: E402
from tpsopt.solvers.loading import plan_loading  # noqa: E402
from tpsopt.studies.sweep import designs, load_sweep, samples  # noqa: E402

SWEEP = ROOT / "problems" / "sweeps" / "orthosis-positions.yaml"


def sweep_cpu(count: int) -> float:
    """CPU seconds (the process and its workers) of ``sweep`` of ``count`` designs into a fresh folder."""
    with tempfile.TemporaryDirectory() as tmp:
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        subprocess.run([sys.executable, "-m", "tpsopt", "sweep", str(SWEEP), "--samples", str(count), "--out",
                        str(Path(tmp) / "out")], check=True, cwd=ROOT, capture_output=True)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime


def loop_cpu(built, at) -> float:
    """CPU seconds of one warm ``simulate`` of each design (after three rounds of warming)."""
    for d in built[:20] * 3:
        simulate(d, at=at)
    t = time.process_time()
    for d in built:
        simulate(d, at=at)
    return time.process_time() - t


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=20_000)
    parser.add_argument("--loop", type=int, default=300)
    args = parser.parse_args()
    subprocess.run([sys.executable, "-m", "tpsopt", "compile", str(SWEEP)], check=True, cwd=ROOT, capture_output=True)
    sweep = load_sweep(SWEEP)
    built = [d for d in designs(sweep, samples(sweep, 0, args.loop))[0] if d is not None]
    loop = loop_cpu(built, list(sweep.tensions_N)) / len(built)
    bare = bare_cpu([plan_loading(d) for d in built]) / len(built)
    swept = sweep_cpu(args.samples) / args.samples
    print(f"CPU per design: sweep of {args.samples:,} {swept * 1e3:.3f} ms; simulate loop of {len(built)} "
          f"{loop * 1e3:.3f} ms; bare compiled loading {bare * 1e3:.3f} ms")
    print(f"loop / sweep {loop / swept:.1f}x (aim 20x); loop / bare loading {loop / bare:.1f}x (the most any "
          f"sweep could reach); sweep / bare loading {swept / bare:.2f}")


if __name__ == "__main__":
    main()
