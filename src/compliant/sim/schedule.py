"""What a run is asked to do over time: the reference, the tangent path and the setpoint.

Evaluated at an array of sample times for one run, or at one time for many runs with
per-run parameters (numpy or JAX arrays): the compiled engine evaluates them period by
period instead of storing them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .._numeric import namespace

__all__ = ["Schedule", "approach_at", "setpoint_at", "tangent_at"]


def tangent_at(t: Any, s0: Any, s_travel: Any, s_duration: Any) -> Any:
    """The tangent position ``s(t) = s0 + s_travel (1 - cos(pi t / s_duration)) / 2`` up
    to ``s_duration``, then ``s0 + s_travel`` (in, or m; ``t`` in s)."""
    xp = namespace(t, s0)
    phase = xp.minimum(t / s_duration, 1.0)
    return s0 + s_travel * (1.0 - xp.cos(np.pi * phase)) / 2.0


def approach_at(t: np.ndarray, x0: float, x_r: float, speed: float) -> np.ndarray:
    """The normal reference reaching ``x_r`` from ``x0`` at ``speed`` (in/s, or m/s; 0: a
    step at ``t = 0``), then holding it."""
    if speed <= 0 or x_r == x0:
        return np.full_like(t, x_r)
    return x0 + np.sign(x_r - x0) * np.minimum(speed * t, abs(x_r - x0))


def setpoint_at(t: Any, F_r: Any, rise_time: Any) -> Any:
    """The force setpoint ``F_r (1 - cos(pi t / rise_time)) / 2`` up to ``rise_time``,
    then ``F_r`` (lb, or N); ``rise_time = 0`` is a step."""
    xp = namespace(t, F_r)
    rise = xp.asarray(rise_time, dtype=float)
    ramp = xp.where(rise > 0, xp.minimum(t / xp.where(rise > 0, rise, 1.0), 1.0), 1.0)
    return F_r * (1.0 - xp.cos(np.pi * ramp)) / 2.0


@dataclass(frozen=True)
class Schedule:
    """Per-run schedules of ``n`` runs (floats, or arrays of ``n``): the normal reference
    ``x_r`` (a step at ``t = 0``), the tangent path (``s0``, ``s_travel``, ``s_duration``)
    and, in admittance, the setpoint (``F_r`` reached over ``rise_time``; None: none)."""

    x_r: Any
    s0: Any = 0.0
    s_travel: Any = 0.0
    s_duration: Any = 1.0
    F_r: Any = None
    rise_time: Any = 0.0

    def at(self, t: Any) -> tuple[Any, Any, Any]:
        """``(x_r, s, F_r)`` at time ``t`` (``F_r`` is 0 without a setpoint)."""
        s = tangent_at(t, self.s0, self.s_travel, self.s_duration)
        F_r = 0.0 if self.F_r is None else setpoint_at(t, self.F_r, self.rise_time)
        return self.x_r + 0.0 * t, s, F_r
