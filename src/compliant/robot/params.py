"""What a robot scenario says about the robot: the task frame, the guarded approach, the
taring, the retraction and the watchdog (SI units, always).

No robot library is imported here: a robot scenario validates without one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._numeric import check_params

__all__ = [
    "AXES",
    "MODES",
    "NORMALS",
    "NULL_SPACES",
    "RobotParams",
    "ToolParams",
    "named_frame",
    "require_face",
]

#: What a redundant arm's elbow may do for the task (``robot.null_space``).
NULL_SPACES = ("posture", "min-impact", "force-margin")

#: The base-frame directions a scenario may name as the surface normal, pointing into it.
NORMALS = {
    "+x": (1.0, 0.0, 0.0),
    "-x": (-1.0, 0.0, 0.0),
    "+y": (0.0, 1.0, 0.0),
    "-y": (0.0, -1.0, 0.0),
    "+z": (0.0, 0.0, 1.0),
    "-z": (0.0, 0.0, -1.0),
}


#: The task frame's axes a ``robot.selection`` names, in order: along and about x, y, z.
AXES = ("x", "y", "z", "rx", "ry", "rz")
#: What each axis of the selection may do: the modes allowed on it (the first the default).
MODES = {
    "x": ("path", "hold"),
    "y": ("path", "hold"),
    "z": ("force",),
    "rx": ("hold", "force"),
    "ry": ("hold", "force"),
    "rz": ("hold",),
}
#: Why a mode is refused on an axis: what the contact gives there.
_WHY = {
    "x": "the tangent axes follow the path or hold (the surfaces give them only friction)",
    "y": "the tangent axes follow the path or hold (the surfaces give them only friction)",
    "z": "the normal is the force axis: the task presses along it",
    "rz": "no contact model gives a moment about the normal to control (the tool spins "
    "freely on a flat face): it holds",
}


def named_frame(normal: np.ndarray) -> np.ndarray:
    """The task frame of a base-frame ``normal`` (unit, into the surface): columns ``t1``,
    ``t2``, ``n``, right-handed, with ``t1`` the first base axis not along the normal made
    orthogonal to it (``"-z"``: ``t1 = +x``, ``t2 = -y``, a half turn about x)."""
    n = normal / np.linalg.norm(normal)
    axis = next(e for e in np.eye(3) if abs(e @ n) < 0.9)
    t1 = axis - (axis @ n) * n
    t1 /= np.linalg.norm(t1)
    return np.column_stack([t1, np.cross(n, t1), n])


@dataclass(frozen=True, slots=True)
class RobotParams:
    """The force task on a robot, in m, s and N.

    - ``normal``: the base-frame direction that points into the surface (``"-z"``: press
      down), and ``tilt`` (degrees): the task frame turned from that normal's
      (:func:`named_frame`) about the base x, y and z axes, in that order (extrinsic: a
      plane tilted 20 degrees about x is ``tilt = [20, 0, 0]``). The task frame's z is
      the normal the force loop runs along, its x and y the tangent plane a path
      (``[path]``) moves in; the tool's orientation holds the pose the robot started in.
    - ``tare_time`` (s): the wrench read at rest before moving is averaged into the
      sensor's bias (in the tool's frame, the load removed), which every later sample has
      removed as the tool turns (bias taring); a bias of more than ``tare_max`` (N) is
      refused: the sensor is under load (the tool touches something, or carries a load
      that is not identified).
    - ``payload``: a load file (``compliant robot identify-load``: the tool's mass and
      centre, :mod:`compliant.robot.payload`), whose weight is removed from every sample
      at the tool's orientation then; ``gravity`` (m/s^2, base frame: the robot's mount).
    - ``approach_speed`` (m/s), ``contact_force`` (N), ``approach_max`` (m): the guarded
      approach moves the reference along the normal at ``approach_speed`` until the
      tared force exceeds ``contact_force``, then hands over to the force compensator at
      the pose reached (its ``x_f`` starts at 0: no jump); no contact within
      ``approach_max`` is a fault.
    - ``retract`` (m), ``retract_speed`` (m/s): at the end, back off the surface by
      ``retract`` at ``retract_speed``, then hold.
    - ``selection``: what each axis of the task frame does (:data:`AXES`: along x, y, z
      and about them): ``"path"`` (the tangent axes follow a ``[path]``; without one
      they hold), ``"hold"`` (the start pose's), ``"force"`` (the normal: the
      ``[controller]`` holds the ``[setpoint]``; about the tangent axes: each its own
      ``[moment]`` compensator holding the moment ``M_r`` about it, so that a flat tool
      turns until it lies on the surface). A path that moves along a held axis is refused.
    - ``null_space``: what a redundant arm's elbow does for the task: ``"posture"`` (the
      one it stands at, kept), ``"min-impact"`` (on a Franka, before the task, swivelled
      with the tool held to the least effective mass along the normal, by the robot's own
      model: :mod:`compliant.robot.elbow`) or ``"force-margin"`` (the same, to the widest
      torque margin and transmission along the normal for the setpoint's force);
      ``start_joints`` (rad): the joint angles the robot must stand at when the task
      starts (the simulators start there; a robot further than 0.05 rad from them is
      refused before anything moves), or empty;
      ``armature`` (kg m^2 per joint, or empty: none): the motors' reflected inertia, which
      a robot's model may leave out (libfranka's does), added to it for the elbow's
      measure.
    - ``late_period`` (s): a control period longer than this is a deadline miss;
      ``max_gap`` (s): a gap between two samples longer than this is a fault;
      ``stale_samples``: this many samples in a row with a bit-identical wrench is a
      stale force stream (each such sample is a dropped one for the supervisor).
    """

    normal: str = "-z"
    tilt: tuple[float, float, float] = (0.0, 0.0, 0.0)
    tare_time: float = 0.2
    tare_max: float = 4.0
    payload: str = ""
    gravity: tuple[float, float, float] = (0.0, 0.0, -9.81)
    approach_speed: float = 0.01
    contact_force: float = 2.0
    approach_max: float = 0.1
    retract: float = 0.03
    retract_speed: float = 0.02
    selection: tuple[str, ...] = ("path", "path", "force", "hold", "hold", "hold")
    null_space: str = "posture"
    start_joints: tuple[float, ...] = ()
    armature: tuple[float, ...] = ()
    late_period: float = 0.002
    max_gap: float = 0.05
    stale_samples: int = 20

    def __post_init__(self) -> None:
        if self.normal not in NORMALS:
            raise ValueError(
                f"RobotParams.normal must be one of {', '.join(NORMALS)}, got {self.normal!r}"
            )
        tilt = self.tilt
        if len(tilt) != 3 or not all(isinstance(a, float) and abs(a) <= 360.0 for a in tilt):
            raise ValueError(
                f"RobotParams.tilt must be three angles in degrees (about x, y, z), got {tilt!r}"
            )
        selection = self.selection
        if len(selection) != len(AXES):
            raise ValueError(
                f"RobotParams.selection must name a mode for each of {', '.join(AXES)}, "
                f"got {len(selection)}: {list(selection)!r}"
            )
        for axis, mode in zip(AXES, selection, strict=True):
            if mode not in MODES[axis]:
                allowed = " or ".join(repr(m) for m in MODES[axis])
                why = f": {_WHY[axis]}" if axis in _WHY else ""
                raise ValueError(
                    f"RobotParams.selection: {axis} may be {allowed}, got {mode!r}{why}"
                )
        if self.null_space not in NULL_SPACES:
            raise ValueError(
                f"RobotParams.null_space must be {' or '.join(map(repr, NULL_SPACES))}, "
                f"got {self.null_space!r}"
            )
        joints = self.start_joints
        if not all(isinstance(a, float) and abs(a) <= 2.0 * math.pi for a in joints):
            raise ValueError(
                f"RobotParams.start_joints must be joint angles in radians (at most 2 pi), "
                f"got {joints!r}"
            )
        if not all(isinstance(a, float) and 0.0 <= a < math.inf for a in self.armature):
            raise ValueError(
                f"RobotParams.armature must be inertias >= 0 (kg m^2 per joint), "
                f"got {self.armature!r}"
            )
        g = self.gravity
        if not (len(g) == 3 and all(isinstance(v, float) and math.isfinite(v) for v in g)):
            raise ValueError(f"RobotParams.gravity must be three finite numbers (m/s^2), got {g!r}")
        check_params(
            self,
            positive=(
                "tare_max",
                "approach_speed",
                "contact_force",
                "approach_max",
                "retract_speed",
                "late_period",
                "max_gap",
            ),
            nonnegative=("tare_time", "retract"),
        )
        if not (isinstance(self.stale_samples, int) and self.stale_samples >= 1):
            raise ValueError(
                f"RobotParams.stale_samples must be an integer >= 1, got {self.stale_samples!r}"
            )

    @property
    def frame(self) -> np.ndarray:
        """The task frame in the base frame: columns ``t1``, ``t2`` (the tangent plane) and
        ``n`` (the unit normal, into the surface)."""
        from scipy.spatial.transform import Rotation

        turn = Rotation.from_euler("xyz", self.tilt, degrees=True).as_matrix()
        return turn @ named_frame(np.array(NORMALS[self.normal]))

    @property
    def moments(self) -> tuple[int, ...]:
        """The tangent axes (0: ``t1``, 1: ``t2``) whose moment is force-controlled."""
        return tuple(i for i, axis in enumerate(("rx", "ry")) if self.mode(axis) == "force")

    def mode(self, axis: str) -> str:
        """The selection's mode of ``axis`` (one of :data:`AXES`)."""
        return self.selection[AXES.index(axis)]

    @property
    def direction(self) -> np.ndarray:
        """The unit normal, into the surface, in the base frame: the task frame's z."""
        return self.frame[:, 2]


