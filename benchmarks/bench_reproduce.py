"""Speed of ``reproduce`` (run by hand: python benchmarks/bench_reproduce.py): the study's
simulations cold (building every layout's functions) and warm, and the tables and figures."""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tpsopt.output.folders import write_reproduction  # noqa: E402
from tpsopt.studies.paper import read_reference, run_study  # noqa: E402


def main():
    problems = ROOT / "problems" / "paper"
    t = time.perf_counter()
    study = run_study(problems, ROOT / "problems" / "literature")
    cold = time.perf_counter() - t
    t = time.perf_counter()
    study = run_study(problems, ROOT / "problems" / "literature")
    warm = time.perf_counter() - t
    reference = read_reference(problems / "table2" / "paper-table2.csv")
    t = time.perf_counter()
    with tempfile.TemporaryDirectory() as out:
        write_reproduction(study, reference, Path(out) / "paper")
    files = time.perf_counter() - t
    print(f"{len(study.results)} configurations: simulations cold {cold:.2f} s, warm {warm:.2f} s; "
          f"tables, claims and figures {files:.2f} s")


if __name__ == "__main__":
    main()
