"""The fixed-step loop where a compensator, the servo axis and its surface meet.

At each control sample ``t_i = i dt``: the surface gives the true force, the sensor the
measured one, the control stage the command ``x_c`` (:class:`compliant.control.ControlStage`),
which is held while the axis advances one period. Nothing else couples them.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from operator import attrgetter
from typing import Any

import numpy as np

from .._numeric import NonFiniteError, table
from ..control.base import Compensator
from ..control.stage import ControlStage, as_stage
from ..models import ForceSensor, ServoAxis, force_jump
from .result import Result

__all__ = [
    "PROGRESS_SAMPLES",
    "SimulationDivergedError",
    "add_target_columns",
    "check_targets",
    "run_info",
    "simulate",
]

#: A loop tells its ``progress`` callback the simulated time every this many samples.
PROGRESS_SAMPLES = 4096


class SimulationDivergedError(RuntimeError):
    """The simulated loop produced a non-finite signal (an unstable loop, say).

    ``result``: what the loop recorded up to the sample before (its ``meta`` says
    ``diverged``), or None."""

    def __init__(self, message: str, result: Result | None = None) -> None:
        super().__init__(message)
        self.result = result


def check_targets(stage: ControlStage, F_r: Any, F_target: Any) -> None:
    """Refuse a run with no force to judge: admittance needs ``F_r``, compliance a target."""
    name = type(stage.law).__name__
    if stage.mode == "admittance" and F_r is None:
        raise ValueError(f"{name} is an admittance compensator: give F_r")
    if stage.mode != "admittance" and F_target is None and "F_m" not in stage.signal_names:
        raise ValueError(f"{name} has no target force: give F_target")


def add_target_columns(
    columns: dict[str, np.ndarray],
    stage: ControlStage,
    logged: list[Any],
    F_r: Any,
    F_target: Any,
    n: int,
) -> None:
    """Add ``F_r``/``F_target`` and the law's logged signals to a run's ``columns``
    (a signal never replaces a column the loop recorded, such as a supervised ``x_f``)."""
    sig = table(logged, len(stage.signal_names))
    named = dict(zip(stage.signal_names, sig.T, strict=True))
    if stage.mode == "admittance":
        columns["F_r"] = columns["F_target"] = np.asarray(F_r, dtype=float)
    elif "F_m" in named:
        columns["F_target"] = named["F_m"]
    else:
        columns["F_target"] = np.broadcast_to(np.asarray(F_target, dtype=float), (n,))
    for name, values in named.items():
        columns.setdefault(name, values)


def run_info(stage: ControlStage) -> dict[str, Any]:
    """The metadata every run records about its control stage."""
    accel_max = math.inf if stage.supervisor is None else stage.supervisor.sup.accel_max
    return {
        "controller": type(stage.law).__name__,
        "mode": stage.mode,
        "dt": stage.dt,
        "accel_max": accel_max if math.isfinite(accel_max) else None,
        "adapted_gains": list(stage.gains),
        "faults": [
            {"sample": f.sample, "t": f.sample * stage.dt, "kind": f.kind, "detail": f.detail}
            for f in stage.faults
        ],
    }


def simulate(
    controller: ControlStage | Compensator,
    axis: ServoAxis,
    sensor: ForceSensor,
    *,
    x_r: np.ndarray,
    F_r: np.ndarray | None = None,
    F_target: np.ndarray | float | None = None,
    s: np.ndarray | float = 0.0,
    x0: float | None = None,
    probe: Any = None,
    faults: Any = None,
    meta: dict[str, Any] | None = None,
    progress: Callable[[float], None] | None = None,
) -> Result:
    """Run the loop over the samples of ``x_r``, one per control period of ``controller``
    (a :class:`compliant.control.ControlStage`, or a compensator to make one of).

    - ``x_r``: reference position at each sample (applied from ``t = 0``);
    - ``F_r``: force setpoint, required in admittance mode (it is also ``F_target``);
    - ``F_target``: the target force for a compliance run (MRAC records its own ``F_m``);
    - ``s``: tangent position at each sample (for stiffness that varies along the surface);
    - ``x0``: initial position, at rest (default: on the surface, ``x_e``);
    - ``probe``: for proximity control, the source of the virtual force instead of the
      surface and force sensor (:class:`compliant.models.ProfileProbe` or
      :class:`compliant.models.WorldModelProbe`); it sees the end-effector at
      ``(s, x, 0)`` in the task frame, and its record adds columns;
    - ``faults``: a :class:`compliant.models.FaultInjector` between the sensor and the
      compensator (drops arrive as ``None``: supervise the compensator to bridge them);
      a supervisor is also given the sample counter;
    - ``progress``: told the simulated time (s) every ``PROGRESS_SAMPLES`` samples.

    The axis must be built for the stage's period. Returns a :class:`Result` with
    columns ``t, x, v, x_r, x_c, x_f, k_e, F, F_meas, F_target`` and the compensator's
    signals.
    """
    stage = as_stage(controller)
    dt = stage.dt
    if not np.isclose(axis.dt, dt, rtol=1e-12, atol=0.0):
        raise ValueError(f"the axis period {axis.dt} differs from the control period {dt}")
    check_targets(stage, F_r, F_target)
    n = len(x_r)
    t = np.arange(n) * dt
    surface = axis.surface
    x_e = surface.params.x_e
    jump = float(force_jump(surface.params))
    k_e = np.broadcast_to(surface.stiffness(t, s), (n,)).tolist()
    x_r_list = np.asarray(x_r, dtype=float).tolist()
    F_r_list = np.asarray(F_r, dtype=float).tolist() if F_r is not None else [0.0] * n
    step, force, measure, advance = stage.step, surface.force, sensor.measure, axis.advance
    signals, law = attrgetter(*stage.signal_names), stage.law
    stage.reset()
    sensor.reset()
    s_list = np.broadcast_to(np.asarray(s, dtype=float), (n,)).tolist()
    extras: list[dict[str, Any]] = []
    if probe is not None:
        probe.reset()
    if faults is not None:
        faults.reset()
    counter: int | None = None
    axis.events = 0
    surface.reset()
    x, v = (x_e if x0 is None else float(x0)), 0.0
    rows: list[tuple[float, ...]] = []
    logged: list[Any] = []
    i = 0
    try:
        for i in range(n):
            if progress is not None and not i % PROGRESS_SAMPLES:
                progress(i * dt)
            k_e_i, x_r_i = k_e[i], x_r_list[i]
            if i and k_e_i != k_e[i - 1]:
                surface.change(x, k_e[i - 1], k_e_i)
            if probe is None:
                F = force(x, v, k_e_i)
                F_meas = measure(F)
            else:
                F, record = probe.sense(i * dt, (s_list[i], x, 0.0))
                F_meas = F
                extras.append(record)
            if faults is not None:
                F_meas, counter = faults.apply(i, F_meas)
            x_c = step(F_meas, F_r=F_r_list[i], x_r=x_r_i, v=v, x_e=x_e, x=x, counter=counter)
            rows.append((x, v, x_c, stage.x_f, F, math.nan if F_meas is None else F_meas))
            logged.append(signals(law.state))
            x, v = advance(x, v, x_c, k_e_i)
    except NonFiniteError as exc:
        message = f"the loop diverged at t = {i * dt:.4f} s ({exc})"
        if i < 2:  # nothing to show
            raise SimulationDivergedError(message) from None
        partial = _recorded(i, t, rows, logged, stage, x_r, F_r, F_target, k_e, s_list)
        partial.meta.update(meta or {}, diverged=message, rk4_periods=axis.events, force_jump=jump)
        _probed(partial, probe, extras)
        raise SimulationDivergedError(message, partial) from None
    result = _recorded(n, t, rows, logged, stage, x_r, F_r, F_target, k_e, s_list)
    result.meta.update(rk4_periods=axis.events, force_jump=jump, **(meta or {}))
    _probed(result, probe, extras)
    return result


def _recorded(
    m: int,
    t: np.ndarray,
    rows: list[tuple[float, ...]],
    logged: list[Any],
    stage: ControlStage,
    x_r: np.ndarray,
    F_r: Any,
    F_target: Any,
    k_e: list[float],
    s: list[float],
) -> Result:
    """The run's columns over its first ``m`` samples (all of them, or those before it
    diverged)."""
    data = table(rows[:m], 6)
    columns = {"t": t[:m], "x": data[:, 0], "v": data[:, 1], "x_r": np.asarray(x_r, float)[:m]}
    columns.update(
        x_c=data[:, 2], x_f=data[:, 3], k_e=np.asarray(k_e[:m]), F=data[:, 4], F_meas=data[:, 5]
    )
    if F_r is not None:
        F_r = np.asarray(F_r, dtype=float)[:m]
    if F_target is not None and np.ndim(F_target):
        F_target = np.asarray(F_target, dtype=float)[:m]
    add_target_columns(columns, stage, logged[:m], F_r, F_target, m)
    result = Result(columns, run_info(stage))
    result.columns["s"] = np.asarray(s[:m])
    return result


def _probed(result: Result, probe: Any, extras: list[dict[str, Any]]) -> None:
    """A proximity run's own columns (its probe's record), or none: the tangent position
    ``s`` is kept only where a probe needs it."""
    if probe is None:
        del result.columns["s"]
        return
    m = len(result.t)
    for name in probe.columns:
        result.columns[name] = np.array([r[name] for r in extras[:m]], dtype=float)
