"""The force loop on a robot: the control stage of every simulated loop, at the robot's rate.

A robot (:class:`Robot`) gives, each control period, a :class:`Sample` (its own clock, the
tool pose, the measured wrench) and takes a Cartesian pose command. :func:`run_robot`
drives it through the phases of a force task along the scenario's normal
(:class:`compliant.robot.params.RobotParams`):

1. **tare**: at rest, the force along the normal is averaged into a bias;
2. **approach**: the reference moves along the normal at a bounded speed until the
   tared force exceeds the contact force; the pose reached is the contact point;
3. **force**: for the scenario's duration, :class:`compliant.control.ControlStage` (the
   compensator under its supervisor, mandatory here) turns each sample into the command
   ``x_c`` along the normal, measured from the contact point (positive into the
   surface, ``x_e = 0``): ``x_c = x_r + x_f`` starts at the contact pose, no jump;
4. **retract**: back off by the scenario's distance at a bounded speed, then hold.

Every other axis and the orientation hold the pose the robot started in. The watchdog:
a wrench bit-identical for ``stale_samples`` samples is stale (each such sample reaches
the supervisor as dropped, which faults after its ``max_dropped``); a gap between two
samples beyond ``max_gap``, or a lost connection, is a fault that ends the task holding
the last pose. Every exit, Ctrl-C included, ends by :meth:`Robot.stop` (hold the last
commanded pose and finish the motion) and returns what was recorded.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from ..control.stage import ControlStage
from ..sim.loop import run_info
from ..sim.result import Result
from ..sim.schedule import setpoint_at

__all__ = ["Robot", "RobotError", "Sample", "run_robot"]


@dataclass(frozen=True)
class Sample:
    """One state of the robot: ``t`` its clock (s), ``pose`` the tool pose in the base
    frame (4x4, m), ``wrench`` the external wrench the tool applies, base frame (N, N m)."""

    t: float
    pose: np.ndarray
    wrench: np.ndarray


class RobotError(RuntimeError):
    """The robot's interface failed (connection lost, motion aborted): its message says how."""


class Robot(Protocol):
    """What the loop needs of a robot. ``start`` begins a Cartesian pose motion and
    returns the first sample; ``read`` blocks until the next period's sample; ``command``
    sends this period's pose; ``stop`` holds the last commanded pose and ends the motion
    (it must be safe to call at any time, more than once)."""

    period: float  # the interface's control period (s)

    def start(self) -> Sample: ...

    def read(self) -> Sample: ...

    def command(self, pose: np.ndarray) -> None: ...

    def stop(self) -> None: ...


def run_robot(
    scenario: Any,
    robot: Robot,
    stage: ControlStage,
    observer: Callable[[dict[str, float]], None] | None = None,
) -> Result:
    """Run ``scenario``'s force task on ``robot`` with ``stage`` (its supervised law);
    ``observer``, if given, is handed each period's row as it is recorded (a live view).

    Returns the recorded run: columns ``t`` (s, the robot's clock from the start),
    ``phase`` (0 tare, 1 approach, 2 force, 3 retract), ``x`` and ``x_c`` (m along the
    normal from the start pose), ``x_r`` (the contact point), ``F`` (N along the normal,
    tared), ``F_target``, ``x_f``, the law's signals, ``period`` (s between samples, the
    robot's clock); ``meta`` holds the faults, the timing (the robot's clock and the wall
    clock) and how the run ended.
    """
    task = scenario.robot
    if stage.supervisor is None:
        raise ValueError("a robot runs supervised: the scenario's [supervisor] is mandatory")
    if not math.isclose(robot.period, stage.dt, rel_tol=1e-9):
        raise ValueError(f"dt = {stage.dt} s: the robot's control period is {robot.period} s")
    d = task.direction
    rows: list[tuple[float, ...]] = []
    logged: list[tuple[Any, ...]] = []
    faults: list[dict[str, Any]] = []
    ending = "completed"
    dt = stage.dt
    stage.reset()
    first = robot.start()
    origin = first.pose.copy()
    p0 = float(d @ origin[:3, 3])  # the start, along the normal
    bias, contact, x_cmd, retract_from = 0.0, math.nan, 0.0, 0.0  # x_cmd: from the start
    phase, phase_t, tared = 0, 0.0, 0
    last_wrench, same = first.wrench, 0
    sample, t0, previous_t = first, first.t, first.t
    sp = scenario.setpoint
    try:
        while True:
            t = sample.t - t0
            gap = sample.t - previous_t
            previous_t = sample.t
            if gap > task.max_gap:
                faults.append(_fault(t, "late", f"{gap * 1e3:.1f} ms between two samples"))
                ending = "fault"
                break
            x = float(d @ sample.pose[:3, 3]) - p0
            F_raw = float(d @ sample.wrench[:3])
            same = same + 1 if np.array_equal(sample.wrench, last_wrench) else 0
            last_wrench = sample.wrench
            stale = same >= task.stale_samples
            F = F_raw - bias
            F_target, x_f = 0.0, 0.0
            if phase == 0:  # tare
                tared += 1
                bias += (F_raw - bias) / tared
                if t + 0.5 * dt >= task.tare_time:
                    phase, phase_t = 1, t
            elif phase == 1:  # guarded approach
                x_cmd += task.approach_speed * dt
                if task.contact_force < F:
                    phase, phase_t, contact, x_cmd = 2, t, x_cmd, x_cmd
                elif x_cmd > task.approach_max:
                    faults.append(_fault(t, "no contact", f"none within {task.approach_max} m"))
                    ending = "fault"
                    break
            elif phase == 2:  # force control
                tau = t - phase_t
                F_r = 0.0 if sp is None else float(setpoint_at(tau, sp.F_r, sp.rise_time))
                F_target = F_r
                measured = None if stale else F
                x_c = stage.step(
                    measured, F_r=F_r, x_r=scenario.reference.x_r, v=0.0, x_e=0.0, x=x - contact
                )
                x_f = stage.x_f
                if "F_m" in stage.signal_names:
                    F_target = float(stage.state.F_m)
                x_cmd = contact + x_c
                if tau + 0.5 * dt >= scenario.duration:
                    phase, phase_t, retract_from = 3, t, x_cmd
            else:  # retract
                x_cmd -= task.retract_speed * dt
                if x_cmd <= retract_from - task.retract:
                    x_cmd = retract_from - task.retract
                    _record(
                        rows, logged, stage, t, phase, x, x_cmd, F, F_target, x_f, gap, observer
                    )
                    robot.command(_pose(origin, d, x_cmd))
                    break
            _record(rows, logged, stage, t, phase, x, x_cmd, F, F_target, x_f, gap, observer)
            robot.command(_pose(origin, d, x_cmd))
            sample = robot.read()
    except RobotError as exc:
        faults.append(_fault(sample.t - t0, "connection", str(exc)))
        ending = "fault"
    except KeyboardInterrupt:
        ending = "interrupted"
    finally:
        robot.stop()
    for f in stage.faults:
        faults.append(_fault(f.sample * dt, f.kind, f.detail))
    result = _result(rows, logged, stage, faults, ending, contact, bias, task.late_period)
    result.meta["units"] = scenario.units
    return result


