"""The tool's load: its weight and the wrench sensor's bias, identified by least squares
from static poses, and removed from every sample as the tool turns.

A wrench sensor at the tool (a wrist F/T sensor, or a robot's estimate of the external
wrench) reads, with nothing touching the tool, the weight of what hangs beyond it and
its own bias. In the loop's convention (:class:`compliant.robot.loop.Sample`: the
wrench the tool applies, base frame, moments about the tool centre point), a load of
mass ``m`` (kg) with its centre at ``c`` (m, tool frame) and a bias ``b_f``, ``b_tau``
(N, N m, tool frame) read, the tool turned by ``R`` (tool to base) under the gravity
``g`` (m/s^2, base frame)::

    f   = -m g + R b_f                                  (P1)
    tau = (R c) x (-m g) + R b_tau                      (P2)

In the tool frame, with ``g_t = R' g``, both are linear in the unknowns::

    R' f   = [-g_t  I] (m, b_f)                         (P3)
    R' tau = [[g_t]x  I] (m c, b_tau)                   (P4)

so that readings at rest in poses whose ``g_t`` are not all alike give ``m`` and ``b_f``
(P3), and, with ``g_t`` along two directions or more, ``m c`` and ``b_tau`` (P4), each a
linear least-squares problem (:func:`fit`). :func:`identify_load` turns the tool through
such poses on a robot, at rest in each, and then checks the fit along a 90-degree turn.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path as FilePath
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from .._numeric import cross3

__all__ = ["Identification", "LoadMotion", "Payload", "fit", "identify_load", "skew"]

#: The largest condition number of (P3) or (P4) a fit is trusted with.
MAX_CONDITION = 1e3


def skew(v: np.ndarray) -> np.ndarray:
    """The cross-product matrix: ``skew(a) @ b == a x b``."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


@dataclass(frozen=True)
class Payload:
    """A tool's load and its sensor's bias (module docstring): ``mass`` (kg), ``com`` (m,
    tool frame, from the tool centre point), ``bias`` (N and N m, tool frame: ``b_f``,
    ``b_tau``), ``gravity`` (m/s^2, base frame)."""

    mass: float
    com: tuple[float, float, float]
    bias: tuple[float, float, float, float, float, float]
    gravity: tuple[float, float, float]

    def weight(self, R: np.ndarray) -> np.ndarray:
        """The load's wrench at orientation ``R`` (tool to base), base frame: (P1) and (P2)
        without the bias (the loop tares the bias itself)."""
        f = -self.mass * np.asarray(self.gravity)
        return np.concatenate([f, cross3(R @ np.asarray(self.com), f)])

    def reading(self, R: np.ndarray) -> np.ndarray:
        """What the sensor reads at rest at orientation ``R``, base frame: (P1), (P2)."""
        b = np.asarray(self.bias)
        return self.weight(R) + np.concatenate([R @ b[:3], R @ b[3:]])

    def save(self, path: FilePath, **extra: Any) -> None:
        """Write the load as JSON (with ``extra`` figures, for the reader)."""
        from ..report.outputs import write_json

        write_json(path, {**asdict(self), **extra})

    @classmethod
    def load(cls, path: str | FilePath) -> Payload:
        """The load a file written by :meth:`save` holds (a one-line error otherwise)."""
        where = f"robot.payload = {str(path)!r}"
        try:
            data = json.loads(FilePath(path).read_text())
            mass = float(data["mass"])
            vectors = {k: [float(v) for v in data[k]] for k in ("com", "bias", "gravity")}
        except OSError as exc:
            raise ValueError(f"{where}: {exc.strerror}") from None
        except (ValueError, KeyError, TypeError) as exc:
            raise ValueError(
                f"{where}: not a load file (compliant robot identify-load): {exc}"
            ) from None
        for name, size in {"com": 3, "bias": 6, "gravity": 3}.items():
            if len(vectors[name]) != size:
                raise ValueError(f"{where}: {name} must have {size} numbers")
        if not np.all(np.isfinite([mass, *vectors["com"], *vectors["bias"], *vectors["gravity"]])):
            raise ValueError(f"{where}: every number must be finite")
        if mass < 0.0:
            raise ValueError(f"{where}: mass {mass} kg is negative")
        return cls(mass, *(tuple(v) for v in vectors.values()))  # type: ignore[arg-type]


