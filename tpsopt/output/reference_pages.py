"""The documentation's generated reference pages (MyST Markdown), made from the code at every
build: every key of every file kind (``tpsopt.design.reference``, the loader's own tables), every
command and option (the argument parser), the requirement catalogue, and every results file and
column (the shipped ``results/`` folders, each column explained by ``tpsopt.output.columns``)."""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

from tpsopt.design import reference
from tpsopt.design import requirements as catalogue
from tpsopt.output.columns import hand_meaning, meaning

TITLES = {"design": "Design files", "problem": "Problem files", "spec": "Spec files", "sweep": "Sweep files",
          "hand": "Hand files"}
INTROS = {
    "design": "A finger, its pulleys and tendons, and how it is loaded (`simulate`, `draw`, `export`, `fem`).",
    "problem": "A design file whose numbers may be free (`{free: [low, high], start: value}` at the free paths: "
               "pulley and insertion positions and sizes, friction, the loading's tension and FDS share, the "
               "extensor's values), with an objective and requirements (`solve`, `pareto`, `explore`).",
    "spec": "What a design must deliver, tested by `check SPEC DESIGN`.",
    "sweep": "A design file whose values may be ranges (`{grid: [low, high, n]}`, `{uniform: [low, high]}`, "
             "`{normal: [mean, sd]}`, a pulley's kind `{choice: [annular, flexible]}`), sampled by `sweep`.",
    "hand": "Several fingers (each a design file's finger, pulleys and tendons) placed on a palm, the actuators "
            "that drive their tendons through a routing, and an object they close on (`simulate`, `export "
            "--mjcf`); with an objective and a free differential ratio, a hand problem (`solve`).",
}


def _cell(text) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _allowed(key: reference.Key) -> str:
    if key.type == "named":
        each = "the keys below" if key.item.type == "mapping" else _allowed(key.item)
        return f"up to {key.count} by names you give; each: {each}"
    if key.type == "choice":
        return ", ".join(f"`{c}`" for c in key.choices)
    if key.low is not None and key.high is not None:
        shown = f"{key.low:g} to {key.high:g}"
        return shown + (f" ({key.count} values)" if key.count else "")
    return {"boolean": "true or false", "string": "text", "mapping": "the keys below", "list": "a list",
            "numbers": f"{key.count} numbers"}.get(key.type, "see the meaning")


def shipped_examples(root: Path) -> dict[str, dict[str, object]]:
    """For each file kind, the first value each key path takes in the shipped files (``problems/``,
    in sorted order), by the reference's paths (``pulleys[].height_mm``)."""
    from tpsopt.design.schema import read_yaml

    out: dict[str, dict[str, object]] = {kind: {} for kind in reference.FILE_KINDS}

    def walk(node, path, seen):
        if isinstance(node, dict):
            if path:
                seen.setdefault(path, node)
            for k, v in node.items():
                walk(v, f"{path}.{k}" if path else str(k), seen)
        elif isinstance(node, list) and node and all(isinstance(v, dict) for v in node):
            seen.setdefault(path, node)
            for v in node:
                walk(v, f"{path}[]", seen)
        else:
            seen.setdefault(path, node)

    for path in sorted((root / "problems").rglob("*.yaml")):
        data = read_yaml(path, "file")
        walk(data, "", out[reference.file_kind(data)])
    return out


def _made_up(key: reference.Key):
    """A valid value of a key with no shipped one: its default, else one from its range or choices."""
    try:
        return float(key.default) if key.type in ("number", "numbers") else int(key.default)
    except ValueError:
        pass
    if key.type == "choice":
        return key.default if key.default in key.choices else key.choices[0]
    if key.type == "boolean":
        return True
    if key.type in ("number", "integer", "numbers") and key.low is not None:
        wide = key.high is not None and key.low > 0 and key.high / key.low > 100
        value = key.low if key.high is None else (key.low * key.high) ** 0.5 if wide else \
            key.low + (key.high - key.low) / 4
        value = round(value) if key.type == "integer" else float(f"{value:.3g}")
        return [value] * key.count if key.type == "numbers" else value
    return None


def _example(key: reference.Key, shipped) -> str:
    """A key's example: a shipped value, the reference's own, or a made-up valid one."""
    if key.type == "mapping" or key.type in ("list", "named") and key.item is not None and key.item.type == "mapping":
        return "the keys below"
    value = next((v for v in (shipped, key.example, _made_up(key)) if v is not None), None)
    if value is None or isinstance(value, dict) and key.type == "any" and key.keys:
        return "the keys below"
    text = value if isinstance(value, str) else json.dumps(value)
    return f"`{text if len(text) <= 60 else text[:57] + '...'}`"


