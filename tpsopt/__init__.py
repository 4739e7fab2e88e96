"""tpsopt: design and optimisation of a finger's flexor tendon-pulley system.

The model is the 3R pseudo-rigid-body finger of Khatik, Nishad and Saxena ("Comprehending finger
flexor tendon pulley system using a computational analysis"). Units: mm, N, degrees, MPa.

    design = tpsopt.load_design("problems/paper/table2/row04.yaml")
    result = tpsopt.simulate(design, at=[5.0, 8.0])          # .curve (DataFrame), .summary (dict)
    best = tpsopt.solve(tpsopt.load_problem("problems/orthosis.yaml"))
    report = tpsopt.check(tpsopt.load_spec("problems/specs/orthosis-grasp.yaml"), design)
"""

import sys as _sys

if _sys.argv and (_sys.argv[0] == "-m" or _sys.argv[0].endswith("/tpsopt")):  # the command line starts
    from tpsopt.control import record_signals as _record_signals

    _record_signals()  # before any heavy import (the command's, next): a Ctrl-C while they load is acted on cleanly

# The public names, each imported on first use (PEP 562): a command loads only what it runs (the
# optimiser's modules, matplotlib and pandas stay out of a ``simulate``).
_PUBLIC = {
    "ConfigError": "tpsopt.design.errors", "Design": "tpsopt.design.domain", "Problem": "tpsopt.design.problem",
    "load_problem": "tpsopt.design.problem", "design_from_dict": "tpsopt.design.schema",
    "load_design": "tpsopt.design.schema", "load_spec": "tpsopt.design.spec",
    "SolveResult": "tpsopt.optimize.multistart", "solve": "tpsopt.optimize.multistart",
    "pareto": "tpsopt.optimize.pareto", "evaluate": "tpsopt.solvers.batch", "LoadingResult": "tpsopt.solvers.loading",
    "simulate": "tpsopt.solvers.simulation", "check": "tpsopt.specs.check",
    "draw_finger": "tpsopt.output.views", "plot_flexion": "tpsopt.output.views", "plot_front": "tpsopt.output.views",
}


__all__ = ["__version__", *sorted(_PUBLIC)]


def __getattr__(name):
    """A public name, imported from its module on first use; the installed version."""
    if name == "__version__":
        from importlib.metadata import PackageNotFoundError, version

        try:
            return version("tpsopt")
        except PackageNotFoundError:
            return "unknown"
    if name in _PUBLIC:
        import importlib

        value = getattr(importlib.import_module(_PUBLIC[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'tpsopt' has no attribute {name!r}")


def __dir__():
    return sorted([*globals(), *_PUBLIC])
