"""Figures of results for a user composing their own: each takes an ``ax`` (or makes one) and
returns it, as scikit-fem's and matplotlib's plotting functions do. Imported on first use, so
that ``import tpsopt`` does not load matplotlib."""

from __future__ import annotations

from tpsopt.output import plots
from tpsopt.output.shapes import shapes_at_tensions


def plot_flexion(result, y: str = "rof_deg", ax=None, label=None, **style):
    """A loading's ``y`` (default the ROF, deg) against tension, N, with the joint-lock points.

    Parameters
    ----------
    result : LoadingResult
        From :func:`tpsopt.simulate`.
    y : str
        A curve column: ``rof_deg``, ``theta_PIP_deg``, ``bowstringing_PIP_mm``, ``stress_A4_MPa``, ...
    ax : matplotlib Axes, optional
    label : str, optional
        Legend label (default the design's name).

    Returns
    -------
    matplotlib Axes
    """
    ax = plots.plot_curve(result.curve, y, ax=ax, label=label or result.design.name, **style)
    return ax


def draw_finger(result, tensions_N=None, ax=None, **options):
    """The finger drawn at one or more tensions, overlaid: pulleys to scale and named, a key,
    joint angles and bowstringing beside it.

    Parameters
    ----------
    result : LoadingResult
    tensions_N : sequence of float, optional
        Tensions to draw, N (default the final one); drawn from the exact states where the
        loading has them (pass them as ``at`` to :func:`tpsopt.simulate`), else the nearest.
    ax : matplotlib Axes, optional
    **options
        ``annotate``, ``key``, ``limits``, ``title`` of ``tpsopt.output.plots.draw_finger``.

    Returns
    -------
    matplotlib Axes
    """
    tensions = tensions_N if tensions_N is not None else [result.summary["tension_N"]]
    return plots.draw_finger(shapes_at_tensions(result, list(tensions)), ax=ax, **options)


def plot_front(result, ax=None):
    """A one-bound Pareto front: the verified non-dominated points joined, dominated and
    unverified ones apart, the P/C/D grid of the free positions where there is one.

    Parameters
    ----------
    result : ParetoResult
        From :func:`tpsopt.pareto` with one swept bound.
    ax : matplotlib Axes, optional

    Returns
    -------
    matplotlib Axes
    """
    from tpsopt.design import requirements as catalogue

    if len(result.vary) != 1:
        raise ValueError("plot_front draws a sweep of one bound; this one swept two")
    bound = next(iter(result.vary))
    return plots.plot_front(result.table, "verified_" + catalogue.requirement(bound).quantity,
                            "verified_" + result.problem.objective.quantity,
                            result.grid if len(result.grid) else None, ax=ax,
                            limit=result.problem.constraints.get(bound), limit_label=f"the problem's {bound}")