def key_page(kind: str, examples: dict | None = None) -> str:
    """The reference page of one file kind: every key with its type, unit, default, range and an
    example (the first value the shipped files give it, else the reference's own)."""
    examples = examples or {}
    lines = [f"# {TITLES[kind]}", "", INTROS[kind], "",
             f"JSON Schema: `python -m tpsopt schema {kind}` (shipped as `tpsopt/schemas/{kind}.schema.json`; "
             "see {doc}`../schemas`). Rules between values (a neutral angle below its limit, pulleys in order along "
             "the tendon, a pulley on its bone) are checked by the loader, which names the key and what is allowed.",
             "", "| key | meaning | unit | default | allowed | example |", "|---|---|---|---|---|---|"]
    for row in reference.reference_rows(kind):
        k = row.key
        example = _example(k, examples.get(row.path))
        allowed = _allowed(k) if k.type in ("choice", "mapping", "list") else f"{k.type}: {_allowed(k)}"
        lines.append(f"| `{row.path}` | {_cell(k.text)} | {k.unit} | {_cell(k.default)} | {_cell(allowed)} | "
                     f"{_cell(example)} |")
    return "\n".join(lines) + "\n"


def commands_page(parser: argparse.ArgumentParser) -> str:
    """Every command and option, from the argument parser."""
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    lines = ["# Commands", "", f"`python -m tpsopt COMMAND ...` ({_cell(parser.epilog)})", ""]
    for name, command in sub.choices.items():
        lines += [f"## `{name}`", "", _cell(command.description), "", "```text",
                  command.format_usage().strip().replace("usage: ", ""), "```", "",
                  "| argument | default | meaning |", "|---|---|---|"]
        for action in command._actions:
            if isinstance(action, argparse._HelpAction):
                continue
            flags = ", ".join(f"`{f}`" for f in action.option_strings) or f"`{action.dest}`"
            if action.choices and not action.option_strings:
                flags += " (" + ", ".join(f"`{c}`" for c in action.choices) + ")"
            default = "" if action.default in (None, False, argparse.SUPPRESS) else f"`{action.default}`"
            lines.append(f"| {flags} | {default} | {_cell(action.help or '')} |")
        lines.append("")
    return "\n".join(lines)


def requirements_page() -> str:
    """The requirement catalogue and the objectives (``python -m tpsopt requirements``)."""
    return "\n".join(["# Requirements and objectives", "",
                      "What `solve` (bounds and objectives), `check` (specs), `pareto` (the bounds it varies) and "
                      "`sweep` (filters) know, from one catalogue (`tpsopt/design/requirements.py`; also "
                      "`python -m tpsopt requirements [--json]`).", "", catalogue.markdown_table(), ""])


# Each command's shipped output folder under results/ and what it writes there.
RESULT_FOLDERS = (
    ("simulate", "snap-through", "`simulate DESIGN --out DIR` (here a stroke-controlled loading)"),
    ("solve", "orthosis", "`solve PROBLEM --out DIR`"),
    ("solve (a population)", "orthosis-hands", "`solve` of a problem with a `population`"),
    ("pareto", "orthosis-front/pareto", "`pareto PROBLEM --out DIR`"),
    ("sweep", "sweeps/patient-population", "`sweep SWEEP --out DIR`"),
    ("reproduce", "paper", "`reproduce --out DIR`"),
    ("fem", "validation/fdp", "`fem DESIGN --out DIR`"),
    ("fit", "fit", "`fit DATA DESIGN --out FILE`"),
    ("export", "mujoco", "`export DESIGN --out FILE.xml [--png]`"),
    ("export --osim", "opensim", "`export DESIGN --osim --out FILE.osim [--png]`"),
    ("simulate (a hand)", "hands/two-finger-differential", "`simulate HAND --out DIR`"),
    ("solve (a hand problem)", "hands/touch-together", "`solve HAND-PROBLEM --out DIR`"),
)
FILES = {
    "curve.csv": "the loading, state by state (columns below)", "summary.json": "the run's summary (keys below)",
    "flexion.png": "joint angles and ROF against tension", "finger.png": "the finger drawn at the loading tension",
    "force-stroke.png": "the actuator's tension against its stroke", "design.yaml": "the optimum as a design file",
    "starts.csv": "every start of the multi-start, program and verified values", "population.png":
    "ROF, bowstringing and stroke against hand length", "pareto.csv": "every point of the front",
    "grid.csv": "the P/C/D grid's designs at the front's bounds", "front.png": "the front",
    "gallery.png": "the front's designs drawn", "results.parquet": "every sample (the CSV's columns), typed",
    "results.csv": "every sample of a small sweep", "rof_vs_bowstringing.png": "ROF against bowstringing",
    "rof_distribution.png": "the ROF's distribution over a population", "table2.csv": "Table 2 against tpsopt",
    "table2.md": "Table 2 as Markdown", "claims.csv": "the paper's claims checked", "configurations.csv":
    "every configuration of the paper's study", "report.txt": "the reproduction's report",
    "hand-side.png": "the hand from the side, its fingers overlaid (dotted: at rest)",
    "hand-palm.png": "the hand from the palm, its fingers side by side", "hand-loading.png":
    "each finger's flexion and push, and the actuators' tensions, against the stroke",
    "hand.yaml": "the hand file at the solved ratio",
}


