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

    _record_signals()  # before the heavy imports below: a Ctrl-C while they load is acted on cleanly

from tpsopt.design.domain import Design  # noqa: E402
from tpsopt.design.errors import ConfigError
from tpsopt.design.problem import Problem, load_problem
from tpsopt.design.schema import design_from_dict, load_design
from tpsopt.design.spec import load_spec
from tpsopt.optimize.multistart import SolveResult, solve
from tpsopt.optimize.pareto import pareto
from tpsopt.solvers.batch import evaluate
from tpsopt.solvers.loading import LoadingResult
from tpsopt.solvers.simulation import simulate
from tpsopt.specs.check import check


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("tpsopt")
    except PackageNotFoundError:
        return "unknown"



__version__ = _version()

__all__ = ["__version__", "ConfigError", "Design", "LoadingResult", "Problem", "SolveResult", "check",
           "design_from_dict", "draw_finger", "evaluate", "load_design", "load_problem", "load_spec", "pareto",
           "plot_flexion", "plot_front", "simulate", "solve"]
_VIEWS = ("draw_finger", "plot_flexion", "plot_front")


def __getattr__(name):
    """The plotting functions, imported on first use (they load matplotlib)."""
    if name in _VIEWS:
        from tpsopt.output import views

        return getattr(views, name)
    raise AttributeError(f"module 'tpsopt' has no attribute {name!r}")
