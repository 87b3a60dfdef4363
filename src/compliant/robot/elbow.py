"""A Franka's elbow put to work for the force loop: before the task, the swivel to the least
effective mass along the normal (``robot.null_space = "min-impact"``) or to the widest
force margin (``"force-margin"``), planned on the robot's own model and moved by joint
position control with the tool held.

The tool's first-contact force peak grows with the arm's effective mass along the normal
(:mod:`compliant.arm.redundancy`, (R1) and (R3): ``u sqrt(k_e m_n)`` on a surface stiffer
than the servo)::

    m_n(q) = (n' J_v(q) M(q)^-1 J_v(q)' n)^-1                                        (R1)

with ``M`` and the end effector's zero Jacobian ``J`` from libfranka's ``Model`` at the
joint angles ``q`` (:func:`franka_model`: all a real Franka offers, its rigid bodies
without the motors' inertia, which ``robot.armature`` adds). The force margin is (R2)'s
term of :func:`compliant.arm.redundancy.force_margin`, with the torques that hold the arm
against gravity and press the setpoint's force along the normal, over the joints' torque
limits (:func:`measure`). pylibfranka's ``CartesianPose`` carries no elbow (libfranka's
C++ command has one), so the elbow cannot ride on the force loop's commands; it is set
before them, and the Cartesian control started after keeps it.

**The plan** (:func:`plan`) follows the swivel, the null space of the 6 x 7 Jacobian (its
last right singular vector ``v``, signed to continue the last step), downhill on the
measure's logarithm (its slope along ``v`` by central differences), in steps of ``STEP`` rad of
joint-space arc length by the classical Runge-Kutta rule on the unit field ``v``: the
tool's pose is held to that rule's error, fourth order in the step (no forward
kinematics needed, which pylibfranka does not expose). It ends at the least measure it
passed (the slope's sign change, within a step), or where a step would take a joint
within ``LIMIT_MARGIN`` of its limit (libfranka's, of the FR3 and the Panda both), near a
singularity (no swivel defined), or after ``MAX_SWIVEL`` rad (of arc length, which is
more than the swivel's angle).

**The motion** (:class:`Swivel`): along the planned path at a jerk-limited pace (ruckig,
rest to rest, within ``SPEED``, ``ACCEL`` and ``JERK`` of arc length: every joint within
them too, since no joint moves more than the path's length); stopped early (Ctrl-C), it
brakes to rest along the path within the same limits.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from ..arm.redundancy import force_margin, room

__all__ = [
    "JOINTS",
    "LOWER",
    "UPPER",
    "Swivel",
    "effective_mass",
    "franka_model",
    "measure",
    "plan",
    "require_joints",
]

#: A Franka's joints.
JOINTS = 7

#: Joint limits (rad) inside both the FR3's and the Panda's (libfranka's documentation).
LOWER = np.array([-2.7437, -1.7628, -2.8973, -3.0421, -2.8065, 0.5445, -2.8973])
UPPER = np.array([2.7437, 1.7628, 2.8973, -0.1518, 2.8065, 3.7525, 2.8973])
#: The joints' torque limits (N m), the FR3's and the Panda's.
TAU_MAX = np.array([87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0])
#: ``lambda`` (rad) of the force margin's damped transmission, the arm model's IK's.
DAMPING = 1e-3
#: The plan's step along the swivel (rad of joint-space arc length).
STEP = 0.01
#: The longest swivel planned (rad).
MAX_SWIVEL = 3.0
#: Below this ratio of the Jacobian's least to largest singular value, no swivel is defined.
SINGULAR = 1e-3
#: The central difference's step along the swivel (rad).
DIFF = 1e-4
#: The motion's limits along the path: rad/s, rad/s^2, rad/s^3.
SPEED, ACCEL, JERK = 0.4, 1.0, 5.0

Model = Callable[[np.ndarray], np.ndarray]
Cost = Callable[[np.ndarray], float]


def require_joints(task: Any) -> None:
    """Refuse a robot scenario (``RobotParams``) whose ``start_joints`` or ``armature``
    name other than a Franka's :data:`JOINTS` joints (empty: none given)."""
    for name in ("start_joints", "armature"):
        given = getattr(task, name)
        if given and len(given) != JOINTS:
            raise ValueError(
                f"robot.{name}: a Franka has {JOINTS} joints, and {len(given)} are given"
            )


def effective_mass(M: np.ndarray, J: np.ndarray, normal: np.ndarray) -> float:
    """(R1): the effective mass (kg) along the unit ``normal`` of the joint inertia ``M``
    (7 x 7) seen through the Jacobian ``J`` (6 x 7, translation first); infinite where
    the tip cannot move along the normal (a singularity along it)."""
    Jn = normal @ J[:3]
    mobility = float(Jn @ np.linalg.solve(M, Jn))
    return 1.0 / mobility if mobility > 0.0 else math.inf


def franka_model(model: Any, state: Any, armature: np.ndarray) -> tuple[Model, Model, Model]:
    """The mass matrix, the end effector's zero Jacobian and the gravity torques of
    libfranka's ``model`` at any joint angles ``q``: each evaluated at ``state`` (a
    ``RobotState``, its load and frames) with its ``q`` replaced (libfranka's arrays are
    column-major); the motors' reflected inertia ``armature`` (kg m^2 per joint) added to
    the mass matrix's diagonal."""

    def at(q: np.ndarray) -> Any:
        state.q = q.tolist()
        return state

    def mass(q: np.ndarray) -> np.ndarray:
        return np.array(model.mass(at(q))).reshape(7, 7).T + np.diag(armature)

    def jacobian(q: np.ndarray) -> np.ndarray:
        return np.array(model.zero_jacobian(at(q))).reshape(7, 6).T

    def gravity(q: np.ndarray) -> np.ndarray:
        return np.array(model.gravity(at(q)))

    return mass, jacobian, gravity