@dataclass(frozen=True, slots=True)
class ToolParams:
    """The robot simulators' tool (``[tool]``; a real robot's is what it is): a load of
    ``mass`` (kg) centred at ``com`` (m, the tool frame, from the tool centre point), read
    by the wrench sensor as a tool the controller was not told of; and its contact:
    ``radius`` (m) of a flat circular face across the tool's z at the tool centre point,
    whose tilt on the surface gives moments (:mod:`compliant.models.face`), or 0: a point
    (no moment)."""

    mass: float = 0.0
    com: tuple[float, float, float] = (0.0, 0.0, 0.0)
    radius: float = 0.0

    def __post_init__(self) -> None:
        check_params(self, nonnegative=("mass", "radius"))
        c = self.com
        if not (len(c) == 3 and all(isinstance(v, float) and math.isfinite(v) for v in c)):
            raise ValueError(f"ToolParams.com must be three finite numbers (m), got {c!r}")


def require_face(scenario: object) -> None:
    """Refuse to simulate moments that the simulator's tool cannot give: a scenario whose
    selection controls a moment about a tangent axis on a point tool (``[tool] radius``
    0, or no ``[tool]``) would steer on the wrist's noise."""
    robot, tool = getattr(scenario, "robot", None), getattr(scenario, "tool", None)
    if robot is not None and robot.moments and (tool is None or tool.radius <= 0.0):
        raise ValueError(
            "tool.radius: the simulators' tool is a point (no moment about the tangent "
            "axes), and robot.selection controls a moment: give the tool a flat face"
        )
