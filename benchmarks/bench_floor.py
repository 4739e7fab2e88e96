"""A batch's compiled summary function against the bare compiled loading, in one run
(python benchmarks/bench_floor.py [--designs 2000]).

For C-C-C (Table 2 row 10) and CD~-CD~-C (row 3), the designs of ``bench_batch.py`` (A2 and A4 at
random): the CPU time per design of ``summary_function`` mapped over them (the unloaded state, the
200 steps, each joint's exact lock state, the exact state at the target and the outputs: what a
batch row needs) and of the bare 200-step loading alone (``design_loading_function``, from their
unloaded states), both compiled, best of three. The ratio is the summary's cost over the floor.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402
from bench_batch import family  # noqa: E402

from tpsopt.solvers.batch import plan_columns  # noqa: E402
from tpsopt.solvers.functions import (  # noqa: E402
    compiled_function,
    design_loading_function,
    guess_function,
    newton_function,
    summary_function,
)
from tpsopt.solvers.loading import CONTACT_MM, RESIDUAL_TOLERANCE, plan_loading  # noqa: E402


def best_cpu(fn, *args, repeats: int = 3) -> float:
    fn(*args)
    times = []
    for _ in range(repeats):
        t = time.process_time()
        fn(*args)
        times.append(time.process_time() - t)
    return min(times)


def bare_cpu(plans) -> float:
    """CPU seconds of the bare compiled 200-step loading of every planned design (one layout),
    mapped, from each design's unloaded state, best of three: what any evaluation costs at least."""
    layout, steps, n = plans[0].run.layout, len(plans[0].tensions), len(plans)
    p, share, tensions = plan_columns(plans)
    guess, newton = compiled_function(guess_function(layout)), compiled_function(newton_function(layout))
    x0 = np.column_stack([np.asarray(newton(guess(plan.run.p), plan.run.p, 0.0, plan.run.share, np.zeros(3))[0])
                          for plan in plans])
    return best_cpu(compiled_function(design_loading_function(layout, steps)).map(n), x0, tensions, p, share)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--designs", type=int, default=2000)
    n = parser.parse_args().designs
    for label, row in (("C-C-C", "row10.yaml"), ("CD~-CD~-C", "row03.yaml")):
        plans = [plan_loading(d) for d in family(row, n)]
        layout, steps = plans[0].run.layout, len(plans[0].tensions)
        p, share, tensions = plan_columns(plans)
        summary, _ = summary_function(layout, steps, 1, RESIDUAL_TOLERANCE, CONTACT_MM)
        whole = best_cpu(compiled_function(summary).map(n), p, share, tensions,
                         np.array([[plan.target for plan in plans]]), np.array([[plan.target for plan in plans]]))
        bare = bare_cpu(plans)
        print(f"{label:10s} summary {whole / n * 1e3:.3f} ms per design, bare loading {bare / n * 1e3:.3f} ms "
              f"(ratio {whole / bare:.2f}); {n / whole:.0f} designs per CPU-second through the summary")


if __name__ == "__main__":
    main()
