"""The package's shape: layers in the order data flows, no cycles, small functions, the simulation
path free of pandas and matplotlib, and one design build per start and per verification.

Layers (lowest first): ``names``, ``control`` (run control: interrupts), ``settings`` (from the
environment) and ``files`` (one file written whole); ``design`` and ``model`` (independent of each
other: the model never reads files, the design never computes physics); ``solvers``; ``specs``
(checking a design against a spec) and ``optimize``; ``studies``; ``output``; the command line and
the package's public API. A module may import its own layer and those below, never one above, and
no import (at module level or inside a function) closes a circle.

One source for each requirement: each key of the requirement catalogue
(``tpsopt.design.requirements``) is spelled in at most two files of the package.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest
from radon.complexity import cc_visit

from tests.conftest import PROBLEMS, ROOT

PACKAGE = ROOT / "tpsopt"
LAYERS = {"names": 0, "control": 0, "settings": 0, "files": 0, "design": 1, "model": 1, "solvers": 2, "specs": 3,
          "optimize": 3, "studies": 4, "output": 5, "explore": 5, "cli": 6, "__init__": 6, "__main__": 6}
# radon's cyclomatic complexity, the limit
MAX_COMPLEXITY = 15


def _modules():
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE).with_suffix("").parts
        yield ".".join(("tpsopt", *parts)).removesuffix(".__init__"), path


def _layer(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


MODULES = dict(_modules())


def _imports(path: Path, module_level_only: bool = False) -> set[str]:
    """Every tpsopt module a file imports, at module level or (unless ``module_level_only``)
    inside functions."""
    out = set()
    tree = ast.parse(path.read_text())
    for node in (tree.body if module_level_only else ast.walk(tree)):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("tpsopt"):
            out.add(node.module)
            out.update(f"{node.module}.{a.name}" for a in node.names)  # ``from tpsopt.output import plots``
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name.startswith("tpsopt"))
    return {m for m in out if m in MODULES}


@pytest.mark.parametrize("module", sorted(MODULES))
def test_no_import_from_a_layer_above(module):
    own = _layer(module)
    for imported in _imports(MODULES[module]):
        if imported == "tpsopt":
            assert LAYERS[own] == 6, f"{module} imports the package's public API"
            continue
        layer = _layer(imported)
        assert LAYERS[layer] <= LAYERS[own], f"{module} ({own}) imports {imported} ({layer}), a layer above"
        if {own, layer} == {"design", "model"}:
            pytest.fail(f"{module} imports {imported}: the design and the model are independent layers")


def test_no_import_cycles():
    """No cycle among the imports modules make, at module level or inside functions (a lazy
    import that closes a circle is a circle too)."""
    graph = {m: _imports(p) for m, p in MODULES.items()}
    state = {}

    def visit(m, trail):
        if state.get(m) == "done":
            return
        assert state.get(m) != "open", "import cycle: " + " -> ".join([*trail, m])
        state[m] = "open"
        for n in graph[m]:
            if n != m and not (m.startswith(n + ".") or n == "tpsopt"):
                visit(n, [*trail, m])
        state[m] = "done"

    for m in graph:
        visit(m, [])


def test_each_requirement_key_is_spelled_in_at_most_two_files():
    """A requirement is one catalogue entry: its key appears in the catalogue and at most one more
    file of the package (the schema, if it must); solve, check, pareto, sweep and the reports read
    the catalogue."""
    from tpsopt.design.requirements import CATALOGUE

    texts = {path: path.read_text() for path in PACKAGE.rglob("*.py")}
    for key in CATALOGUE:
        files = sorted(str(p.relative_to(ROOT)) for p, text in texts.items() if key in text)
        assert "tpsopt/design/requirements.py" not in files or len(files) <= 2, f"{key}: {files}"
        assert len(files) <= 2, f"{key} is spelled in {len(files)} files: {', '.join(files)}"


def test_only_the_explorers_page_and_server_know_bokeh():
    """Bokeh (the explorer's web library) is imported by ``tpsopt.explore.page`` (its models) and
    ``tpsopt.explore.server`` (its server) only; everything the page shows comes from plain modules."""
    importers = sorted(str(p.relative_to(ROOT)) for p in PACKAGE.rglob("*.py")
                       if any(isinstance(n, ast.Import | ast.ImportFrom) and
                              any(name.split(".")[0] == "bokeh" for name in _names(n))
                              for n in ast.walk(ast.parse(p.read_text()))))
    assert importers == ["tpsopt/explore/page.py", "tpsopt/explore/server.py"]


def _names(node) -> list[str]:
    return [node.module or ""] if isinstance(node, ast.ImportFrom) else [a.name for a in node.names]


def test_settings_from_the_environment_are_read_in_one_module():
    """``TPSOPT_*`` variables and ``CC`` are read by ``tpsopt.settings`` only (solvers ask it)."""
    readers = [str(p.relative_to(ROOT)) for p in PACKAGE.rglob("*.py") if p.name != "settings.py"
               and any(f'environ.get("{v}' in p.read_text() or f'environ["{v}' in p.read_text()
                       for v in ("TPSOPT_", "CC"))]
    assert not readers, f"read the environment's settings: {readers}"


def test_the_compile_cache_is_the_test_sessions_own(compile_cache):
    from tpsopt.solvers.functions import cache_folder

    assert cache_folder() == compile_cache


def test_no_function_above_the_complexity_limit():
    """Cyclomatic complexity (radon's measure) of every function and method in tpsopt/."""
    too_complex = [f"{path.relative_to(ROOT)}:{block.lineno} {block.name} ({block.complexity})"
                   for path in PACKAGE.rglob("*.py") for block in cc_visit(path.read_text())
                   if block.complexity > MAX_COMPLEXITY]
    assert not too_complex, f"functions above complexity {MAX_COMPLEXITY}: " + ", ".join(too_complex)


def _imported_modules(code: str) -> set[str]:
    out = subprocess.run([sys.executable, "-X", "importtime", "-c", code], capture_output=True, text=True,
                         cwd=ROOT, check=True)
    return {line.split("|")[-1].strip() for line in out.stderr.splitlines() if line.startswith("import time:")}


def test_import_tpsopt_loads_neither_pandas_nor_matplotlib():
    """``import tpsopt`` loads no heavy library (its public names load on first use); the first
    use of ``simulate`` loads CasADi, still neither pandas nor matplotlib (nor the optimiser)."""
    loaded = _imported_modules("import tpsopt")
    assert "tpsopt" in loaded and not loaded & {"casadi", "numpy", "pandas", "matplotlib"}
    used = _imported_modules("import tpsopt; tpsopt.simulate")
    assert "casadi" in used and not used & {"pandas", "matplotlib", "tpsopt.optimize.program"}


def test_cli_simulate_loads_only_what_it_runs():
    """A ``simulate`` of a design file, printed, loads neither pandas nor matplotlib, nor the hand's
    schema, the requirement catalogue, ``numpy.polynomial``, or (in the virtual machine, nothing to
    build or write) the background builder, ``subprocess`` and ``tempfile``: each costs a command
    milliseconds."""
    design = PROBLEMS / "paper" / "table2" / "row04.yaml"
    code = f"import os, sys; os.environ['TPSOPT_JIT'] = '0'; sys.argv = ['tpsopt', 'simulate', {str(design)!r}]; " \
           "import runpy; runpy.run_module('tpsopt', run_name='__main__')"
    loaded = _imported_modules(code)
    assert "tpsopt.solvers.loading" in loaded
    assert not loaded & {"pandas", "matplotlib", "tpsopt.design.hand", "tpsopt.design.requirements",
                         "tpsopt.solvers.background", "subprocess", "tempfile", "numpy.polynomial"}


def test_one_design_build_per_start_and_per_verification(monkeypatch):
    """A solve builds a design (``Design.with_values``, the one way a design is changed) at most
    once per screened sample, once per start and once per verification, and never re-reads a
    design file."""
    import tpsopt
    from tpsopt import Design

    calls = {"with_values": 0}
    original = Design.with_values

    def counting(self, values):
        calls["with_values"] += 1
        return original(self, values)

    monkeypatch.setattr(Design, "with_values", counting)
    problem = tpsopt.load_problem(PROBLEMS / "orthosis.yaml")
    result = tpsopt.solve(problem)
    verifications = sum(1 for s in result.starts if s.design is not None)
    assert result.succeeded and result.summary["multistart"]["planned"] >= 30
    assert calls["with_values"] <= result.screen.samples + len(result.starts) + verifications


def test_plots_import_only_pandas_matplotlib_and_numpy():
    tree = ast.parse((PACKAGE / "output" / "plots.py").read_text())
    roots = {a.name.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    roots |= {n.module.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module}
    assert roots <= {"__future__", "matplotlib", "numpy", "pandas"}
