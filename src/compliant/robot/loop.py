"""The force loop on a robot: the control stage of every simulated loop, at the robot's rate.

A robot (:class:`Robot`) gives, each control period, a :class:`Sample` (its own clock, the
tool pose, the measured wrench) and takes a Cartesian pose command. :func:`run_robot`
drives it through the phases of a force task along the scenario's normal
(:class:`compliant.robot.params.RobotParams`):

1. **tare**: at rest, the force is averaged into the sensor's bias, in the tool's frame
   (so that it turns with the tool), a load named by ``robot.payload`` removed first
   (:mod:`compliant.robot.payload`: its weight is removed from every sample at the
   tool's orientation then); a bias beyond ``tare_max`` is a fault (under load);
2. **approach**: the reference moves along the normal at a bounded speed until the
   tared force exceeds the contact force; the pose reached is the contact point;
3. **force**: for the scenario's duration, :class:`compliant.control.ControlStage` (the
   compensator under its supervisor, mandatory here) turns each sample into the command
   ``x_c`` along the normal, measured from the contact point (positive into the
   surface, ``x_e = 0``): ``x_c = x_r + x_f`` starts at the contact pose, no jump. With a
   ``[path]``, once the force has settled the tool moves along it in the tangent plane
   (:mod:`compliant.robot.path`: jerk-limited, its feed cut while the force error is
   large, halted by a fault, a lateral deviation beyond ``max_lateral`` a fault that
   retracts); the phase ends at the path's end, or after the duration;
4. **retract**: back off along the normal by the scenario's distance at a bounded
   speed, then hold.

The normal and the tangent plane are the task frame's (``robot.normal`` and ``tilt``);
``robot.selection`` says what each of its axes does: the tangent axes follow the path
or hold, the rotations hold the pose the robot started in, or, about a tangent axis
made ``"force"``, turn under that axis's own supervised compensator (the scenario's
``[moment]``) so that the measured moment about it (N m, tared like the force, the load's
removed) holds ``M_r``: ``theta_c = theta_f`` (rad) from the start orientation, about the
task frame's axis, measured the same way (a flat tool on a surface it is not square to
turns until it lies on it; the force phase only, held from the approach and through the
retraction); the path then moves in the plane the tool found (the task frame's turned
by the least turn onto the tool's axis) and the force loop counts its penetration from
it. A fault on any axis ends the task as the normal's does. The watchdog:
a wrench bit-identical for ``stale_samples`` samples is stale (each such sample reaches
the supervisor as dropped, which faults after its ``max_dropped``); a gap between two
samples beyond ``max_gap``, or a lost connection, is a fault that ends the task holding
the last pose. Every exit, Ctrl-C included, ends by :meth:`Robot.stop` (hold the last
commanded pose and finish the motion) and returns what was recorded. The objects that
exist when the task starts are frozen out of the garbage collector's reach for its
length (``gc.freeze``): a full collection of a process that has imported MuJoCo and
scipy took some 50 ms, a period that a 1 kHz robot would have missed 50 times.
"""

from __future__ import annotations