def measure(
    name: str,
    mass: Model,
    jacobian: Model,
    gravity: Model,
    normal: np.ndarray,
    force: float,
    torque_limit: np.ndarray = TAU_MAX,
) -> Cost:
    """The logarithm of the null-space choice ``name``'s measure at ``q`` (infinite where the
    tip cannot move along ``normal``): ``"min-impact"``, (R1)'s ``ln m_n``;
    ``"force-margin"``, (R2)'s force-margin term, the joints holding gravity and pressing
    ``force`` (N) along the normal, as fractions of ``torque_limit``."""
    normal6 = np.concatenate([normal, np.zeros(3)])

    def min_impact(q: np.ndarray) -> float:
        return math.log(effective_mass(mass(q), jacobian(q), normal))

    def margin(q: np.ndarray) -> float:
        J = jacobian(q)
        ratio = (gravity(q) + force * (normal @ J[:3])) / torque_limit
        return force_margin(ratio, J, normal6, DAMPING**2)

    return {"min-impact": min_impact, "force-margin": margin}[name]


def plan(
    cost: Cost,
    jacobian: Model,
    q0: np.ndarray,
    lower: np.ndarray = LOWER,
    upper: np.ndarray = UPPER,
    longest: float = MAX_SWIVEL,
) -> tuple[np.ndarray, np.ndarray]:
    """The swivel from ``q0`` downhill on ``cost`` (a measure's logarithm: :func:`measure`)
    to its least (module docstring), the joints kept ``LIMIT_MARGIN`` inside ``lower`` and
    ``upper`` (rad), at most ``longest`` rad of arc length: the joint angles along it (k x 7,
    ``q0`` first) and the cost at each."""

    def field(q: np.ndarray, along: np.ndarray | None) -> np.ndarray | None:
        """The unit null vector at ``q`` signed like ``along`` (None near a singularity)."""
        _, sigma, vt = np.linalg.svd(jacobian(q))
        if sigma[-1] < SINGULAR * sigma[0]:
            return None
        v = vt[-1]
        return v if along is None or v @ along >= 0.0 else -v

    q = np.asarray(q0, dtype=float)
    path, costs = [q], [cost(q)]
    v = field(q, None)
    if v is None or not math.isfinite(costs[0]):
        return np.array(path), np.array(costs)
    slope = (cost(q + DIFF * v) - cost(q - DIFF * v)) / (2.0 * DIFF)
    v = -v if slope > 0.0 else v  # downhill
    while len(path) * STEP <= longest:
        k1 = v
        k2 = field(q + 0.5 * STEP * k1, k1)
        k3 = None if k2 is None else field(q + 0.5 * STEP * k2, k2)
        k4 = None if k3 is None else field(q + STEP * k3, k3)
        if k2 is None or k3 is None or k4 is None:
            break
        step = STEP * (k1 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0
        if room(q, step, lower, upper) < 1.0:
            break
        q = q + step
        h = cost(q)
        if h >= costs[-1]:  # past the least
            break
        path.append(q)
        costs.append(h)
        ahead = field(q, k4)
        if ahead is None:
            break
        v = ahead
    return np.array(path), np.array(costs)


class Swivel:
    """A planned swivel (:func:`plan`'s joint angles) in time: :meth:`at` gives the joint
    angles at ``t`` s from its start, on a jerk-limited profile of its arc length;
    :meth:`brake` turns it into a stop along the path from where it is."""

    def __init__(self, path: np.ndarray) -> None:
        self.path = path
        self.s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])
        self._profile(0.0, 0.0, 0.0, float(self.s[-1]))

    def _profile(self, s: float, v: float, a: float, to: float | None) -> None:
        """The profile from ``s``, ``v``, ``a`` to rest at ``to`` (None: wherever a stop at
        the limits ends)."""
        from ruckig import ControlInterface, InputParameter, Result, Ruckig, Trajectory

        i = InputParameter(1)
        i.current_position, i.current_velocity, i.current_acceleration = [s], [v], [a]
        if to is None:
            i.control_interface = ControlInterface.Velocity
        else:
            i.target_position = [to]
        i.target_velocity, i.target_acceleration = [0.0], [0.0]
        i.max_velocity, i.max_acceleration, i.max_jerk = [SPEED], [ACCEL], [JERK]
        self._trajectory = Trajectory(1)
        if Ruckig(1).calculate(i, self._trajectory) not in (Result.Working, Result.Finished):
            raise RuntimeError("the elbow's profile failed")  # within its limits: never
        self.duration = float(self._trajectory.duration)

    def at(self, t: float) -> np.ndarray:
        """The joint angles (rad) ``t`` s into the swivel (its end from ``duration`` on)."""
        s = self._trajectory.at_time(min(max(t, 0.0), self.duration))[0][0]
        s = min(max(s, 0.0), float(self.s[-1]))
        return np.array([np.interp(s, self.s, column) for column in self.path.T])

    def brake(self, t: float) -> None:
        """Brake to rest along the path from ``t`` s into the swivel, within its limits
        (a stop past the path's end holds its end): :meth:`at` and ``duration`` then count
        from ``t``."""
        s, v, a = (float(x[0]) for x in self._trajectory.at_time(min(max(t, 0.0), self.duration)))
        self._profile(s, v, a, None)
