"""Invariants of the model on random valid designs (hypothesis).

- moment arm = -dL/dtheta_j, L the tendon path length (central differences, step 1e-6 rad,
  tolerance 1e-6 mm: the difference quotient's truncation and rounding errors are below 1e-8);
- equilibrium residual below 1e-9 N mm at every recorded state;
- numpy and CasADi evaluations of the same model agree to 1e-12 (relative);
- ROF never decreases as tension rises, for designs whose moment arms stay positive.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.strategies import designs
from tpsopt.design.schema import read_design
from tpsopt.model.geometry import finger_geometry
from tpsopt.model.outputs import state_outputs
from tpsopt.model.tendon import moment_arm, path_length, tendon_path
from tpsopt.names import JOINTS
from tpsopt.solvers.functions import outputs_function, residual_function
from tpsopt.solvers.loading import max_residual_Nmm, simulate
from tpsopt.solvers.model_inputs import layout_of, parameter_vector, parameters_of

# derandomize: CI runs the same examples every time (a fixed seed), so a red run is reproducible
SETTINGS = settings(max_examples=25, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
FD_STEP_RAD = 1e-6
FD_TOL_MM = 1e-6


@st.composite
def design_and_state(draw):
    design = read_design(draw(designs()))
    layout = layout_of(design)
    theta = [draw(st.floats(0.0, math.radians(lim))) for lim in design.finger.limits_deg]
    flexible = []
    for _ in layout.flexible:
        flexible += [draw(st.floats(0.05, 1.0)), draw(st.floats(-0.8, 0.8))]
    return design, layout, np.array(theta + flexible)


@SETTINGS
@given(design_and_state())
def test_moment_arm_is_minus_the_path_length_derivative(case):
    design, layout, state = case
    params = parameters_of(design)
    geometry = finger_geometry(layout, params, state)
    for tendon in layout.tendons:
        path = tendon_path(tendon, geometry)
        for j in range(3):
            if not layout.spans(tendon, j):
                continue
            arm = moment_arm(path, geometry.joints[j], j)
            lengths = []
            for sign in (1, -1):
                shifted = state.copy()
                shifted[j] += sign * FD_STEP_RAD
                lengths.append(path_length(tendon_path(tendon, finger_geometry(layout, params, shifted))))
            derivative = (lengths[0] - lengths[1]) / (2 * FD_STEP_RAD)
            assert abs(arm + derivative) < FD_TOL_MM


@SETTINGS
@given(design_and_state())
def test_numpy_and_casadi_agree(case):
    design, layout, state = case
    tension, share = 6.0, design.loading.fds_share
    numeric = state_outputs(layout, parameters_of(design), state, tension, share)
    fn, names = outputs_function(layout)
    symbolic = np.asarray(fn(state, parameter_vector(design, layout), tension, share)).ravel()
    assert list(numeric) == list(names)
    np.testing.assert_allclose(np.array([float(v) for v in numeric.values()]), symbolic, rtol=1e-12, atol=1e-12)


@SETTINGS
@given(designs())
def test_every_recorded_state_is_in_equilibrium(data):
    design = read_design(data)
    result = simulate(design)
    # A run may stop where the equilibrium path folds (reported as a failure); what it recorded
    # up to there must still be in equilibrium.
    assert len(result.curve) > 1
    assert max_residual_Nmm(result) < 1e-9
    layout = layout_of(design)
    states = _states(result, layout)
    # the curve's columns rebuild the states the result carries
    np.testing.assert_allclose(states, result.states, rtol=1e-12, atol=1e-12)
    r = np.asarray(residual_function(layout)(
        states, parameter_vector(design, layout), result.curve["tension_N"].to_numpy()[None, :],
        design.loading.fds_share, result.curve[[f"locked_{j}" for j in JOINTS]].to_numpy().T * 1.0,
    ))
    assert np.abs(r).max() < 1e-10


def _states(result, layout):
    curve = result.curve
    cols = [np.radians(curve[f"theta_{j}_deg"].to_numpy()) for j in JOINTS]
    for i in layout.flexible:
        name = layout.pulleys[i].name
        height = result.design.pulleys[i].height_mm
        cols += [curve[f"reach_{name}_mm"].to_numpy() / height, np.radians(curve[f"tilt_{name}_deg"].to_numpy())]
    return np.vstack(cols)


@SETTINGS
@given(designs())
def test_rof_never_decreases_with_tension(data):
    result = simulate(read_design(data))
    curve = result.curve[result.curve["event"] != "at"]
    arms = curve[[c for c in curve if c.startswith("moment_arm_")]].to_numpy()
    if (arms > 0).all():
        assert (np.diff(curve["rof_deg"].to_numpy()) >= -1e-9).all()
