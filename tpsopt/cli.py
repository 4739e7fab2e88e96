"""Command line: a table of subcommands, each parsing its arguments and calling the library.

Exit status: 0 success, 1 a solver failure (partial results kept and marked), 2 bad input,
3 no verified optimum (``solve``).
"""

from __future__ import annotations

import argparse
import errno
import os
import sys
from pathlib import Path

from tpsopt import settings
from tpsopt.control import Interrupted, interruptible
from tpsopt.design.errors import LIMITS, RANGES, ConfigError
from tpsopt.design.schema import is_hand, load_design, read_yaml
from tpsopt.files import WriteError, is_special, safe_name
from tpsopt.output.atomic import json_text


class UsageError(Exception):
    """Bad command-line input; reported in one line with exit status 2."""


def _within(kind: str, what: str, unit: str):
    """An argparse type: a number within ``RANGES[kind]`` (a tension in N, a stroke in mm)."""
    low, high = RANGES[kind]

    def parse(text):
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be {what} in {unit}; got {text!r}") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"must be {what} from {low:g} to {high:g} {unit}; got {text}")
        return value

    return parse


def _positive():
    return _within("tension_N", "a tension", "N")


_stroke = _within("stroke_mm", "a stroke", "mm")


def _at_most(values, option: str, limit: int) -> None:
    if values and len(values) > limit:
        raise UsageError(f"{option}: at most {limit} tensions; got {len(values)}")


def _writable_folder(path: Path, option: str) -> Path:
    """Check an output folder before any work: not a file, and creatable or writable."""
    if path.exists() and not path.is_dir():
        raise UsageError(f"{option}: {path} exists and is not a folder; give a folder (it is created if needed)")
    _writable_parent(path if path.is_dir() else path.parent, option)
    return path


# The errors of a write that the disk or device refused (full, quota, too large, I/O).
WRITE_ERRNOS = (errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EIO)


def _flush_output() -> None:
    """Standard output written out now, so that a full disk or a closed reader is this run's error
    (a write failure, exit 1; a closed pipe ends quietly), not an exception at exit."""
    try:
        sys.stdout.flush()
    except BrokenPipeError:
        raise
    except OSError as exc:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # the exit's own flush then succeeds
        raise WriteError(f"cannot write the standard output: {exc.strerror or exc}") from None


def _writable_file(path: Path, option: str) -> Path:
    """Check an output file before any work: not a folder, and in a writable folder."""
    if path.is_dir():
        raise UsageError(f"{option}: {path} is a folder; give a file name")
    if is_special(path):  # a device or FIFO: written to, not replaced (tpsopt.files)
        if not os.access(path, os.W_OK):
            raise UsageError(f"{option}: cannot write {path} (permission denied)")
        return path
    _writable_parent(path.parent, option)
    return path


def _writable_parent(folder: Path, option: str) -> None:
    existing = folder
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        raise UsageError(f"{option}: {existing} is a file, not a folder")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise UsageError(f"{option}: cannot write in {existing} (permission denied or a read-only file system)")


# simulate


def _setup_simulate(p):
    p.add_argument("design", help="design file (YAML), or a hand file (several fingers on shared actuators)")
    p.add_argument("--tension", type=_positive(), help="final tension of the more loaded tendon, N")
    p.add_argument("--at", type=_positive(), nargs="+", metavar="T", help="report the ROF at these tensions, N")
    p.add_argument("--json", action="store_true", help="print only the summary, as one JSON object")
    p.add_argument("--release", action="store_true",
                   help="then release the tendon back to zero tension (with friction: stick, slide back, hysteresis); "
                        "a design's loading.release or loading.tensions_N does this without the option")
    p.add_argument("--stroke", type=_stroke, nargs="+", metavar="MM",
                   help="load by the actuator's stroke instead, to the largest of these strokes (mm), reported at "
                        "each: passes folds (snap-throughs) that tension control cannot")
    p.add_argument("--out", type=Path, help="folder for curve.csv, summary.json, flexion.png, force-stroke.png and "
                                            "finger.png")


def _run_simulate(args) -> int:
    from tpsopt.output.text import format_summary
    from tpsopt.solvers.simulation import simulate

    _at_most(args.at, "--at", LIMITS["tensions"])
    data = read_yaml(args.design, "design")
    if is_hand(data):
        return _run_simulate_hand(args, data)
    design = load_design(args.design, data)
    if args.out:
        _writable_folder(args.out, "--out")
    if args.stroke and (args.tension or args.at or args.release):
        raise UsageError("--stroke: a stroke-controlled loading sets no tension: leave out --tension, --at and "
                         "--release")
    _at_most(args.stroke, "--stroke", LIMITS["tensions"])
    result = simulate(design, tension_N=args.tension, at=args.at, release=True if args.release else None,
                      stroke_mm=args.stroke, stroke_path="--stroke")
    if len(result.tensions_N) and args.out:
        from tpsopt.output.folders import write_simulation

        write_simulation(result, args.out, result.after, result.held)
    return _reported(result, len(result.tensions_N), args, format_summary)


