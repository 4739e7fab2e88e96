"""Golden outputs of the command line: what main produced before the package was laid out by layer.

``python -m tests.golden`` rewrites ``tests/data/golden/*.json`` from the current code (run it only
when a change of results is intended and explained); ``tests/test_golden.py`` compares against them.
Each case runs a CLI command in-process and keeps the numbers a user reads from its JSON.
"""

from __future__ import annotations

import contextlib
import io
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PROBLEMS = ROOT / "problems"
GOLDEN = Path(__file__).resolve().parent / "data" / "golden"

SOLVE_PROBLEMS = sorted(p.name for p in PROBLEMS.glob("*.yaml"))
CHECKS = [("specs/orthosis-grasp.yaml", "paper/table2/row04.yaml"),
          ("specs/orthosis-grasp.yaml", "literature/iv-PD-PD-P-hume.yaml"),
          *[("literature/spec-9mm.yaml", f"literature/{p.name}")
            for p in sorted((PROBLEMS / "literature").glob("*.yaml")) if p.name != "spec-9mm.yaml"]]
PARETO = "pareto/orthosis-front.yaml"


def run_cli(args, out_dir) -> tuple[int, dict]:
    """Run ``python -m tpsopt ARGS`` in-process; its exit status and the JSON it printed."""
    from tpsopt.cli import main

    stdout = io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(io.StringIO()):
        code = main([*args, *(["--out", str(out_dir)] if out_dir else [])])
    text = stdout.getvalue()
    return code, (json.loads(text) if text.strip().startswith("{") else {"text": text})


def simulate_case(path: Path) -> dict:
    code, s = run_cli(["simulate", str(path), "--json"], None)
    return {"exit": code, "rof_deg": s["rof_deg"], "theta_deg": s["theta_deg"], "lock_tension_N": s["lock_tension_N"],
            "bowstringing_by_joint_mm": s["bowstringing_by_joint_mm"],
            "stress_by_pulley_MPa": s["stress_by_pulley_MPa"], "taut": s["taut"]}


def solve_case(name: str, out_dir) -> dict:
    return solve_numbers(*run_cli(["solve", str(PROBLEMS / name), "--json"], out_dir))


def solve_numbers(code: int, s: dict) -> dict:
    """The numbers of a solve's JSON that the golden file keeps."""
    return {"exit": code, "objective": s["objective"]["value"], "quantity": s["objective"]["quantity"],
            "rof_deg": s["rof_deg"], "bowstringing_mm": s["bowstringing_mm"],
            "pulley_stress_MPa": s["pulley_stress_MPa"], "tension_N": s["tension_N"], "design": s["design"]}


def check_case(spec: str, design: str) -> dict:
    code, r = run_cli(["check", str(PROBLEMS / spec), str(PROBLEMS / design), "--json"], None)
    return {"exit": code, "passed": r["passed"],
            "requirements": [{"requirement": q["requirement"], "value": q["value"], "passed": q["passed"]}
                             for q in r["requirements"]]}


def pareto_case(out_dir) -> dict:
    import csv

    code, _ = run_cli(["pareto", str(PROBLEMS / PARETO)], out_dir)
    with open(Path(out_dir) / "pareto.csv") as f:
        rows = list(csv.DictReader(f))
    keep = ("bound_bowstringing_mm_max", "verified", "non_dominated", "verified_bowstringing_mm")
    # the objective column is objective_rof_deg since the table names its unit (it was objective)
    return {"exit": code, "points": [{**{k: row[k] for k in keep},
                                      "objective": row.get("objective_rof_deg", row.get("objective"))}
                                     for row in rows]}


def paper_designs() -> list[Path]:
    return sorted((PROBLEMS / "paper").rglob("*.yaml"))


def write_all() -> None:
    import tempfile

    GOLDEN.mkdir(parents=True, exist_ok=True)
    sims = {str(p.relative_to(PROBLEMS)): simulate_case(p) for p in paper_designs()}
    with tempfile.TemporaryDirectory() as tmp:
        solves = {name: solve_case(name, Path(tmp) / name) for name in SOLVE_PROBLEMS}
        front = pareto_case(Path(tmp) / "front")
    checks = {f"{s} {d}": check_case(s, d) for s, d in CHECKS}
    for name, data in (("simulate", sims), ("solve", solves), ("pareto", front), ("check", checks)):
        (GOLDEN / f"{name}.json").write_text(json.dumps(data, indent=1, sort_keys=True) + "\n")


if __name__ == "__main__":
    sys.exit(write_all())