import gc
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from .._numeric import cross3
from ..control.stage import ControlStage
from ..sim.loop import run_info
from ..sim.result import Result
from ..sim.schedule import setpoint_at
from .path import Motion, Path, PathParams, feed
from .payload import Payload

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
    robot's clock); on a path also ``s`` (m of path done), ``d_lat`` (m, the tool's
    distance from the path in the tangent plane), ``feed`` (the override) and ``F_n``
    (``F``, the normal force); on every run ``M_t1``, ``M_t2`` (N m: the measured moments
    about the tangent axes, tared) and ``theta_t1``, ``theta_t2`` (rad: the tool's turn
    about them from the start). ``meta`` holds the faults, the timing (the robot's clock
    and the wall clock), ``F_contact_peak`` (N, :func:`_contact_peak`), what the robot did
    before the task (its ``meta``, if it has one: a Franka's elbow), how the run ended
    (``ending``: ``completed``, ``fault``, ``interrupted``, or ``incomplete``: a path
    whose end the duration did not reach) and,
    on a path, ``path_done``, ``force_in_band``, ``F_n_peak`` and ``d_lat_max``
    (:meth:`_Walk.figures`).
    """
    task = scenario.robot
    if stage.supervisor is None:
        raise ValueError("a robot runs supervised: the scenario's [supervisor] is mandatory")
    if not math.isclose(robot.period, stage.dt, rel_tol=1e-9):
        raise ValueError(f"dt = {stage.dt} s: the robot's control period is {robot.period} s")
    payload = Payload.load(task.payload) if task.payload else None
    frame = task.frame
    d, tangents = frame[:, 2], frame[:, :2]
    walk = None if scenario.path is None else _Walk(scenario.path, stage.dt)
    turns = _Turns(scenario)
    rows: list[tuple[float, ...]] = []
    logged: list[tuple[Any, ...]] = []
    faults: list[dict[str, Any]] = []
    ending = "completed"
    dt = stage.dt
    stage.reset()
    gc.collect()
    gc.freeze()  # what exists now is never traversed again: no 50 ms pause in the loop
    try:
        first = robot.start()
    except BaseException:
        gc.unfreeze()
        raise
    origin = first.pose.copy()
    turns.begin(origin[:3, :3])
    p0 = float(d @ origin[:3, 3])  # the start, along the normal
    bias = np.zeros(6)  # the sensor's bias, tool frame (N, N m)
    contact, x_cmd, retract_from = math.nan, 0.0, 0.0  # x_cmd: from the start
    phase, phase_t, tared = 0, 0.0, 0
    last_wrench, same = first.wrench, 0
    sample, t0, previous_t = first, first.t, first.t
    sp = scenario.setpoint
    stepped: list[float] = []  # the run's time of each sample the stage took

    def record(t: float, x: float, F: float, F_target: float, x_f: float, gap: float) -> None:
        along = (
            (0.0, 0.0, 0.0) if walk is None else walk.row(turns.on_plane(position - origin[:3, 3]))
        )
        row = (t, phase, x, x_cmd, F, F_target, x_f, *along, *M, *theta, gap, time.perf_counter())
        _record(rows, logged, stage, row, observer)
        robot.command(_pose(origin, d, x_cmd, walk, turns))

    try:
        while True:
            t = sample.t - t0
            gap = sample.t - previous_t
            previous_t = sample.t
            if gap > task.max_gap:
                faults.append(_fault(t, "late", f"{gap * 1e3:.1f} ms between two samples"))
                ending = "fault"
                break
            position, R = sample.pose[:3, 3], sample.pose[:3, :3]
            x = float(d @ position) - p0
            wrench = sample.wrench if payload is None else sample.wrench - payload.weight(R)
            same = same + 1 if np.array_equal(sample.wrench, last_wrench) else 0
            last_wrench = sample.wrench
            stale = same >= task.stale_samples
            if phase == 0:
                tared += 1
                bias[:3] += (R.T @ wrench[:3] - bias[:3]) / tared
                bias[3:] += (R.T @ wrench[3:] - bias[3:]) / tared
            F = float(d @ (wrench[:3] - R @ bias[:3]))
            M = tangents.T @ (wrench[3:] - R @ bias[3:])
            theta = tangents.T @ turns.turned(R @ origin[:3, :3].T)
            F_target, x_f = 0.0, 0.0
            if phase == 0:  # tare
                if t + 0.5 * dt >= task.tare_time:
                    phase, phase_t = 1, t
                    load = float(np.linalg.norm(bias[:3]))
                    if load > task.tare_max:
                        faults.append(_fault(t, "tare", _under_load(load, task, payload)))
                        ending = "fault"
                        break
            elif phase == 1:  # guarded approach
                x_cmd += task.approach_speed * dt
                if task.contact_force < F:
                    phase, phase_t, contact, x_cmd = 2, t, x_cmd, x_cmd
                elif x_cmd > task.approach_max:
                    faults.append(_fault(t, "no contact", f"none within {task.approach_max} m"))
                    ending = "fault"
                    break
            elif phase == 2:  # force control, and the path once the force has settled
                tau = t - phase_t
                F_r = 0.0 if sp is None else float(setpoint_at(tau, sp.F_r, sp.rise_time))
                F_target = F_r
                measured = None if stale else F
                stepped.append(t)
                rise = 0.0 if walk is None else float(d @ turns.plane() @ walk.point())
                x_c = stage.step(
                    measured,
                    F_r=F_r,
                    x_r=scenario.reference.x_r,
                    v=0.0,
                    x_e=0.0,
                    x=x - contact - rise,
                )
                x_f = stage.x_f
                turns.step(None if stale else M, theta)
                if "F_m" in stage.signal_names:
                    F_target = float(stage.state.F_m)
                x_cmd = contact + x_c
                rising = sp is not None and tau < sp.rise_time
                end = tau + 0.5 * dt >= scenario.duration
                faulted = bool(stage.faults or turns.faults)
                if walk is not None:
                    waiting = rising or not turns.settled()  # the path waits for both
                    lateral = walk.advance(F - F_target, F_target, waiting, faulted)
                    if lateral:
                        faults.append(_fault(t, "lateral", lateral))
                        ending = "fault"
                    end = end or walk.finished(t) or bool(lateral)
                if turns.faults:  # a moment's fault ends the task: retract
                    end, ending = True, "fault"
                if end:
                    phase, phase_t, retract_from = 3, t, x_cmd
            else:  # retract
                x_cmd -= task.retract_speed * dt
                if x_cmd <= retract_from - task.retract:
                    x_cmd = retract_from - task.retract
                    record(t, x, F, F_target, x_f, gap)
                    break
            record(t, x, F, F_target, x_f, gap)
            sample = robot.read()
    except RobotError as exc:
        faults.append(_fault(sample.t - t0, "connection", str(exc)))
        ending = "fault"
    except KeyboardInterrupt:
        ending = "interrupted"
    finally:
        robot.stop()
        gc.unfreeze()
    for f in stage.faults:  # the supervisor counts the samples it took: the run's time
        faults.append(_fault(stepped[min(f.sample, len(stepped) - 1)], f.kind, f.detail))
    for axis, f in turns.faults:
        t_f = stepped[min(f.sample, len(stepped) - 1)]
        detail = f.detail.replace("|F|", "|M|")  # the supervisor's words are a force's
        faults.append(_fault(t_f, f.kind, f"about the task frame's {axis}: {detail}"))
    tare = float(d @ origin[:3, :3] @ bias[:3])  # along the normal, at the start
    result = _result(rows, logged, stage, faults, ending, contact, tare, task.late_period)
    if walk is None:  # a press: no path columns
        for name in ("s", "d_lat", "feed", "F_n"):
            del result.columns[name]
    result.meta["units"] = scenario.units
    result.meta["task_frame"] = frame.tolist()  # columns t1, t2, n in the base frame
    result.meta["F_contact_peak"] = _contact_peak(result.columns)
    result.meta.update(getattr(robot, "meta", {}))  # what the robot did before the task
    result.meta.update(turns.figures(result.columns))
    if walk is not None:
        result.meta.update(walk.figures(result.columns, scenario.setpoint))
        if stage.faults and ending == "completed":
            ending = result.meta["ending"] = "fault"  # the path was stopped: not done
        elif ending == "completed" and not walk.motion.done:
            result.meta["ending"] = "incomplete"  # the duration ran out before its end
    return result


def _contact_peak(c: dict[str, np.ndarray]) -> float | None:
    """The force's first peak after contact (N): its largest value from the force phase's
    start until it first falls below half of the largest so far (the force phase's
    largest if it never does), or None without a force phase."""
    F = c["F"][c["phase"] == 2]
    if not len(F):
        return None
    peak = np.maximum.accumulate(F)
    fallen = np.flatnonzero(0.5 * peak > F)
    return float(peak[fallen[0]] if len(fallen) else peak[-1])


class _Walk:
    """The path of a robot scenario, walked in the force phase (:mod:`compliant.robot.path`):
    the start once the force settles, the override, the halt on a fault, ``d_lat``."""

    def __init__(self, p: PathParams, dt: float) -> None:
        self.p, self.dt = p, dt
        self.path = Path.of(p)
        self.motion = Motion(self.path, p, dt)
        self.settled = 0.0  # s the force has been within the settle band
        self.moving = False
        self.feed = 0.0
        self.d_lat = 0.0
        self.done_at: float | None = None  # when the path's end was reached

    def advance(self, error: float, F_r: float, waiting: bool, faulted: bool) -> str:
        """One period of the path (``waiting``: not yet to start, the setpoint rising or
        the tool turning); a lateral fault's message, or ''."""
        p = self.p
        if faulted:  # a fault (before the motion or along it): the path brakes to rest, ends
            self.feed = 0.0
            self.motion.halt()
            return ""
        if not self.moving:
            inside = not waiting and abs(error) <= p.settle_band * abs(F_r) and F_r > 0
            self.settled = self.settled + self.dt if inside else 0.0
            self.moving = self.settled + 0.5 * self.dt >= p.settle_time
            return ""
        self.feed = feed(error, F_r, p)
        self.motion.step(p.speed * self.feed)
        if self.d_lat > p.max_lateral:
            self.motion.halt()
            limit = p.max_lateral * 1e3
            return f"{self.d_lat * 1e3:.3g} mm from the path (max_lateral {limit:.3g} mm)"
        return ""

    def finished(self, t: float) -> bool:
        """The path done and the force held there for its dwell (or halted by a fault)."""
        motion = self.motion
        if not motion.done:
            return False
        if self.done_at is None:
            self.done_at = t
        return motion.halted or t - self.done_at + 0.5 * self.dt >= self.p.dwell

    def row(self, tangential: np.ndarray) -> tuple[float, float, float]:
        """``s``, ``d_lat`` (from the tool's measured tangent position, m) and the feed."""
        self.d_lat = self.path.lateral(tangential) if self.moving else 0.0
        return self.motion.s, self.d_lat, self.feed

    def point(self) -> np.ndarray:
        return self.path.point(self.motion.s)

    def figures(self, c: dict[str, np.ndarray], sp: Any) -> dict[str, Any]:
        """``path_done`` (fraction), ``force_in_band`` (the fraction of the path's length
        done with ``|F_n - F_target|`` within 10% of the setpoint), ``F_n_peak`` (N, from
        the force phase on), ``d_lat_max`` (m) and ``dwell_from`` (s: when the path's end
        was reached, None if never)."""
        force = c["phase"] == 2
        pressed = c["phase"] >= 2  # the peak: the retraction's first samples too
        ds = np.diff(c["s"], prepend=0.0)
        band = 0.1 * (0.0 if sp is None else abs(sp.F_r))
        inside = np.abs(c["F"] - c["F_target"]) <= band
        return {
            "path_length_m": self.path.length,
            "path_done": round(float(c["s"][-1] / self.path.length), 9) if len(ds) else 0.0,
            "force_in_band": float(np.sum(ds[inside & force]) / self.path.length),
            "F_n_peak": float(np.max(c["F"][pressed], initial=0.0)),
            "dwell_from": self.done_at,
            "d_lat_max": float(np.max(c["d_lat"], initial=0.0)),
        }


class _Turns:
    """The rotations about the tangent axes that ``robot.selection`` force-controls (the
    module docstring): one supervised stage each, from the scenario's ``[moment]``."""

    def __init__(self, scenario: Any) -> None:
        from ..control.registry import COMPENSATORS
        from .ur import matrix_rotvec, rotvec_matrix  # (.ur imports this module)

        task, m = scenario.robot, scenario.moment
        self.turned = matrix_rotvec  # the rotation vector of a turn (rad)
        self._turn = rotvec_matrix  # and back
        self.tangents = task.frame[:, :2]
        self.normal = task.frame[:, 2]
        self.axis = self.normal  # the tool's axis at the start (base frame): begin()
        self._plane = (np.full(2, np.nan), self.tangents, task.frame)  # last turn, plane
        self.axes = task.moments  # 0: about t1, 1: about t2
        self.stages: list[ControlStage] = []
        if m is not None:
            law = COMPENSATORS[m.controller_type].compensator
            self.stages = [ControlStage(law(m.controller), m.supervisor) for _ in self.axes]
            for s in self.stages:
                s.reset()
        self.M_r = 0.0 if m is None else m.M_r
        omega_f = math.inf if m is None else m.omega_f
        self.blend = 1.0 - math.exp(-omega_f * scenario.dt)  # the low-pass's, a sample
        self.M_f = np.zeros(2)  # the filtered moments (N m)
        self.settle_band = math.inf if m is None else m.settle_band
        self.theta_c = np.zeros(2)  # rad about t1, t2 from the start orientation

    def begin(self, R0: np.ndarray) -> None:
        """The tool's orientation at the start (base frame): its z is the face's normal."""
        self.axis = R0[:, 2] if R0[:, 2] @ self.normal >= 0.0 else -R0[:, 2]

    def step(self, M: np.ndarray | None, theta: np.ndarray) -> None:
        """One sample of each moment's stage: ``M`` the measured moments about t1, t2
        (N m; None: no fresh reading), low-passed at ``omega_f``; ``theta`` the tool's turn
        about them (rad)."""
        if not self.stages:
            return
        if M is not None:
            self.M_f += self.blend * (M - self.M_f)
        for i, stage in zip(self.axes, self.stages, strict=True):
            measured = None if M is None else float(self.M_f[i])
            self.theta_c[i] = stage.step(
                measured, F_r=self.M_r, x_r=0.0, v=0.0, x_e=0.0, x=float(theta[i])
            )

    def settled(self) -> bool:
        """Whether the moments are within ``moment.settle_band`` of ``M_r`` (filtered; a
        path starts only then: the tool lies on the surface before it moves)."""
        if not self.stages:
            return True
        error = np.abs(self.M_f - self.M_r)[list(self.axes)]
        return bool(np.all(error <= self.settle_band))

    @property
    def faults(self) -> list[tuple[str, Any]]:
        """Each moment axis's supervisor faults, with its axis's name."""
        named = zip(self.axes, self.stages, strict=True)
        return [(("t1", "t2")[i], f) for i, s in named for f in s.faults]

    def rotation(self) -> np.ndarray | None:
        """The commanded turn from the start orientation (base frame), None if none."""
        if not self.stages:
            return None
        return self._turn(self.tangents @ self.theta_c)

    def plane(self) -> np.ndarray:
        """The tangent plane the path moves in (columns t1, t2, base frame): the task
        frame's turned by the least turn that takes its normal onto the tool's commanded
        axis (the surface its face found lies across it; the tool may start at any
        angle to the task frame: only where it points now counts)."""
        if not np.array_equal(self._plane[0], self.theta_c):
            turn = self.rotation()
            tangents = self.tangents
            if turn is not None:
                found = turn @ self.axis
                across = cross3(self.normal, found)
                sin = float(np.sqrt(across @ across))
                if sin > 0.0:
                    angle = math.atan2(sin, float(self.normal @ found))
                    tangents = self._turn(across * (angle / sin)) @ self.tangents
            basis = np.column_stack([tangents, self.normal])
            self._plane = (self.theta_c.copy(), tangents, basis)
        return self._plane[1]

    def on_plane(self, moved: np.ndarray) -> np.ndarray:
        """A displacement from the start (m, base frame) in the path's coordinates: along
        the tangents of :meth:`plane`, what the force loop moved along the normal not
        counted (the oblique projection; the task frame's own where nothing turned)."""
        self.plane()
        if not self.stages:
            return self.tangents.T @ moved
        return np.linalg.solve(self._plane[2], moved)[:2]

    def figures(self, c: dict[str, np.ndarray]) -> dict[str, Any]:
        """``M_t_peak`` (N m: the largest measured moment about the tangent plane in the
        force phase) and ``theta_t_final`` (rad: the tool's last turn about t1, t2), with
        moment control only."""
        if not self.stages:
            return {}
        force = c["phase"] == 2
        M = np.hypot(c["M_t1"], c["M_t2"])[force]
        return {
            "M_t_peak": float(np.max(M, initial=0.0)),
            "theta_t_final": [float(c["theta_t1"][-1]), float(c["theta_t2"][-1])],
        }


def _pose(
    origin: np.ndarray,
    d: np.ndarray,
    x: float,
    walk: _Walk | None,
    turns: _Turns,
) -> np.ndarray:
    """The start pose moved by ``x`` along the normal ``d`` and, on a path, to the path's
    point in the tangent plane (:meth:`_Turns.plane`), turned by the moments' command."""
    pose = origin.copy()
    pose[:3, 3] = origin[:3, 3] + x * d
    if walk is not None:
        pose[:3, 3] += turns.plane() @ walk.point()
    turn = turns.rotation()
    if turn is not None:
        pose[:3, :3] = turn @ origin[:3, :3]
    return pose


def _under_load(load: float, task: Any, payload: Payload | None) -> str:
    """Why taring refused a bias of ``load`` (N)."""
    known = "beyond its identified load" if payload is not None else "(robot.payload: none)"
    return (
        f"{load:.3g} N on the sensor at rest {known}, over tare_max {task.tare_max:g} N: "
        f"under load (the tool touches something, or its load is not identified: "
        f"compliant robot identify-load)"
    )


def _fault(t: float, kind: str, detail: str) -> dict[str, Any]:
    return {"t": round(t, 6), "kind": kind, "detail": detail}


#: The columns of a robot run the loop records itself (the law's signals follow).
COLUMNS = (
    *("t", "phase", "x", "x_c", "F", "F_target", "x_f", "s", "d_lat", "feed"),
    *("M_t1", "M_t2", "theta_t1", "theta_t2"),
)


def _record(rows, logged, stage, row, observer) -> None:
    rows.append(row)
    signals = stage.signals
    logged.append(tuple(float(v) for v in signals.values()))
    if observer is not None:
        named = dict(zip(COLUMNS, row[: len(COLUMNS)], strict=True))
        observer({**named, **{k: float(v) for k, v in signals.items() if k not in named}})


def _result(rows, logged, stage, faults, ending, contact, bias, late_period) -> Result:
    names = (*COLUMNS, "period", "wall")
    data = np.array(rows, dtype=float).reshape(-1, len(names))
    columns = {name: data[:, i] for i, name in enumerate(names)}
    wall = np.diff(columns.pop("wall"))
    signals = np.array(logged, dtype=float).reshape(len(rows), -1)
    for i, name in enumerate(stage.signals):
        columns.setdefault(name, signals[:, i])
    columns["F_meas"] = columns["F_n"] = columns["F"]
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