def _reported(result, states: int, args, text) -> int:
    """A simulation's summary printed (``--json``: as JSON; else ``text`` of it) and its failure on
    standard error; exit status 1 where it failed (nothing printed where no state was found)."""
    if not states:
        print(f"error: {result.failure}", file=sys.stderr)
        return 1
    if args.json:
        print(json_text(result.to_json()))
    else:
        print(text(result.summary))
        if args.out:
            print(f"wrote {args.out}/")
    if result.failure:
        print(f"error: {result.failure}", file=sys.stderr)
        return 1
    return 0


def _run_simulate_hand(args, data: dict) -> int:
    from tpsopt.design.hand import load_hand
    from tpsopt.output.text import format_hand_summary
    from tpsopt.solvers.hand import simulate_hand

    for option in ("tension", "at", "release", "stroke"):
        if getattr(args, option):
            raise UsageError(f"--{option}: a hand file sets its actuators' loading (loading.tension_N or "
                             "loading.stroke_mm by actuator); leave the option out")
    hand = load_hand(args.design, data)
    if args.out:
        _writable_folder(args.out, "--out")
    result = simulate_hand(hand)
    if len(result.lam) and args.out:
        from tpsopt.output.folders import write_hand_simulation

        write_hand_simulation(result, args.out)
    return _reported(result, len(result.lam), args, format_hand_summary)


# reproduce


def _setup_reproduce(p):
    p.add_argument("--problems", type=Path, default=Path("problems/paper"), help="folder of the paper's design files")
    p.add_argument("--literature", type=Path, default=Path("problems/literature"),
                   help="folder of the literature designs of the paper's Fig. 13")
    p.add_argument("--out", type=Path, default=Path("results/paper"), help="folder for tables, figures and report")


def _run_reproduce(args) -> int:
    from tpsopt.output.folders import write_reproduction
    from tpsopt.studies.paper import read_reference, run_study

    reference = args.problems / "table2" / "paper-table2.csv"
    if not reference.is_file():
        raise UsageError(f"--problems: {reference} not found (the paper's Table 2, shipped in problems/paper/table2/)")
    _writable_folder(args.out, "--out")
    study = run_study(args.problems, args.literature)
    print(write_reproduction(study, read_reference(reference), args.out))
    print(f"wrote {args.out}/")
    return 0 if all(r.converged for r in study.results.values()) else 1


# draw


def _setup_draw(p):
    p.add_argument("design", help="design file (YAML)")
    p.add_argument("--tension", type=_positive(), nargs="+", metavar="T", required=True,
                   help="tension(s) of the more loaded tendon, N; several are overlaid")
    p.add_argument("--out", type=Path, help="PNG, SVG or PDF file (default: DESIGN-finger.png in the current folder)")


def _run_draw(args) -> int:
    from tpsopt.output.folders import write_drawing
    from tpsopt.solvers.loading import simulate

    _at_most(args.tension, "--tension", LIMITS["tensions"])
    design = load_design(args.design)
    out = args.out or Path(Path(args.design).stem + "-finger.png")
    if out.suffix.lower() not in (".png", ".svg", ".pdf"):
        raise UsageError(f"--out: must end in .png, .svg or .pdf; got {out.name}")
    _writable_file(out, "--out")
    result = simulate(design, tension_N=max(args.tension), at=args.tension)
    if result.failure:
        print(f"error: {result.failure}", file=sys.stderr)
        return 1
    from tpsopt.output.atomic import write_file_atomic

    write_file_atomic(out, lambda tmp: write_drawing(result, args.tension, tmp))
    print(f"wrote {out}")
    return 0


# fit


def _setup_fit(p):
    p.add_argument("data", help="measurements (CSV, units in the header: tension_N, theta_J_deg, stroke_mm, "
                                "moment_J_Nmm); simulate's curve.csv is one as it is")
    p.add_argument("design", help="design file (YAML) of the finger to fit; its values are the start")
    p.add_argument("--fit", nargs="+", metavar="KEY",
                   help="the values to estimate (default: every joint's stiffness_J_Nmm_per_deg and neutral_J_deg); "
                        "also length_P_mm, PULLEY.height_mm/width_mm/at_mm, friction coefficients")
    p.add_argument("--out", type=Path, help="the fitted design file (default: DESIGN-fitted.yaml in the current "
                                            "folder); its plot of measured against fitted goes beside it (.png)")
    p.add_argument("--json", action="store_true", help="print the estimates as one JSON object")