def _pose(origin: np.ndarray, d: np.ndarray, x: float) -> np.ndarray:
    """The start pose moved by ``x`` along the normal ``d``."""
    pose = origin.copy()
    pose[:3, 3] = origin[:3, 3] + x * d
    return pose


def _fault(t: float, kind: str, detail: str) -> dict[str, Any]:
    return {"t": round(t, 6), "kind": kind, "detail": detail}


def _record(rows, logged, stage, t, phase, x, x_cmd, F, F_target, x_f, gap, observer) -> None:
    rows.append((t, phase, x, x_cmd, F, F_target, x_f, gap, time.perf_counter()))
    signals = stage.signals
    logged.append(tuple(float(v) for v in signals.values()))
    if observer is not None:
        row = dict(
            zip(("t", "phase", "x", "x_c", "F", "F_target", "x_f"), rows[-1][:7], strict=True)
        )
        observer({**row, **{k: float(v) for k, v in signals.items() if k not in row}})


def _result(rows, logged, stage, faults, ending, contact, bias, late_period) -> Result:
    names = ("t", "phase", "x", "x_c", "F", "F_target", "x_f", "period", "wall")
    data = np.array(rows, dtype=float).reshape(-1, len(names))
    columns = {name: data[:, i] for i, name in enumerate(names)}
    wall = np.diff(columns.pop("wall"))
    signals = np.array(logged, dtype=float).reshape(len(rows), -1)
    for i, name in enumerate(stage.signals):
        columns.setdefault(name, signals[:, i])
    columns["F_meas"] = columns["F"]
    columns["x_r"] = np.full(len(rows), math.nan if math.isnan(contact) else contact)
    periods = columns["period"][1:]
    late = periods > late_period
    timing = {
        "period_median_ms": float(np.median(periods) * 1e3) if len(periods) else math.nan,
        "period_p99_ms": float(np.percentile(periods, 99) * 1e3) if len(periods) else math.nan,
        "period_max_ms": float(np.max(periods) * 1e3) if len(periods) else math.nan,
        "deadline_misses": int(np.count_nonzero(late)),
        "periods": len(periods),
        "wall_period_median_ms": float(np.median(wall) * 1e3) if len(wall) else math.nan,
        "wall_period_p99_ms": float(np.percentile(wall, 99) * 1e3) if len(wall) else math.nan,
        "wall_period_max_ms": float(np.max(wall) * 1e3) if len(wall) else math.nan,
    }
    meta = {
        **run_info(stage),
        "faults": faults,
        "measured": True,  # F is the robot's measured, tared force: it has noise
        "timing": timing,
        "ending": ending,
        "contact_at_m": None if math.isnan(contact) else contact,
        "bias_N": bias,
        "wall_clock_s": time.time(),
    }
    return Result(columns, meta)