def _file_meaning(name: str) -> str:
    if name in FILES:
        return FILES[name]
    stem = name.rsplit(".", 1)[0]
    for prefix, text in (("fem_vs_prbm", "FEM against the PRBM (a variant: arc joints, another strip)"),
                         ("fem_newton", "the FEM's Newton log per load step"), ("fdp_", "a figure of the FDP study"),
                         ("fds", "a figure of the FDS study"), ("finger_", "a drawing"),
                         ("c_and_a", "a figure of the pulley studies"), ("combined", "a figure of the combined "
                                                                                     "designs"),
                         ("row", "the exported model (and its picture)"), ("patient", "the fitted finger")):
        if stem.startswith(prefix):
            return text
    raise LookupError(f"results file {name} has no description in tpsopt.output.reference_pages.FILES")


def _columns_table(table: Path, folder: str) -> list[str]:
    """A results table's columns and their meanings (a hand's by ``hand_meaning``)."""
    with table.open() as fh:
        columns = next(csv.reader(fh))
    lines = ["", f"`{table.name}`:", "", "| column | meaning |", "|---|---|"]
    actuators = {c.split(".")[0] for c in columns if c.endswith(".work_Nmm")}
    for c in columns:
        text = meaning(c) or hand_meaning(c, actuators)
        if text is None:
            raise LookupError(f"column {c} of results/{folder}/{table.name} has no meaning in "
                              "tpsopt.output.columns.COLUMNS")
        lines.append(f"| `{c}` | {_cell(text)} |")
    return lines


def results_page(root: Path) -> str:
    """Every file each command writes and every column of its tables, read from the shipped
    ``results/`` folders (which the commands regenerate)."""
    lines = ["# Results files", "", "What each command writes, read from the shipped `results/` folders (each "
             "regenerated by its command). Units are in the column names.", ""]
    for command, folder, how in RESULT_FOLDERS:
        path = root / "results" / folder
        lines += [f"## {command}", "", f"{how}; for example `results/{folder}/`:", "",
                  "| file | what it holds |", "|---|---|"]
        files = sorted(p for p in path.iterdir() if p.is_file())
        lines += [f"| `{p.name}` | {_cell(_file_meaning(p.name))} |" for p in files]
        for table in (p for p in files if p.suffix == ".csv" and not p.stem.endswith(("_arc", "_t2", "_t2.2", "_w11.4",
                                                                                    "_w11.8"))):
            lines += _columns_table(table, folder)
        summary = path / "summary.json"
        if summary.is_file():
            lines += ["", "`summary.json` keys: " + ", ".join(f"`{k}`" for k in json.loads(summary.read_text())), ""]
        lines.append("")
    return "\n".join(lines)


def write_pages(folder: Path, root: Path, parser: argparse.ArgumentParser) -> list[Path]:
    """Write every generated page into ``folder`` (created); ``root`` is the project (its
    results/), ``parser`` the command line's (``tpsopt.cli.build_parser()``)."""
    folder.mkdir(parents=True, exist_ok=True)
    examples = shipped_examples(root)
    anywhere = {path: v for kind in reversed(reference.FILE_KINDS) for path, v in examples[kind].items()}
    pages = {f"{kind}-keys.md": key_page(kind, {**anywhere, **examples[kind]}) for kind in reference.FILE_KINDS}
    pages.update({"commands.md": commands_page(parser), "requirements.md": requirements_page(),
                  "results.md": results_page(root)})
    out = []
    for name, text in pages.items():
        path = folder / name
        if not path.is_file() or path.read_text() != text:  # unchanged pages keep their time: no rebuild
            path.write_text(text)
        out.append(path)
    return out
