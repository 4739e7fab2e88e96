"""Releasing a tendon with friction (``tpsopt.solvers.release``): stick, slide back, hysteresis.

References: the loading itself (without friction the release retraces it); the energy balance
(the actuator's work, integrated along the states, against the springs' stored energy: equal
without friction, larger with friction at every state, dissipation >= 0).
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.conftest import DATA, PROBLEMS, free_a2_problem
from tpsopt import load_design, simulate
from tpsopt.cli import main
from tpsopt.solvers.release import actuator_work_Nmm, elastic_energy_Nmm, release

ROW10 = PROBLEMS / "paper" / "table2" / "row10.yaml"


def _design(mu):
    return load_design(ROW10).with_values({"A2.friction": mu, "A4.friction": mu, "ground_friction": mu})


def test_without_friction_the_release_retraces_the_loading():
    design = _design(0.0)
    back = release(simulate(design, tension_N=8.0), steps=40)
    assert back.failure is None
    tensions = [float(t) for t in back.tensions_N if t > 0]
    forth = simulate(design, tension_N=8.0, at=tensions)
    for t, rof in zip(back.tensions_N, back.rof_deg, strict=True):
        if t > 0:
            assert rof == pytest.approx(forth.rof_at(float(t)), abs=1e-6)
    assert back.summary["extends_below_N"] == pytest.approx(8.0)  # it extends at once
    assert back.rof_deg[-1] == pytest.approx(0.0, abs=1e-9)


def test_with_friction_the_finger_sticks_then_extends_above_the_loading_curve():
    design = _design(0.2)
    loading = simulate(design, tension_N=8.0)
    back = release(loading, steps=80)
    assert back.failure is None
    s = back.summary
    assert s["extends_below_N"] < 7.0  # it holds its flexion while the pull falls by more than 1 N
    held = back.tensions_N >= s["extends_below_N"]
    assert np.allclose(back.rof_deg[held], back.rof_deg[0], atol=1e-6)
    tensions = [float(t) for t in back.tensions_N if t > 0]
    forth = simulate(design, tension_N=8.0, at=tensions)
    above = [rof - forth.rof_at(float(t)) for t, rof in zip(back.tensions_N, back.rof_deg, strict=True) if t > 0]
    assert min(above) > -1e-6 and max(above) > 30.0  # hysteresis: never below the loading, far above it
    assert s["residual_flexion_deg"] == pytest.approx(0.0, abs=1e-6)  # no tension holds nothing: the springs win
    # the tension left at the insertion rises while the pull falls, then follows it down
    insertion = back.column("tension_FDP_insertion_N")
    assert insertion[1] >= insertion[0] - 1e-9


@pytest.mark.parametrize("mu", [0.0, 0.1, 0.3])
def test_the_actuator_never_puts_in_less_than_the_springs_store(mu):
    """At every state of a loading and its release, the actuator's work is at least the elastic
    energy stored (friction dissipates); without friction the two are equal (to the trapezoid
    rule's error, 2e-5 of the energy)."""
    design = _design(mu)
    loading = simulate(design, tension_N=8.0)
    keep = [i for i, e in enumerate(loading.events) if e != "at"]
    back = release(loading, steps=200)
    assert back.failure is None
    tensions = np.r_[loading.tensions_N[keep], back.tensions_N[1:]]
    states = np.vstack([loading.states[:, keep].T, back.states[1:]])
    work = actuator_work_Nmm(design, tensions, states)
    stored = elastic_energy_Nmm(design, states)
    stored = stored - stored[0]
    scale = stored.max()
    assert (work - stored).min() >= -5e-5 * scale
    if mu == 0.0:
        assert np.abs(work - stored).max() <= 5e-5 * scale
    else:
        assert work[-1] - stored[-1] > 0.05 * scale  # a cycle dissipates


def test_simulate_release_on_the_command_line(capsys):
    assert main(["simulate", str(ROW10), "--release"]) == 0  # without friction: no hysteresis
    assert "then to 0 N: the finger holds until 8 N, ROF up to 0.0 deg" in capsys.readouterr().out


def test_check_tests_release_requirements_and_solve_refuses_them(tmp_path):
    """A spec may bound the hysteresis and ask the finger to extend again early on release:
    ``check`` tests both (C-C-C with mu = 0.2 everywhere: it holds its flexion down to about 6 N);
    a problem naming such a spec is refused with the reason (not optimised yet)."""
    from tpsopt.design.errors import ConfigError
    from tpsopt.design.problem import read_problem
    from tpsopt.design.spec import read_spec
    from tpsopt.specs.check import check

    design = _design(0.2)
    loose = read_spec({"tension_N": 8.0, "requirements": {"release_hysteresis_deg_max": 120.0,
                                                          "release_extends_N_min": 1.0}})
    tight = read_spec({"tension_N": 8.0, "requirements": {"release_hysteresis_deg_max": 10.0,
                                                          "release_extends_N_min": 7.9}})
    assert check(loose, design).passed
    failed = check(tight, design)
    assert [r.passed for r in failed.requirements] == [False, False]
    from tpsopt.output.text import format_check

    assert "release from 8 N: ROF hysteresis" in format_check(failed)
    (tmp_path / "spec.yaml").write_text("tension_N: 8.0\nrequirements: {release_hysteresis_deg_max: 30.0}\n")
    data = free_a2_problem(loading={"tension_N": 8.0}, constraints={"spec": "spec.yaml"})
    with pytest.raises(ConfigError, match="release_hysteresis_deg_max is tested by .check."):
        read_problem(data, name="p", source=str(tmp_path / "p.yaml"))


@pytest.mark.parametrize(("tension", "mu"), [(3.0, 0.2), (8.0, 0.2), (20.0, 0.2), (8.0, 0.05), (8.0, 0.4)])
def test_the_closed_form_onset_is_where_the_stepped_release_starts_to_extend(tension, mu):
    """``release_extends_N`` (``tpsopt.model.statics.release_onset_N``, from the loaded state
    alone) against the release stepped and bisected by ``tpsopt.solvers.release``: one tendon,
    free and locked joints; tolerance 1e-6 N (the bisection stops at 1e-9 of the tension, the
    state counts as moved at 1e-8 rad)."""
    loading = simulate(_design(mu), tension_N=tension)
    closed = loading.summary["release_extends_N"]
    back = release(loading, steps=50)
    assert back.failure is None
    assert back.summary["extends_below_N"] == pytest.approx(closed, abs=1e-6)
    assert 0 < closed < tension


@pytest.mark.parametrize("share", [0.3, 0.5, 0.7])
def test_with_two_tendons_the_closed_form_onset_is_a_bound_from_below(share):
    """Both tendons (the shared tension falls, the share kept): the finger cannot hold below the
    closed form, so the stepped release extends at or above it (here: at it, to 1e-6 N)."""
    from tpsopt.design.problem import load_problem

    design = load_problem(PROBLEMS / "both-tendons.yaml").design
    annular = {f"{p.name}.friction": 0.2 for p in design.pulleys if not p.flexible}
    design = design.with_values({**annular, "ground_friction": 0.2, "fds_share": share})
    loading = simulate(design, tension_N=8.0)
    back = release(loading, steps=50)
    assert back.failure is None
    assert back.summary["extends_below_N"] >= loading.summary["release_extends_N"] - 1e-6
    assert back.summary["extends_below_N"] == pytest.approx(loading.summary["release_extends_N"], abs=1e-6)
    for tendon in ("FDP", "FDS"):  # each tendon's insertion tension is on the branch
        assert back.column(f"tension_{tendon}_insertion_N")[-1] == pytest.approx(0.0, abs=1e-12)


def test_a_tension_history_releases_then_reloads_onto_the_loading_curve():
    """``tensions_N: [0, 8, 2, 10, 0]``: released to 2 N the finger first holds (as a plain
    release does), pulled again past 8 N it is back on the loading curve (the ROF of a loading
    from zero to 10 N, to 1e-6 deg), and at 0 N straight."""
    from tpsopt.solvers.release import follow

    design = _design(0.2)
    loading = simulate(design, tension_N=8.0)
    history = follow(loading, (2.0, 10.0, 0.0), steps=80)
    assert history.failure is None
    events = list(history.curve["event"])
    assert set(events) == {"release", "reload"} and events.index("reload") > 0
    top = int(np.argmax(history.tensions_N))
    assert history.tensions_N[top] == pytest.approx(10.0)
    assert history.rof_deg[top] == pytest.approx(simulate(design, tension_N=10.0).rof_at(10.0), abs=1e-6)
    assert history.summary["extends_below_N"] == pytest.approx(release(loading, steps=80).summary["extends_below_N"],
                                                               abs=1e-9)
    assert history.summary["residual_flexion_deg"] == pytest.approx(0.0, abs=1e-9)
    assert history.curve[[c for c in history.curve if c.startswith("locked_")]].notna().all().all()


def test_design_files_give_a_release_or_a_tension_history(tmp_path):
    """``loading.release: true`` or ``loading.tensions_N: [0, peak, ...]``: read, written back by
    ``Design.to_yaml`` as given, and refused with the key path where they do not make sense."""
    import yaml

    from tpsopt.design.errors import ConfigError
    from tpsopt.design.schema import read_design

    base = yaml.safe_load(ROW10.read_text())
    released = read_design({**base, "loading": {"tension_N": 6.0, "release": True}})
    assert released.loading.tension_N == 6.0 and released.loading.then_tensions_N == (0.0,)
    history = read_design({**base, "loading": {"tensions_N": [0, 8, 2.5, 10, 0]}})
    assert history.loading.tension_N == 8.0 and history.loading.then_tensions_N == (2.5, 10.0, 0.0)
    for design in (released, history):
        design.to_yaml(tmp_path / "d.yaml")
        assert load_design(tmp_path / "d.yaml").loading == design.loading
    refused = {
        "loading.release": {"release": "yes"},
        r"loading.tensions_N\[0\]": {"tensions_N": [1, 8, 0]},
        r"loading.tensions_N\[2\]": {"tensions_N": [0, 8, 8]},
        r"loading.tensions_N\[3\]": {"tensions_N": [0, 8, 2, -1]},
        "loading.tension_N": {"tension_N": 5.0, "tensions_N": [0, 8, 0]},
        "loading.tensions_N": {"tensions_N": 8},
    }
    for where, loading in refused.items():
        with pytest.raises(ConfigError, match=rf"^{where}: "):
            read_design({**base, "loading": loading})


def test_simulate_a_design_with_a_history_writes_both_branches(tmp_path, capsys):
    """A design file with ``loading.tensions_N``: ``simulate`` follows it, curve.csv has the
    loading then the branch (events release/reload), summary.json the hysteresis and the
    actuator tension for each ROF level."""
    import json

    import pandas as pd
    import yaml

    data = yaml.safe_load(ROW10.read_text())
    data["finger"] = {**(data.get("finger") or {}), "ground_friction": 0.2}
    data["loading"] = {"tensions_N": [0, 8, 3, 0], "steps": 60}
    (tmp_path / "d.yaml").write_text(yaml.safe_dump(data))
    assert main(["simulate", str(tmp_path / "d.yaml"), "--out", str(tmp_path / "out")]) == 0
    assert "then to 3, 0 N: the finger holds until" in capsys.readouterr().out
    curve = pd.read_csv(tmp_path / "out" / "curve.csv")
    assert {"step", "release"} <= set(curve["event"]) and curve["tension_N"].iloc[-1] == 0.0
    assert curve["locked_PIP"].notna().all()
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["release"]["then_tensions_N"] == [3.0, 0.0]
    assert set(summary["tension_for_rof_N"]) == {"90", "180"}  # 8 N is not enough for full flexion here


def test_the_tension_for_a_rof_is_where_the_loading_reaches_it():
    """``tension_for_rof_N``: a loading to that tension reaches the level (to 1e-6 deg), one to a
    millionth less does not; full flexion is the last lock's tension."""
    from tpsopt.solvers.loading import tensions_for_rof

    design = load_design(ROW10)
    loading = simulate(design, tension_N=12.0)
    found = tensions_for_rof(loading)
    assert set(found) == {"90", "180", "270"}
    assert found["270"] == pytest.approx(max(loading.summary["lock_tension_N"].values()), abs=1e-12)
    for level, tension in found.items():
        assert simulate(design, tension_N=tension).rof_at(tension) >= float(level) - 1e-6
        assert simulate(design, tension_N=tension * (1 - 1e-6)).rof_at(tension * (1 - 1e-6)) < float(level)


def test_a_rof_level_solved_in_state_and_tension_is_brents_crossing():
    """``rof_level``: the one Newton solve in (state, tension) at the ROF level is where Brent's
    method on the tension, an equilibrium solved at each trial, puts it (1e-8 of the tension, its
    own tolerance 1e-9), with the ROF at the level (1e-9 deg), on 12 random designs of both
    pulley kinds and one or two tendons; where the Newton solve fails, the crossing is used."""
    from tests.random_designs import random_designs
    from tpsopt.solvers.loading import RESIDUAL_TOLERANCE, replanned, rof_level
    from tpsopt.solvers.loading import simulate as load
    from tpsopt.solvers.newton import crossing

    checked = 0
    for design in random_designs(12, seed=3):
        loading = load(design, tension_N=12.0)
        run = replanned(loading)
        for level in (90.0, 180.0):
            found = rof_level(loading, level, run)
            if found is None or found[1] is None:
                continue
            tension, x, k = found
            locked = loading.locked[:, k - 1].astype(float)
            brent = crossing(lambda z, t, locked=locked, run=run: run.solve(z, t, locked), loading.states[:, k - 1],
                             loading.tensions_N[k - 1], loading.tensions_N[k],
                             lambda z, level=level: np.radians(level) - z[:3].sum(), RESIDUAL_TOLERANCE)
            assert tension == pytest.approx(brent[0], rel=1e-8)
            assert np.degrees(x[:3].sum()) == pytest.approx(level, abs=1e-9)
            checked += 1
    assert checked >= 15
    failing = replanned(loading)
    failing.evaluators = type("Failing", (), {"level": staticmethod(lambda *a: (np.zeros(len(x) + 1), np.inf)),
                                             "newton": run.evaluators.newton})()
    again = rof_level(loading, 90.0, failing)
    assert again[0] == pytest.approx(rof_level(loading, 90.0, run)[0], rel=1e-8) and again[1] is not None


def test_solve_bounds_the_release_and_the_stepped_release_meets_the_bound():
    """problems/friction-glove.yaml: full flexion at least tension with the finger extending again
    above 9 N on release. The program's bound (a closed form with a weight per joint on the
    simplex) binds, the optimum released step by step meets it, and it costs tension against the
    same problem without the release bound."""
    import dataclasses

    from tpsopt.design.problem import load_problem
    from tpsopt.design.requirements import meets
    from tpsopt.optimize.multistart import solve

    problem = load_problem(PROBLEMS / "friction-glove.yaml")
    quick = {**problem.starts, "count": 2, "grid": False, "screen": 128}
    bounded = solve(dataclasses.replace(problem, starts=quick))
    assert bounded.succeeded and not bounded.warnings
    limit = problem.constraints["release_extends_N_min"]
    stepped = bounded.summary["release"]["extends_below_N"]
    assert meets(stepped, limit, upper=False) and stepped == pytest.approx(limit, abs=1e-3)  # active
    free = {k: v for k, v in problem.constraints.items() if k != "release_extends_N_min"}
    unbounded = solve(dataclasses.replace(problem, constraints=free, starts=quick))
    assert unbounded.succeeded and unbounded.best.verified["release_extends_N"] < limit
    assert bounded.summary["tension_N"] > unbounded.summary["tension_N"] + 0.05


def test_a_release_bound_needs_the_friction_model():
    from tpsopt.design.errors import ConfigError
    from tpsopt.design.problem import read_problem

    data = free_a2_problem(constraints={"release_extends_N_min": 5.0})
    with pytest.raises(ConfigError, match="^constraints.release_extends_N_min: needs the friction model"):
        read_problem(data, name="p")
    data["finger"] = {"ground_friction": 0.0}
    assert read_problem(data, name="p").constraints["release_extends_N_min"] == 5.0


def test_a_front_over_the_release_bound_costs_tension_once_it_binds():
    """``pareto`` over ``release_extends_N_min``: every point verified and meeting its bound; the
    least tension does not fall as the bound rises, and is flat below the unbounded optimum's
    onset (the bound does not bind there)."""
    import dataclasses

    from tpsopt.design.problem import load_problem
    from tpsopt.optimize.pareto import pareto

    problem = load_problem(PROBLEMS / "friction-glove.yaml")
    problem = dataclasses.replace(problem, starts={**problem.starts, "count": 2, "grid": False, "screen": 128})
    table = pareto(problem, {"release_extends_N_min": (7.0, 10.0, 4)}).table
    assert table["verified"].all()
    assert (table["verified_release_extends_N"] >= table["bound_release_extends_N_min"] * (1 - 1e-7)).all()
    tension = table.sort_values("bound_release_extends_N_min")["objective_tension_N"].to_numpy()
    assert (np.diff(tension) >= -1e-3).all() and tension[-1] > tension[0] + 0.3
    assert tension[1] == pytest.approx(tension[0], abs=1e-3)  # 7 and 8 N: below the free onset (8.27 N)


def test_solve_can_maximise_where_the_released_finger_starts_to_extend():
    """``maximize: release_extends`` at 10 N (a glove that should open early when let go), ROF >=
    240 deg and Bw <= 10 mm: the optimum's stepped release starts to extend where the program
    says (1e-4 N, ``RELEASE_AGREEMENT_N``), no screened sample does better, and it opens earlier
    than the plain C-C-C routing of the same glove."""
    import dataclasses

    from tpsopt.design.problem import read_problem
    from tpsopt.optimize.multistart import solve

    free = {"A2": [2.5, 39.5], "A4": [2.5, 24.5]}
    data = {"name": "release-early", "finger": {"ground_friction": 0.2},
            "pulleys": [{"name": n, "phalanx": ph, "at": {"free": b, "start": "C"}, "width_mm": 2.0, "friction": 0.2}
                        for (n, b), ph in zip(free.items(), ("proximal", "middle"), strict=True)],
            "tendons": {"FDP": {"insertion": {"phalanx": "distal", "at": {"free": [2.5, 17.0], "start": "C"}}}},
            "loading": {"tension_N": 10.0}, "objective": {"maximize": "release_extends"},
            "constraints": {"rof_deg_min": 240.0, "bowstringing_mm_max": 10.0}}
    problem = read_problem(data, name="release-early")
    problem = dataclasses.replace(problem, starts={**problem.starts, "count": 2, "grid": False, "screen": 256})
    result = solve(problem)
    assert result.succeeded and not result.warnings
    value = result.summary["objective"]["value"]
    assert result.summary["release"]["extends_below_N"] == pytest.approx(value, abs=1e-4)
    assert result.screen.best is None or result.screen.best.objective <= value + 1e-3
    plain = simulate(problem.design, tension_N=10.0)
    assert value > plain.summary["release_extends_N"] + 0.5


def test_a_rof_level_past_a_pulley_contact_is_found_with_the_joint_held_where_they_met():
    """tests/data/pulleys-that-meet.yaml: P1 and M0 meet across the PIP at 8.4455 N and lock it
    at 91.6 deg. A ROF level between that contact and the next step is found between them, in a
    state with the PIP held where the pulleys met (1e-9 deg), not at its flexion limit, and the ROF
    there is the level (1e-6 deg); the stroke there lies between the two steps'. (A loading from
    zero to another tension meets the contact at another step: the bars have no thickness, and the
    contact is found on the step states.)"""
    from tpsopt.solvers.loading import replanned, stroke_at, tension_for_rof
    from tpsopt.solvers.loading import simulate as load

    design = load_design(DATA / "pulleys-that-meet.yaml")
    loading = load(design)
    met = loading.summary["pulley_contacts"]["PIP"]
    rof, tensions = loading.column("rof_deg"), loading.tensions_N
    k = int(np.searchsorted(tensions, met["tension_N"] + 0.1))
    level = float(rof[k]) - 0.05  # reached just past the contact, between two steps
    tension = tension_for_rof(loading, level)
    assert tensions[k - 1] < tension < tensions[k]
    x, r = replanned(loading).solve(loading.states[:, k - 1], tension, loading.locked[:, k - 1].astype(float))
    assert r < 1e-11
    assert np.degrees(x[1]) == pytest.approx(met["theta_deg"], abs=1e-9)
    assert np.degrees(x[:3]).sum() == pytest.approx(level, abs=1e-6)
    stroke = loading.column("stroke_mm")
    assert stroke[k - 1] < stroke_at(loading, tension) < stroke[k]