def _run_fit(args) -> int:
    from tpsopt.design.measurements import read_measurements
    from tpsopt.optimize.fit import fit
    from tpsopt.output.text import format_fit

    design = load_design(args.design)
    out = args.out or Path(Path(args.design).stem + "-fitted.yaml")
    if out.suffix.lower() not in (".yaml", ".yml"):
        raise UsageError(f"--out: must end in .yaml or .yml; got {out.name}")
    _writable_file(out, "--out")
    data = read_measurements(args.data, design.finger)
    result = fit(design, data, args.fit)
    if not result.converged:
        print(f"error: the fit did not converge (IPOPT {result.status} after {result.iterations} iterations); "
              "nothing was written", file=sys.stderr)
        return 1
    from tpsopt.output.folders import write_fit

    figure = write_fit(result, out)
    print(json_text(result.to_json()) if args.json else format_fit(result))
    if not args.json:
        print(f"wrote {out} and {figure}")
    return 0


# solve


def _setup_solve(p):
    p.add_argument("problem", help="problem file (YAML): a design with free values, an objective, constraints")
    p.add_argument("--out", type=Path, help="results folder (default results/<name>/)")
    p.add_argument("--json", action="store_true", help="print only the summary, as one JSON object")


class _Progress:
    """A progress bar on standard error (tqdm) while a terminal watches; nothing otherwise, so
    that logs stay readable. ``what`` names the items: starts of a solve, points of a sweep."""

    def __init__(self, what: str, unit: str = "start"):
        self.what, self.unit, self.bar, self.verified = what, unit, None, 0

    def __call__(self, i, n, item=None):
        if self.bar is None:
            from tqdm import tqdm

            self.bar = tqdm(total=n, desc=f"  {self.what}", unit=self.unit, leave=False,
                            disable=not sys.stderr.isatty(), file=sys.stderr)
        if item is not None:
            self.verified += bool(item.is_verified)
            self.bar.set_postfix_str(f"verified {self.verified} of {i}", refresh=False)
        self.bar.update(i - self.bar.n)  # i items done so far (a sweep reports designs, by chunks)
        if i == n:
            self.bar.close()


def _run_solve(args) -> int:
    from tpsopt.design.problem import load_problem
    from tpsopt.optimize.multistart import solve
    from tpsopt.output.text import format_solve

    data = read_yaml(args.problem, "problem")
    if is_hand(data):
        return _run_solve_hand(args, data)
    problem = load_problem(args.problem, data)
    out = _writable_folder(args.out or Path("results") / safe_name(problem.name), "--out")
    result = solve(problem, progress=None if args.json else _Progress("starts"))
    # the report first, flushed: the folder's figures take seconds more (importing matplotlib, drawing)
    print(json_text(result.summary) if args.json else format_solve(result.summary), flush=True)
    if result.succeeded:
        from tpsopt.output.folders import write_solve

        write_solve(result, out)
        print(f"wrote {out}/", file=sys.stderr if args.json else sys.stdout)
    if not result.succeeded:
        kept = f"; earlier results in {out}/ are kept" if out.exists() else "; nothing was written"
        print(f"error: {problem.name}: no verified optimum{kept}", file=sys.stderr)
        return 3
    return 0


def _run_solve_hand(args, data: dict) -> int:
    from tpsopt.design.hand import load_hand_problem
    from tpsopt.optimize.hand_program import solve_hand_problem
    from tpsopt.output.text import format_hand_solve

    problem = load_hand_problem(args.problem, data)
    out = _writable_folder(args.out or Path("results") / safe_name(problem.hand.name), "--out")
    solution = solve_hand_problem(problem)
    summary = solution.summary
    print(json_text(summary) if args.json else format_hand_solve(summary), flush=True)  # before the figures
    if summary["verified"]:
        from tpsopt.output.folders import write_hand_solve

        write_hand_solve(solution, out)
    if not summary["verified"]:
        kept = f"; earlier results in {out}/ are kept" if out.exists() else "; nothing was written"
        print(f"error: {problem.hand.name}: no verified optimum{kept}", file=sys.stderr)
        return 3
    print(f"wrote {out}/", file=sys.stderr if args.json else sys.stdout)
    return 0


# pareto


