"""Many independent one-axis loops stepped together as numpy arrays (the campaign engine).

The loops are the one-axis loop of :func:`compliant.sim.simulate`, with the same models
and the same control stage run elementwise: a :class:`compliant.models.ServoAxis` whose
parameters and surface hold one value per loop, a :class:`compliant.models.ForceSensor`
with per-loop parameters, and a :class:`compliant.control.ControlStage` whose
compensator has per-loop gains. All loops share the control period.
``tests/batch_test.py`` checks the batch against the scalar loop to 1e-9.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import fields
from typing import Any

import numpy as np

from ..control.base import Compensator
from ..control.stage import ControlStage, as_stage
from ..models import ForceSensor, ServoAxis
from .loop import check_targets

__all__ = ["simulate_batch", "stack_params"]


def stack_params(items: Sequence[Any], names: Sequence[str] | None = None) -> Any:
    """One parameter object for ``n`` loops from ``n`` objects of one class.

    A field equal in every object keeps its value; the others become arrays of shape
    ``(n,)``. ``names``: the fields to take (the others keep their defaults).
    """
    cls = type(items[0])
    values = {}
    for f in fields(cls):
        if names is not None and f.name not in names:
            continue
        column = [getattr(p, f.name) for p in items]
        same = all(v == column[0] for v in column)
        values[f.name] = column[0] if same else np.array(column)
    return cls(**values)


def simulate_batch(
    controller: ControlStage | Compensator,
    axis: ServoAxis,
    sensor: ForceSensor | None,
    *,
    k_e: np.ndarray,
    x_r: np.ndarray,
    F_r: np.ndarray | None = None,
    x0: np.ndarray | None = None,
) -> dict[str, Any]:
    """Run ``n`` loops for ``samples`` periods of the stage's control period.

    ``k_e``, ``x_r`` and ``F_r``: shaped ``(samples, n)`` (stiffness in lb/in, reference
    position in in, setpoint in lb, or SI); ``x0``: initial positions (default: on the
    surface). ``sensor``: the measurement (exact when None). Returns ``t`` and arrays
    of shape ``(samples, n)``: ``x``, ``v``, ``F``, ``F_meas``, ``x_c``, ``x_f``, and the
    law's signals.
    """
    stage = as_stage(controller)
    if stage.supervisor is not None:
        raise TypeError("batch runs are unsupervised: the supervisor steps one loop at a time")
    dt = stage.dt
    if not np.isclose(axis.dt, dt, rtol=1e-12, atol=0.0):
        raise ValueError(f"the axis period {axis.dt} differs from the control period {dt}")
    check_targets(stage, F_r, 0.0)
    samples, n = k_e.shape
    surface = axis.surface
    stage.reset()
    surface.reset()
    if sensor is not None:
        sensor.reset()
    x_e = np.broadcast_to(surface.params.x_e, (n,))
    x = np.array(x_e if x0 is None else x0, dtype=float)
    v = np.zeros(n)
    names = ("x", "v", "F", "F_meas", "x_c", "x_f", *stage.signal_names)
    out: dict[str, Any] = {name: np.empty((samples, n)) for name in names}
    zero = np.zeros(n)
    for i in range(samples):
        k_e_i = k_e[i]
        if i and np.any(k_e_i != k_e[i - 1]):
            surface.change(x, k_e[i - 1], k_e_i)
        F = surface.force(x, v, k_e_i)
        F_meas = F if sensor is None else sensor.measure(F)
        x_c = stage.step(F_meas, F_r=zero if F_r is None else F_r[i], x_r=x_r[i], v=v, x_e=x_e)
        out["x"][i], out["v"][i], out["F"][i], out["F_meas"][i] = x, v, F, F_meas
        out["x_c"][i], out["x_f"][i] = x_c, stage.x_f
        state = stage.state
        for name in stage.signal_names:
            out[name][i] = getattr(state, name)
        x, v = axis.advance(x, v, x_c, k_e_i)
    out["t"] = np.arange(samples) * dt
    return out