def fit(
    rotations: list[np.ndarray], wrenches: list[np.ndarray], gravity: np.ndarray
) -> tuple[Payload, dict[str, float]]:
    """The load and bias (P3), (P4) that best explain ``wrenches`` (each six numbers, base
    frame, at rest) at ``rotations`` (tool to base), and the fit's figures: the rms
    residual of force (N) and moment (N m), and the condition numbers. Poses that turn
    the tool too little to tell the load from the bias are refused (one line)."""
    g = np.asarray(gravity, dtype=float)
    A_f, A_tau, y_f, y_tau = [], [], [], []
    for R, w in zip(rotations, wrenches, strict=True):
        g_t = R.T @ g
        A_f.append(np.column_stack([-g_t, np.eye(3)]))
        A_tau.append(np.hstack([skew(g_t), np.eye(3)]))
        y_f.append(R.T @ w[:3])
        y_tau.append(R.T @ w[3:6])
    Af, Atau = np.vstack(A_f), np.vstack(A_tau)
    conditions = (float(np.linalg.cond(Af)), float(np.linalg.cond(Atau)))
    if not max(conditions) < MAX_CONDITION:
        raise ValueError(
            f"identify-load: the poses turn the tool too little to tell its load from the "
            f"sensor's bias (condition numbers {conditions[0]:.3g}, {conditions[1]:.3g})"
        )
    theta_f, *_ = np.linalg.lstsq(Af, np.hstack(y_f), rcond=None)
    theta_tau, *_ = np.linalg.lstsq(Atau, np.hstack(y_tau), rcond=None)
    mass = float(theta_f[0])
    com = theta_tau[:3] / mass if mass > 0.0 else np.zeros(3)
    payload = Payload(
        mass=mass,
        com=tuple(map(float, com)),  # type: ignore[arg-type]
        bias=tuple(map(float, (*theta_f[1:], *theta_tau[3:]))),  # type: ignore[arg-type]
        gravity=tuple(map(float, g)),  # type: ignore[arg-type]
    )
    r_f = Af @ theta_f - np.hstack(y_f)
    r_tau = Atau @ theta_tau - np.hstack(y_tau)
    figures = {
        "rms_force_N": float(np.sqrt(np.mean(r_f**2))),
        "rms_moment_Nm": float(np.sqrt(np.mean(r_tau**2))),
        "condition_force": conditions[0],
        "condition_moment": conditions[1],
    }
    return payload, figures


