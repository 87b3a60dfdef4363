"""The fixed-step loop where a compensator, the servo axis and its surface meet.

At each control sample ``t_k = k dt``: the surface gives the true force, the sensor the
measured one, the compensator ``x_f``, and the command ``x_c = x_r +/- x_f`` (admittance /
compliance) is held while the axis advances one period. Nothing else couples them.
"""

from __future__ import annotations

import math
from operator import attrgetter
from typing import Any

import numpy as np

from .._numeric import NonFiniteInputError
from ..control.base import Compensator
from ..control.supervisor import Supervisor
from ..models import ForceSensor, ServoAxis
from .result import Result

__all__ = ["SimulationDivergedError", "add_target_columns", "check_targets", "simulate"]


class SimulationDivergedError(RuntimeError):
    """The simulated loop produced a non-finite signal (an unstable loop, say)."""


_SIGNATURES = {
    ("F_r", "F"): 0,
    ("F_r", "F", "v"): 1,
    ("F",): 2,
    ("F", "x_r"): 3,
}


def check_targets(compensator: Compensator, F_r: Any, F_target: Any) -> None:
    """Refuse a run with no force to judge: admittance needs ``F_r``, compliance a target."""
    if compensator.mode == "admittance" and F_r is None:
        raise ValueError(f"{type(compensator).__name__} is an admittance compensator: give F_r")
    if (
        compensator.mode != "admittance"
        and F_target is None
        and "F_m" not in compensator.signal_names
    ):
        raise ValueError(f"{type(compensator).__name__} has no target force: give F_target")


def add_target_columns(
    columns: dict[str, np.ndarray],
    compensator: Compensator,
    logged: list[Any],
    F_r: Any,
    F_target: Any,
    n: int,
) -> None:
    """Add ``F_r``/``F_target`` and the compensator's logged signals to a run's ``columns``
    (a signal never replaces a column the loop recorded, such as a supervised ``x_f``)."""
    sig = np.array(logged, dtype=float).reshape(n, -1)
    named = dict(zip(compensator.signal_names, sig.T, strict=True))
    if compensator.mode == "admittance":
        columns["F_r"] = columns["F_target"] = np.asarray(F_r, dtype=float)
    elif "F_m" in named:
        columns["F_target"] = named["F_m"]
    else:
        columns["F_target"] = np.broadcast_to(np.asarray(F_target, dtype=float), (n,))
    for name, values in named.items():
        columns.setdefault(name, values)


def fault_records(compensator: Compensator, dt: float) -> list[dict[str, Any]]:
    """The faults a supervised compensator raised, for a run's summary (none unsupervised)."""
    if not isinstance(compensator, Supervisor):
        return []
    return [
        {"sample": f.sample, "t": f.sample * dt, "kind": f.kind, "detail": f.detail}
        for f in compensator.faults
    ]


def simulate(
    compensator: Compensator,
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
) -> Result:
    """Run the loop over the samples of ``x_r`` (one per control period ``axis.dt``).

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
      a :class:`compliant.control.Supervisor` is also given the sample counter.

    The compensator's ``dt`` must equal the axis period. Returns a :class:`Result` with
    columns ``t, x, v, x_r, x_c, x_f, k_e, F, F_meas, F_target`` and the compensator's
    signals.
    """
    dt = axis.dt
    if not np.isclose(compensator.params.dt, dt, rtol=1e-12, atol=0.0):
        raise ValueError(
            f"compensator dt {compensator.params.dt} differs from the loop period {dt}"
        )
    signature = _SIGNATURES.get(compensator.inputs)
    if signature is None:
        raise TypeError(
            f"{type(compensator).__name__} takes unsupported inputs {compensator.inputs}"
        )
    check_targets(compensator, F_r, F_target)
    admittance = compensator.mode == "admittance"
    n = len(x_r)
    t = np.arange(n) * dt
    surface = axis.surface
    x_e = surface.params.x_e
    k_e = np.broadcast_to(surface.stiffness(t, s), (n,)).tolist()
    x_r_list = np.asarray(x_r, dtype=float).tolist()
    F_r_list = np.asarray(F_r, dtype=float).tolist() if F_r is not None else [0.0] * n
    sign = 1.0 if admittance else -1.0
    step, force, measure, advance = compensator.step, surface.force, sensor.measure, axis.advance
    signals = attrgetter(*compensator.signal_names)
    compensator.reset()
    sensor.reset()
    s_list = np.broadcast_to(np.asarray(s, dtype=float), (n,)).tolist()
    extras: list[dict[str, Any]] = []
    if probe is not None:
        probe.reset()
    if faults is not None:
        faults.reset()
    supervised = isinstance(compensator, Supervisor)
    counter: int | None = None
    axis.events = 0
    surface.reset()
    x, v = (x_e if x0 is None else float(x0)), 0.0
    rows: list[tuple[float, ...]] = []
    logged: list[Any] = []
    k = 0
    try:
        for k in range(n):
            kek, xr = k_e[k], x_r_list[k]
            if k and kek != k_e[k - 1]:
                surface.change(x, k_e[k - 1], kek)
            if probe is None:
                F = force(x, v, kek)
                Fm = measure(F)
            else:
                F, record = probe.sense(k * dt, (s_list[k], x, 0.0))
                Fm = F
                extras.append(record)
            if faults is not None:
                Fm, counter = faults.apply(k, Fm)
            if supervised:
                args = ((F_r_list[k], Fm), (F_r_list[k], Fm, v), (Fm,), (Fm, xr - x_e))[signature]
                x_f = step(*args, counter=counter)
            elif signature == 0:
                x_f = step(F_r_list[k], Fm)
            elif signature == 1:
                x_f = step(F_r_list[k], Fm, v)
            elif signature == 2:
                x_f = step(Fm)
            else:
                x_f = step(Fm, xr - x_e)
            x_c = xr + sign * x_f
            rows.append((x, v, x_c, x_f, F, math.nan if Fm is None else Fm))
            logged.append(signals(compensator.state))
            x, v = advance(x, v, x_c, kek)
    except NonFiniteInputError as exc:
        raise SimulationDivergedError(f"the loop diverged at t = {k * dt:.4f} s ({exc})") from None
    data = np.array(rows).reshape(n, 6)
    columns = {"t": t, "x": data[:, 0], "v": data[:, 1], "x_r": np.asarray(x_r, dtype=float)}
    columns.update(
        x_c=data[:, 2], x_f=data[:, 3], k_e=np.asarray(k_e), F=data[:, 4], F_meas=data[:, 5]
    )
    add_target_columns(columns, compensator, logged, F_r, F_target, n)
    if probe is not None:
        columns["s"] = np.asarray(s_list)
        for name in probe.columns:
            columns[name] = np.array([r[name] for r in extras], dtype=float)
    info = {"controller": type(compensator).__name__, "mode": compensator.mode, "dt": dt}
    info["rk4_periods"] = axis.events
    info["faults"] = fault_records(compensator, dt)
    return Result(columns, {**info, **(meta or {})})