def _vary(text):
    try:
        key, spec = text.split("=")
        first, last, points = spec.split(":")
        return key, [float(first), float(last), int(points)]
    except ValueError:
        from tpsopt.design.requirements import bound_keys

        raise argparse.ArgumentTypeError(f"must be BOUND=first:last:points, like {bound_keys()[1]}=7:14:15; "
                                         f"got {text!r}") from None


def _setup_pareto(p):
    p.add_argument("problem", help="problem file (YAML)")
    p.add_argument("--vary", type=_vary, action="append", metavar="BOUND=first:last:points",
                   help="a constraint bound to sweep (once or twice); default the problem's pareto.vary")
    p.add_argument("--out", type=Path, help="results folder (default results/<name>/pareto/)")


def _run_pareto(args) -> int:
    from tpsopt.design.problem import load_problem, vary_for
    from tpsopt.optimize.pareto import pareto
    from tpsopt.output.text import format_pareto

    problem = load_problem(args.problem)
    if args.vary:
        vary = vary_for(problem, dict(args.vary), "--vary")
    elif problem.pareto:
        vary = problem.pareto["vary"]
    else:
        raise UsageError("--vary: give a bound to sweep (or a pareto: {vary: ...} block in the problem file)")
    out = _writable_folder(args.out or Path("results") / safe_name(problem.name) / "pareto", "--out")
    result = pareto(problem, vary, progress=_Progress("points", "point"))
    print(format_pareto(result), flush=True)  # before the figures
    if result.table["verified"].any():
        from tpsopt.output.folders import write_pareto

        write_pareto(result, out)
    if not result.table["verified"].any():
        print(f"error: {problem.name}: no point of the sweep has a verified optimum", file=sys.stderr)
        return 3
    print(f"wrote {out}/")
    return 0


# check


def _band(text):
    from tpsopt.design.schema import read_band

    try:
        return read_band([float(v) for v in text.split(":")], "--stiffness-band")
    except (ValueError, ConfigError) as exc:
        raise argparse.ArgumentTypeError(f"must be low:high multipliers bracketing 1, like 0.85:1.15; got "
                                         f"{text!r}") from exc


def _sizes(text):
    from tpsopt.design.problem import read_sizes

    try:
        return read_sizes([float(v) for v in text.split(",")], "--population")
    except (ValueError, ConfigError) as exc:
        raise argparse.ArgumentTypeError(f"must be size factors from 0.5 to 2 separated by commas, like 0.9,1,1.1; "
                                         f"got {text!r}") from exc


def _setup_check(p):
    p.add_argument("spec", help="spec file (YAML): what the design must deliver")
    p.add_argument("design", help="design file (YAML)")
    p.add_argument("--json", action="store_true", help="print the result as one JSON object")
    p.add_argument("--stiffness-band", type=_band, metavar="LOW:HIGH",
                   help="check the worst case over joint stiffnesses scaled by LOW..HIGH (each joint)")
    p.add_argument("--population", type=_sizes, metavar="SIZES",
                   help="check the worst case over hand sizes, factors of the finger's lengths, like 0.9,1,1.1 (the "
                        "same layout on each; positions scale with their phalanx)")
    p.add_argument("--hand-lengths", type=_lengths, metavar="MM", dest="hand_lengths",
                   help="check the worst case over these hand lengths, mm, like 162,182,202 (a finger from a hand, "
                        "finger.hand; the same layout on each)")


