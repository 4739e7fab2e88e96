"""Measurements of a finger for ``tpsopt fit``: a CSV file with units in its header, read and checked.

Three kinds of data, told apart by their columns (a file may hold several):

- tension against joint angles: ``tension_N`` and any of ``theta_MCP_deg``, ``theta_PIP_deg``,
  ``theta_DIP_deg`` (a goniometer or motion capture while the actuator pulls; the ``curve.csv``
  that ``simulate --out`` writes is such a file as it is);
- tension against stroke: ``tension_N`` and ``stroke_mm`` (the actuator's own sensors);
- passive moment against angle, per joint: ``theta_{J}_deg`` and ``moment_{J}_Nmm`` (the joint
  turned by hand with the tendon slack; the moment resists flexion).

Other columns are ignored, but one that names a quantity without its unit (``tension``,
``theta_PIP``, ``stroke``) is refused, as are missing, non-numeric or non-finite cells (row and
column named), angles outside the finger's range and fewer points than parameters.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tpsopt.design.errors import ConfigError
from tpsopt.names import JOINTS

ANGLE_COLUMNS = tuple(f"theta_{j}_deg" for j in JOINTS)
MOMENT_COLUMNS = tuple(f"moment_{j}_Nmm" for j in JOINTS)
QUANTITIES = {"tension": "tension_N", "stroke": "stroke_mm", **{f"theta_{j}": f"theta_{j}_deg" for j in JOINTS},
              **{f"moment_{j}": f"moment_{j}_Nmm" for j in JOINTS}}
MAX_ROWS = 100_000


@dataclass(frozen=True)
class Measurements:
    """Checked data: ``tension_N`` (n,) with ``angles_deg`` {joint: (n,) or None}, ``stroke_mm``
    (n,) or None, and ``passive`` {joint: (angles deg, moments N mm)}; ``source`` the file."""

    tension_N: np.ndarray | None
    angles_deg: dict
    stroke_mm: np.ndarray | None
    passive: dict
    source: str = ""

    @property
    def count(self) -> int:
        """How many measured numbers the fit has to match."""
        n = sum(len(v) for v in self.angles_deg.values())
        n += 0 if self.stroke_mm is None else len(self.stroke_mm)
        return n + sum(len(a) for a, _ in self.passive.values())


def read_measurements(path, finger) -> Measurements:
    """Read and check a measurement CSV for a finger (its limits bound the angles)."""
    path = Path(path)
    where = path.name
    table = _table(path, where)
    for column in table.columns:
        if column.strip() in QUANTITIES:
            raise ConfigError(f"{where}: column {column!r}", f"has no unit; name it {QUANTITIES[column.strip()]}")
    used = [c for c in ("tension_N", "stroke_mm", *ANGLE_COLUMNS, *MOMENT_COLUMNS) if c in table.columns]
    values = {c: _numbers(table[c], c, where) for c in used}
    _check_angles(values, finger, where)
    tension = values.get("tension_N")
    angles = {j: values[f"theta_{j}_deg"] for j in JOINTS if tension is not None and f"theta_{j}_deg" in values}
    passive = {j: (values[f"theta_{j}_deg"], values[f"moment_{j}_Nmm"]) for j in JOINTS
               if f"moment_{j}_Nmm" in values}
    stroke = values.get("stroke_mm") if tension is not None else None
    if tension is not None and (tension < 0).any():
        row = int(np.argmax(tension < 0))
        raise ConfigError(f"{where}: row {row + 2}, column tension_N", f"must be at least 0; got {tension[row]:g}")
    data = Measurements(tension, angles, stroke, passive, str(path))
    if not data.count:
        raise ConfigError(where, "has no data tpsopt can fit: give tension_N with theta_{MCP,PIP,DIP}_deg or "
                          "stroke_mm, or theta_{J}_deg with moment_{J}_Nmm")
    return data


def _table(path: Path, where: str):
    """The CSV as text cells (checked one by one after), at most ``MAX_ROWS`` rows."""
    import pandas as pd

    try:
        table = pd.read_csv(path, dtype=str, keep_default_na=False, nrows=MAX_ROWS + 1)
    except (OSError, UnicodeDecodeError, pd.errors.ParserError, pd.errors.EmptyDataError) as exc:
        raise ConfigError(where, f"cannot be read as CSV ({type(exc).__name__}): a header line with units, then "
                          "one row per measurement") from None
    if len(table) > MAX_ROWS:
        raise ConfigError(where, f"has more than {MAX_ROWS} rows")
    return table


def _numbers(column, name: str, where: str) -> np.ndarray:
    out = np.empty(len(column))
    for k, text in enumerate(column):
        try:
            value = float(text)
        except ValueError:
            value = math.nan
        if not math.isfinite(value):
            shown = repr(text) if text.strip() else "an empty cell"
            raise ConfigError(f"{where}: row {k + 2}, column {name}", f"must be a finite number; got {shown}")
        out[k] = value
    return out


def _check_angles(values: dict, finger, where: str) -> None:
    """Every measured angle within the finger's range: from its hyperextension stop (or -90 deg)
    to its flexion limit (a reading past it is a mistake of units or of joint)."""
    for j, joint in enumerate(JOINTS):
        name = f"theta_{joint}_deg"
        if name not in values:
            continue
        low = finger.extension_limits_deg[j] if finger.extension_limits_deg else -90.0
        high = finger.limits_deg[j]
        bad = (values[name] < low - 1e-6) | (values[name] > high + 1e-6)
        if bad.any():
            row = int(np.argmax(bad))
            raise ConfigError(f"{where}: row {row + 2}, column {name}",
                              f"must be from {low:g} to {high:g} deg (the finger's range); got {values[name][row]:g}")
