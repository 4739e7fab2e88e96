"""Releasing a tendon with friction (``tpsopt.solvers.release``): stick, slide back, hysteresis.

References: the loading itself (without friction the release retraces it); the energy balance
(the actuator's work, integrated along the states, against the springs' stored energy: equal
without friction, larger with friction at every state, dissipation >= 0).
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.conftest import PROBLEMS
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
    assert back.insertion_tension_N[1] >= back.insertion_tension_N[0] - 1e-9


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
    assert "released to 0 N: the finger holds until 8 N, ROF up to 0.0 deg" in capsys.readouterr().out


def test_check_tests_release_requirements_and_solve_refuses_them(tmp_path):
    """A spec may bound the hysteresis and ask the finger to extend again early on release:
    ``check`` tests both (C-C-C with mu = 0.2 everywhere: it holds its flexion down to about 6 N);
    a problem naming such a spec is refused with the reason (not optimised yet)."""
    from tpsopt.design.errors import ConfigError
    from tpsopt.design.problem import read_problem
    from tpsopt.design.spec import read_spec
    from tpsopt.optimize.check import check

    design = _design(0.2)
    loose = read_spec({"tension_N": 8.0, "requirements": {"release_hysteresis_deg_max": 120.0,
                                                          "release_extends_N_min": 1.0}})
    tight = read_spec({"tension_N": 8.0, "requirements": {"release_hysteresis_deg_max": 10.0,
                                                          "release_extends_N_min": 7.9}})
    assert check(loose, design).passed
    failed = check(tight, design)
    assert [r.passed for r in failed.requirements] == [False, False]
    assert "release from 8 N: ROF hysteresis" in str(failed)
    (tmp_path / "spec.yaml").write_text("tension_N: 8.0\nrequirements: {release_hysteresis_deg_max: 30.0}\n")
    data = {"pulleys": [{"name": "A2", "phalanx": "proximal", "at": {"free": [2.5, 39.5], "start": "C"}}],
            "tendons": {"FDP": {"insertion": {"phalanx": "distal", "at": "C"}}}, "loading": {"tension_N": 8.0},
            "objective": {"maximize": "rof"}, "constraints": {"spec": "spec.yaml"}}
    with pytest.raises(ConfigError, match="release requirements"):
        read_problem(data, name="p", source=str(tmp_path / "p.yaml"))