def _lengths(text):
    try:
        return [float(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be hand lengths in mm separated by commas, like 162,182,202; got "
                                         f"{text!r}") from None


def _run_check(args) -> int:
    from tpsopt.design.spec import load_spec
    from tpsopt.output.text import format_check
    from tpsopt.specs.check import check

    spec = load_spec(args.spec)
    design = load_design(args.design)
    sizes = args.population
    if args.hand_lengths is not None:
        from tpsopt.design.problem import hand_sizes

        if sizes is not None:
            raise UsageError("--hand-lengths: give it or --population (size factors), not both")
        sizes = hand_sizes(args.hand_lengths, "--hand-lengths", design)["sizes"]
    try:
        result = check(spec, design, stiffness_band=args.stiffness_band, sizes=sizes)
    except RuntimeError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    print(json_text(result.as_dict()) if args.json else format_check(result))
    return 0 if result.passed else 1


# export


def _setup_export(p):
    p.add_argument("design", help="design file (YAML), or a hand file (to MJCF)")
    p.add_argument("--mjcf", type=Path, help="MuJoCo model file to write (.xml)")
    p.add_argument("--osim", type=Path, help="OpenSim model file to write (.osim)")
    p.add_argument("--tension", type=_positive(), help="tension at which flexible pulleys are placed, N "
                   "(default: the design's)")
    p.add_argument("--png", type=Path, help="also draw the engine's own site positions at tpsopt's equilibrium over "
                   "tpsopt's finger (needs the mujoco or opensim package)")


def _export_targets(args) -> list:
    """The files ``export`` writes, as (option, path, suffix), each checked before any computing."""
    targets = [(option, path, suffix) for option, path, suffix in (("--mjcf", args.mjcf, ".xml"),
                                                                    ("--osim", args.osim, ".osim")) if path]
    if not targets:
        raise UsageError("give --mjcf FILE.xml (MuJoCo) or --osim FILE.osim (OpenSim), or both")
    for option, path, suffix in targets:
        if path.suffix.lower() != suffix:
            raise UsageError(f"{option}: must end in {suffix}; got {path.name}")
        _writable_file(path, option)
    if args.png:
        if len(targets) > 1:
            raise UsageError("--png: draws one engine's sites; give it with --mjcf or with --osim, not both")
        _writable_file(args.png, "--png")
    return targets


def _run_export(args) -> int:
    from tpsopt.output.atomic import write_file_atomic

    data = read_yaml(args.design, "design")
    if is_hand(data):
        return _export_hand(args, data)
    design = load_design(args.design, data)
    targets = _export_targets(args)
    try:
        texts = {path: _export_text(option, design, args.tension) for option, path, _ in targets}
    except RuntimeError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    if args.png:
        from tpsopt.output.folders import write_engine_check

        (option, path, _), = targets
        try:
            write_file_atomic(args.png, lambda tmp: write_engine_check(design, option[2:], texts[path][0],
                                                                        args.tension, tmp))
        except RuntimeError as exc:
            raise UsageError(f"--png: {exc}") from None
    for path, (text, _) in texts.items():
        write_file_atomic(path, lambda tmp, text=text: Path(tmp).write_text(text))
    notes = {note for _, note in texts.values() if note}
    print(f"wrote {' and '.join(str(p) for p in [*texts, *([args.png] if args.png else [])])}"
          + "".join(f"\nnote: {n}" for n in notes))
    return 0


def _export_hand(args, data: dict) -> int:
    """A hand file to MJCF (``tpsopt.output.mjcf.hand_to_mjcf``)."""
    from tpsopt.design.hand import load_hand
    from tpsopt.output.atomic import write_file_atomic
    from tpsopt.output.mjcf import hand_to_mjcf

    for option in ("osim", "tension", "png"):
        if getattr(args, option):
            raise UsageError(f"--{option}: a hand exports to MuJoCo only (--mjcf FILE.xml), its flexible pulleys "
                             "placed at its actuators' final tensions")
    hand = load_hand(args.design, data)
    (_, path, _), = _export_targets(args)
    try:
        text, note = hand_to_mjcf(hand)
    except RuntimeError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    write_file_atomic(path, lambda tmp: Path(tmp).write_text(text))
    print(f"wrote {path}" + (f"\nnote: {note}" if note else ""))
    return 0


def _export_text(option, design, tension):
    if option == "--mjcf":
        from tpsopt.output.mjcf import to_mjcf

        return to_mjcf(design, tension)
    from tpsopt.output.osim import to_osim

    return to_osim(design, tension)


# fem


def _setup_fem(p):
    p.add_argument("design", help="design file (YAML) with flexure-defined joints (finger.flexures)")
    p.add_argument("--elements", type=int, default=20, help="elements per flexure (default 20)")
    p.add_argument("--tension", type=_positive(), help="final tension, N (default: the design's)")
    p.add_argument("--steps", type=int, default=40, help="load steps (default 40)")
    p.add_argument("--up-to-rof", type=float, default=120.0, metavar="DEG",
                   help="report the largest difference up to this ROF (default 120 deg)")
    p.add_argument("--thickness-band", type=_band_mm, metavar="LOW:HIGH",
                   help="also run flexures of these strip thicknesses (mm), drawn as bands")
    p.add_argument("--width-band", type=_band_mm, metavar="LOW:HIGH",
                   help="also run flexures of these strip widths (mm), drawn as bands")
    p.add_argument("--out", type=Path, help="folder for fem_vs_prbm.csv and fem_vs_prbm.png")


def _band_mm(text):
    try:
        low, high = (float(v) for v in text.split(":"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be low:high in mm, like 2.0:2.2; got {text!r}") from None
    if not 0 < low < high:
        raise argparse.ArgumentTypeError(f"must have 0 < low < high; got {text!r}")
    return low, high


def _run_fem(args) -> int:
    from tpsopt.design.domain import with_joint_model
    from tpsopt.output.text import format_fem, largest_difference
    from tpsopt.solvers.fem import compare

    if not 1 <= args.elements <= LIMITS["fem_elements"] or not 1 <= args.steps <= LIMITS["fem_steps"]:
        raise UsageError(f"--elements and --steps: must be from 1 to {LIMITS['fem_elements']} and from 1 to "
                         f"{LIMITS['fem_steps']}")
    design = load_design(args.design)
    if args.out:
        _writable_folder(args.out, "--out")
    tension = args.tension or design.loading.tension_N
    try:
        table, fem = compare(design, tension, args.steps, args.elements, _Progress("FEM load steps", "step"))
    except RuntimeError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    print(format_fem(design, table, fem, args.up_to_rof))
    runs = {"nominal": (table, fem)}
    other = "arc" if design.finger.joint_model == "pin" else "pin"
    # the same FEM against the PRBM with the other joint model
    runs[other] = compare(with_joint_model(design, other), tension, args.steps, args.elements, fem=fem)
    worst, at = largest_difference(runs[other][0], args.up_to_rof)
    print(f"  with {other} joints: largest PRBM - FEM difference up to {args.up_to_rof:g} deg of FEM ROF: "
          f"{worst:+.2f} deg (at {at:.3g} N)")
    variants = [(f"t{v:g}", f"{v:g} mm thick", {"flexure_thickness_mm": v}) for v in args.thickness_band or ()]
    variants += [(f"w{v:g}", f"{v:g} mm wide", {"flexure_width_mm": v}) for v in args.width_band or ()]
    for label, what, values in variants:
        variant = design.with_values(values)
        try:
            runs[label] = compare(variant, tension, args.steps, args.elements, _Progress(f"FEM, strip {what}", "step"))
        except RuntimeError as exc:
            print(f"error: strip {what}: {exc}", file=sys.stderr)
            return 1
        print(f"  strip {what}: " + format_fem(variant, *runs[label], args.up_to_rof).split("\n", 1)[1]
              .replace("\n", "\n  "))
    if args.out:
        from tpsopt.output.folders import write_fem

        write_fem(design, runs, args.out)
        print(f"wrote {args.out}/")
    return 0


# sweep


def _setup_sweep(p):
    p.add_argument("sweep", help="sweep file (YAML): a design whose values may be ranges, with samples")
    p.add_argument("--out", type=Path, help="results folder (default results/sweeps/<name>/); a second run resumes")
    p.add_argument("--workers", type=int, help="local processes (default one per core)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run the chunks on a Dask cluster: tcp://host:port, or "
                   "'local' for a LocalCluster on this machine")
    p.add_argument("--samples", type=int, help="draw this many samples instead of the file's count (a trial run)")
    p.add_argument("--chunk-size", type=int, default=1000, help="designs per chunk, the unit of work and of resuming "
                   "(default 1000)")
    p.add_argument("--json", action="store_true", help="print only the summary, as one JSON object")


def _run_sweep(args) -> int:
    import dataclasses

    from tpsopt.output.sweep_folder import run_sweep
    from tpsopt.output.text import format_sweep
    from tpsopt.studies.sweep import MAX_DESIGNS, load_sweep

    sweep = load_sweep(args.sweep)
    if args.samples is not None:
        if not 1 <= args.samples <= MAX_DESIGNS:
            raise UsageError(f"--samples: must be from 1 to {MAX_DESIGNS}; got {args.samples}")
        sweep = dataclasses.replace(sweep, count=args.samples)
    if not 1 <= args.chunk_size <= 100_000:
        raise UsageError(f"--chunk-size: must be from 1 to 100000; got {args.chunk_size}")
    if args.workers is not None and not 1 <= args.workers <= 1024:
        raise UsageError(f"--workers: must be from 1 to 1024; got {args.workers}")
    out = _writable_folder(args.out or Path("results") / "sweeps" / safe_name(sweep.name), "--out")
    summary = run_sweep(sweep, out, args.workers, args.scheduler, args.chunk_size,
                        progress=_Progress("designs", "design"))
    print(json_text(summary) if args.json else format_sweep(summary))
    print(f"wrote {out}/", file=sys.stderr if args.json else sys.stdout)
    return 0


# compile


def _setup_requirements(p):
    p.add_argument("--json", action="store_true", help="the catalogue as JSON instead of a Markdown table")


def _run_requirements(args) -> int:
    from tpsopt.design import requirements as catalogue

    if args.json:
        print(json_text({"requirements": [{"key": r.key, "quantity": r.quantity, "unit": r.unit, "sense": r.sense,
                                           "range": list(r.range), "solve": r.solve or None, "spec": r.spec,
                                           "sweep": r.sweep, "label": r.label, "doc": r.doc}
                                          for r in catalogue.CATALOGUE.values()],
                         "objectives": [{"name": o.name, "sense": o.sense, "quantity": o.quantity, "tie": o.tie}
                                        for o in catalogue.OBJECTIVES.values()]}))
    else:
        print(catalogue.markdown_table())
    return 0


def _setup_schema(p):
    from tpsopt.names import FILE_KINDS

    p.add_argument("kind", choices=FILE_KINDS, help="the file kind")
    p.add_argument("--out", type=Path, help="write the schema to this file instead of printing it")


def _run_schema(args) -> int:
    from tpsopt.design.reference import json_schema
    from tpsopt.output.atomic import json_text, write_file_atomic

    text = json_text(json_schema(args.kind), indent=1) + "\n"
    if args.out is None:
        print(text, end="")
        return 0
    out = _writable_file(args.out, "--out")
    write_file_atomic(out, lambda tmp: Path(tmp).write_text(text))
    return 0


def _setup_compile(p):
    p.add_argument("designs", nargs="+", help="design or sweep files (YAML) whose layouts to compile")


def _run_compile(args) -> int:
    from tpsopt.design.schema import read_design, read_yaml
    from tpsopt.solvers.cache import cache_bytes
    from tpsopt.solvers.functions import cache_folder, compile_layout
    from tpsopt.solvers.model_inputs import layout_of
    from tpsopt.studies.sweep import load_sweep

    designs = []
    for path in args.designs:
        if "samples" in read_yaml(path):  # a sweep: its representative design has the sweep's layout
            sweep = load_sweep(path)
            designs.append(read_design(sweep.data, name=sweep.name))
        else:
            designs.append(load_design(path))
    for design in designs:
        fns = compile_layout(layout_of(design), design.loading.steps)
        print(f"{design.name}: compiled for its layout ({'ok' if fns.compiled else 'no C compiler'})")
    folder = cache_folder()
    print(f"cache: {folder} ({cache_bytes(folder) / 1e6:.0f} MB; at most {settings.current().cache_mb:g} MB, "
          "TPSOPT_CACHE_MB)")
    return 0


# explore


def _port(text):
    try:
        port = int(text)
    except ValueError:
        port = -1
    if not 0 <= port <= 65535:
        raise argparse.ArgumentTypeError(f"must be a port number from 0 (a free one) to 65535; got {text!r}")
    return port


def _setup_explore(p):
    p.add_argument("file", help="design or problem file (YAML): a problem's free values get the sliders")
    p.add_argument("--port", type=_port, default=0, help="port on 127.0.0.1 (default: a free one)")
    p.add_argument("--no-browser", action="store_true", help="print the URL only; do not open a browser")
    p.add_argument("--spec", type=Path, help="spec file whose requirements a design is shown against (and checked "
                                             "against on request)")
    p.add_argument("--out", type=Path, help="folder the page's saves go to (default results/<name>/explore/)")


def _run_explore(args) -> int:
    from tpsopt.explore.evaluation import Source

    spec = None
    if args.spec is not None:
        from tpsopt.design.spec import load_spec

        spec = load_spec(args.spec)
    source = Source.from_file(args.file, spec)
    out = _writable_folder(args.out or Path("results") / safe_name(source.name) / "explore", "--out")
    from tpsopt.explore.server import serve

    return serve(source, out, args.port, browser=not args.no_browser)


COMMANDS = {
    "solve": (_setup_solve, _run_solve, "optimise a design with IPOPT and verify it by loading simulation"),
    "pareto": (_setup_pareto, _run_pareto, "trade-off fronts: sweep constraint bounds, each point solved and verified"),
    "check": (_setup_check, _run_check, "check a design against a spec; suggest a fix for each failure"),
    "export": (_setup_export, _run_export, "write a MuJoCo (MJCF) or OpenSim (.osim) model of a design"),
    "fem": (_setup_fem, _run_fem, "check the pseudo-rigid-body model against a nonlinear FEM of the flexures"),
    "simulate": (_setup_simulate, _run_simulate, "load a design from zero tension and report its flexion"),
    "fit": (_setup_fit, _run_fit, "estimate a finger's stiffnesses and neutral angles (or other values) from "
                                  "measurements"),
    "reproduce": (_setup_reproduce, _run_reproduce, "rerun the reference paper's study: Table 2, claims, figures"),
    "draw": (_setup_draw, _run_draw, "draw the finger at one or more tensions"),
    "sweep": (_setup_sweep, _run_sweep, "evaluate a design space or a patient population in compiled batches"),
    "compile": (_setup_compile, _run_compile, "compile the loading of designs' layouts ahead of time (cached on disk)"),
    "requirements": (_setup_requirements, _run_requirements, "the requirements and objectives solve, check, pareto "
                     "and sweep know"),
    "schema": (_setup_schema, _run_schema, "the JSON Schema of a file kind (design, problem, spec, sweep), for "
               "editors and validators"),
    "explore": (_setup_explore, _run_explore, "a live design explorer in the browser: sliders over the design, its "
                "views and margins redrawn on every change"),
}


class _Version(argparse.Action):
    """``--version``, looked up only when asked for (reading the package's metadata costs start-up)."""

    def __init__(self, option_strings, dest, **kwargs):
        super().__init__(option_strings, dest, nargs=0, **kwargs)

    def __call__(self, parser, namespace, values, option_string=None):
        import tpsopt

        print(f"tpsopt {tpsopt.__version__}")
        parser.exit()


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The command line's parser: every command with its options, or, with ``only``, that command
    alone (each command's parser costs argparse a dozen message look-ups on disk, ``gettext``:
    all of them took a run 20-30 ms; a run needs its own)."""
    parser = _Parser(prog="tpsopt", description="Design the flexor tendon-pulley system of a finger.",
                     epilog="Run `python -m tpsopt COMMAND --help` for a command's options. Exit status: 0 success, "
                     "1 solver failure, 2 bad input, 3 no verified optimum, 130/143 interrupted.")
    parser.add_argument("--version", action=_Version, help="show the installed version and exit")
    sub = parser.add_subparsers(dest="command", title="commands", metavar="COMMAND", parser_class=_Parser)
    for name, (setup, _, help_text) in COMMANDS.items():
        if only is None or name == only:
            setup(sub.add_parser(name, help=help_text, description=help_text))
    return parser


def _command_of(argv) -> str | None:
    """The command ``argv`` runs (its first word, where it is one), or None: then every command's
    parser is built (``--help``, ``--version``, a word that is not a command: argparse says so)."""
    words = sys.argv[1:] if argv is None else list(argv)
    return words[0] if words and words[0] in COMMANDS else None


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        raise UsageError(message)


def main(argv=None) -> int:
    """Run one command; returns the exit status (0, 1 solver failure or failed write, 2 bad input,
    3 no verified optimum, 130/143 interrupted by SIGINT/SIGTERM)."""
    try:
        with interruptible(), settings.run_with(settings.Settings.from_environment()):  # read once, for the run
            parser = build_parser(only=_command_of(argv))
            args = parser.parse_args(argv)
            if args.command is None:  # no command: the command table, as git and pip print it
                parser.print_help()
                return 2
            status = COMMANDS[args.command][1](args)
            _flush_output()
            return status
    except (ConfigError, UsageError, settings.SettingError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except WriteError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    except Interrupted as exc:
        print(f"error: interrupted by {exc}; nothing was written (earlier results are kept)", file=sys.stderr)
        return exc.exit_status
    except BrokenPipeError:  # the reader went away (``... --json | head``): stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except Exception as exc:
        return _unexpected(exc)


def entry() -> None:
    """The ``tpsopt`` command (and ``python -m tpsopt``): :func:`main` on ``sys.argv``, then exit
    with its status. One BLAS thread unless the user asks for more, set before numpy loads:
    tpsopt's matrices are small (a state of at most 15 unknowns, the FEM's banded 240), so more
    threads only spin (a command's start-up took 0.1 s more CPU with two) and parallel work goes
    to processes (sweep, explore). The objects left at the end are frozen (``gc.freeze``): the
    garbage collector's passes over them at the interpreter's exit took a ``simulate`` 40 ms of
    CPU, and the process's end frees them anyway."""
    import gc

    for variable in settings.THREAD_VARIABLES:
        os.environ.setdefault(variable, "1")
    status = main()
    gc.freeze()
    sys.exit(status)


def _unexpected(exc: Exception) -> int:
    """A write the disk or device refused while printing (``> /dev/full``): a write failure, exit 1;
    anything else is a bug: one line, not a traceback (TPSOPT_DEBUG=1 shows it)."""
    if isinstance(exc, OSError) and exc.errno in WRITE_ERRNOS:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # the exit's own flush must not fail again
        print(f"error: cannot write the output: {exc.strerror or exc}", file=sys.stderr)
        return 1
    if settings.current().debug:
        raise exc
    print(f"error: internal error ({type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}); "
          "please report it with the input file (TPSOPT_DEBUG=1 shows the traceback)", file=sys.stderr)
    return 1