@dataclass(frozen=True, slots=True)
class LoadMotion:
    """How :func:`identify_load` turns the tool: ``angle`` (degrees) from the start
    orientation about the tool's +x, +y, -x and -y, each pose reached from the start and
    left back to it (a tour around the start would wind a wrist whose singular direction
    it encircles); ``speed`` (rad/s), the peak of each turn's cosine
    profile (the paper's, (1 - cos) / 2); ``settle`` (s) at rest before ``average`` (s)
    of readings are averaged; ``check`` (degrees), the turn about the tool's x on which
    the fit is then checked, at rest every sixth of it (the force read, the load
    removed)."""

    angle: float = 30.0
    speed: float = 0.5
    settle: float = 0.3
    average: float = 0.2
    check: float = 90.0

    def poses(self) -> list[Rotation]:
        """The turns from the start, in the tool frame: the start, then the four tilts."""
        a = math.radians(self.angle)
        axes = [(1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (-1.0, 0.0, 0.0), (0.0, -1.0, 0.0)]
        return [Rotation.identity(), *(Rotation.from_rotvec(a * np.array(u)) for u in axes)]


@dataclass(frozen=True)
class Identification:
    """What :func:`identify_load` found: the load, the fit's figures, the readings (one
    row per pose: the turn as a rotation vector, rad, tool frame, then the wrench, base
    frame) and the largest force (N) read at rest along the check's turn with the load
    removed (the fit's figures add the largest while turning, ``check_moving_max_N``:
    the load's inertia, which is not removed, and the robot's jerks)."""

    payload: Payload
    figures: dict[str, float]
    readings: list[list[float]]
    check_force_max: float


def identify_load(robot: Any, motion: LoadMotion, gravity: np.ndarray) -> Identification:
    """Turn the tool of ``robot`` (:class:`compliant.robot.loop.Robot`) through
    ``motion``'s poses about its start position, at rest in each, fit the load (:func:`fit`),
    then check it: turn by ``motion.check`` degrees about the tool's x in six steps, at
    rest after each, reading the force with the load and bias removed, and back. Every
    exit holds the last commanded pose (:meth:`Robot.stop`); a lost connection raises
    :class:`RobotError`."""
    dt = robot.period
    try:
        sample = robot.start()
        start = sample.pose.copy()
        R0 = Rotation.from_matrix(start[:3, :3])
        current = Rotation.identity()
        moving: list[Any] = []  # the samples of the check's turns

        def turn(to: Rotation) -> None:
            """From ``current`` to ``to`` on a cosine profile."""
            nonlocal current
            delta = (current.inv() * to).as_rotvec()
            duration = max(math.pi * float(np.linalg.norm(delta)) / (2.0 * motion.speed), dt)
            steps = math.ceil(duration / dt)
            for i in range(1, steps + 1):
                s = 0.5 * (1.0 - math.cos(math.pi * i / steps))
                _command(robot, start, R0 * current * Rotation.from_rotvec(s * delta))
                moving.append(robot.read())
            current = to

        def at_rest() -> tuple[np.ndarray, np.ndarray]:
            """The orientation and the wrench, averaged at rest after the settling."""
            held = []
            for _ in range(max(1, round(motion.settle / dt)) + max(1, round(motion.average / dt))):
                _command(robot, start, R0 * current)
                held.append(robot.read())
            held = held[-max(1, round(motion.average / dt)) :]
            R = _orthonormal(np.mean([s.pose[:3, :3] for s in held], axis=0))
            return R, np.mean([s.wrench[:6] for s in held], axis=0)

        rotations, wrenches, readings = [], [], []
        for to in motion.poses():
            turn(Rotation.identity())  # each pose from the start
            turn(to)
            R, wrench = at_rest()
            rotations.append(R)
            wrenches.append(wrench)
            readings.append([*map(float, to.as_rotvec()), *map(float, wrench)])
        turn(Rotation.identity())
        payload, figures = fit(rotations, wrenches, gravity)
        moving.clear()
        left = []
        for k in range(1, 7):
            turn(Rotation.from_rotvec([math.radians(motion.check) * k / 6, 0.0, 0.0]))
            R, wrench = at_rest()
            left.append(float(np.linalg.norm(wrench[:3] - payload.reading(R)[:3])))
        turn(Rotation.identity())
        figures["check_moving_max_N"] = max(
            float(np.linalg.norm(s.wrench[:3] - payload.reading(s.pose[:3, :3])[:3]))
            for s in moving
        )
    finally:
        robot.stop()
    return Identification(payload, figures, readings, max(left))


def _orthonormal(R: np.ndarray) -> np.ndarray:
    """The rotation nearest an average of rotation matrices."""
    u, _, vt = np.linalg.svd(R)
    return u @ vt


def _command(robot: Any, start: np.ndarray, rotation: Rotation) -> None:
    pose = start.copy()
    pose[:3, :3] = rotation.as_matrix()
    robot.command(pose)
