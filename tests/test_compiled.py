"""Compiled and virtual-machine paths of a single ``simulate`` against each other, on designs of
every layout kind: annular and flexible pulleys, one tendon and two (random designs,
``tests/random_designs.py``), friction, an extensor, an extensor on the flexor's spool, a grasped
cylinder and a pinch (the shipped problems' designs). Reference: the virtual machine's numbers;
tolerance: ROF 1e-9 deg, bowstringing 1e-9 mm, every other recorded output 1e-9 of its scale (the
same doubles through the same operations, up to the C compiler's reordering)."""

from __future__ import annotations

import numpy as np
import pytest

from tests.conftest import PROBLEMS
from tests.random_designs import random_designs
from tpsopt import load_problem, simulate
from tpsopt.solvers.functions import evaluators
from tpsopt.solvers.model_inputs import layout_of

SHIPPED = ("friction-glove", "extensor-return", "spool-extensor", "cylinder-grasp", "thumb-pinch")


def _designs():
    return [*random_designs(4, seed=21), *(load_problem(PROBLEMS / f"{name}.yaml").design for name in SHIPPED)]


@pytest.mark.slow
def test_compiled_and_virtual_machine_loadings_are_equal(tmp_path, monkeypatch):
    monkeypatch.setenv("TPSOPT_CACHE", str(tmp_path / "cache"))
    kinds = set()
    for design in _designs():
        monkeypatch.setenv("TPSOPT_JIT", "0")
        vm = simulate(design)
        monkeypatch.setenv("TPSOPT_JIT", "1")
        compiled = simulate(design)
        assert evaluators(layout_of(design)).compiled  # (TPSOPT_JIT=1: built before the run)
        assert vm.converged and compiled.converged and vm.events == compiled.events
        np.testing.assert_allclose(compiled.tensions_N, vm.tensions_N, rtol=0, atol=1e-9)
        for name in vm.output_names:
            want, got = vm.column(name), compiled.column(name)
            tol = 1e-9 if name == "rof_deg" or name.startswith("bowstringing") else 1e-9 * max(1.0, np.abs(want).max())
            np.testing.assert_allclose(got, want, rtol=0, atol=tol, err_msg=f"{design.name}: {name}")
        for key in ("tension_for_rof_N", "stroke_for_rof_mm"):
            assert compiled.summary[key].keys() == vm.summary[key].keys()
            for level, value in vm.summary[key].items():
                assert compiled.summary[key][level] == pytest.approx(value, rel=1e-9)
        layout = layout_of(design)
        kinds.add((bool(layout.flexible), len(layout.tendons), layout.friction, layout.extensor is not None,
                   layout.spool, layout.contact))
    assert len(kinds) >= 6  # layouts of every kind above, not one kind six times
