"""A path in the task frame's tangent plane, the motion along it and its feed-rate override.

Compliant motion (the paper's Section 6: the tool travels along the surface while the
force normal to it is controlled) on a robot: once the force has settled, the tool moves
along a path of waypoints in the tangent plane (the task frame's x and y, from the
contact point) while the force loop holds the normal force: straight segments, or arcs
(``turns``: the angle each segment turns through, as a DXF polyline's bulge), or a
raster (``raster``: passes joined by half circles, a polishing or inspection sweep).

- **Motion**: the path length done, ``s``, follows a jerk-limited profile from corner
  to corner (``profile = "jerk"``: ``ruckig``, one degree of freedom: speed,
  acceleration and jerk bounded, each corner reached at rest, recomputed every period),
  so that a robot's motion generator is never handed a step in velocity or acceleration,
  nor a corner at speed (the tool runs on through a waypoint where the path's direction
  is continuous, a line into a tangent arc); or the paper's cosine profile
  (``profile = "cosine"``, its Section 6 trajectory ``s0 + L (1 - cos(pi t / T)) / 2``
  on each run of length ``L`` between corners, at rest at each end, its peak speed
  ``speed``: ``T = pi L / (2 speed)``; its acceleration steps to ``speed^2 pi / (2 L)``
  at each end, its jerk unbounded there).
- **Start**: when the force has been within ``settle_band`` of its setpoint (a fraction
  of it) for ``settle_time`` seconds in a row, the setpoint's rise over.
- **Feed-rate override**: the speed limit (on the cosine profile: the rate its phase
  advances at) is ``speed`` times the feed, which falls
  linearly from 1 to ``min_feed`` as the force error grows from ``settle_band`` to
  ``slow_band`` of the setpoint: a transition onto a stiffer material is not taken at full
  speed; never below ``min_feed``, so the tool never stalls on the path.
- **End**: at the path's end the force is held for ``dwell`` seconds at rest (the force
  phase's verdict judges its end: settled there, not in a transition).
- **Stop**: on a fault the speed limit goes to 0: the path stops within the acceleration
  and jerk limits (:meth:`Motion.halt`).
- **Lateral deviation**: the measured tool's distance from the path in the tangent
  plane, ``d_lat``; beyond ``max_lateral`` it is a fault.
- **Arcs**: ``turns[i]`` (degrees, counterclockwise about the task z positive, 0 a
  straight segment, at most 359) bends segment ``i`` into the arc through its two
  waypoints that turns through that angle: radius ``R = c / (2 sin(|turn| / 2))`` for a
  chord ``c``, length ``R |turn|``. Its centripetal acceleration ``speed^2 / R`` must stay
  within ``accel``.
- **Raster**: ``raster = [length, pitch, passes]`` makes the waypoints: ``passes`` passes
  of ``length`` along x, each ``pitch`` further along y, joined by half circles of
  diameter ``pitch`` (the motion runs through them: no rest between passes).

Units: m, s (a robot scenario is SI).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._numeric import check_params

__all__ = ["Motion", "Path", "PathParams", "feed", "raster"]


@dataclass(frozen=True, slots=True)
class PathParams:
    """The path (module docstring): ``waypoints`` (m, task frame x and y from the contact
    point; the first is the contact point, ``[0, 0]``), ``speed`` (m/s), ``accel``
    (m/s^2), ``jerk`` (m/s^3); the start (``settle_band``, a fraction of the setpoint,
    for ``settle_time`` s); the override (``slow_band``, a fraction of the setpoint, and
    ``min_feed``, a fraction of ``speed``); ``max_lateral`` (m); ``dwell`` (s): the force
    held at the path's end before the retraction; ``profile``: ``"jerk"`` or ``"cosine"``;
    ``turns`` (degrees, one per segment, or none: straight) and ``raster`` (``[length,
    pitch, passes]``, instead of waypoints) (module docstring)."""

    waypoints: tuple[tuple[float, float], ...] = ()
    speed: float = 0.02
    accel: float = 0.1
    jerk: float = 2.0
    settle_band: float = 0.05
    settle_time: float = 0.3
    slow_band: float = 0.3
    min_feed: float = 0.2
    max_lateral: float = 0.002
    dwell: float = 1.0
    profile: str = "jerk"
    turns: tuple[float, ...] = ()
    raster: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        if self.raster:
            if self.waypoints or self.turns:
                raise ValueError("PathParams: give a raster or waypoints (and turns), not both")
            points, turns = raster(*_raster_args(self.raster))
            object.__setattr__(self, "waypoints", points)
            object.__setattr__(self, "turns", turns)
        if self.profile not in ("jerk", "cosine"):
            raise ValueError(f"PathParams.profile must be 'jerk' or 'cosine', got {self.profile!r}")
        check_params(
            self,
            positive=(
                *("speed", "accel", "jerk", "settle_band", "slow_band", "min_feed"),
                "max_lateral",
            ),
            nonnegative=("settle_time", "dwell"),
            allow_inf=("max_lateral",),
        )
        points = self.waypoints
        if len(points) < 2 or any(len(p) != 2 for p in points):
            raise ValueError(
                f"PathParams.waypoints must be two or more [x, y] points (m), got {points!r}"
            )
        if any(not all(math.isfinite(c) for c in p) for p in points):
            raise ValueError(f"PathParams.waypoints must be finite, got {points!r}")
        if tuple(points[0]) != (0.0, 0.0):
            raise ValueError(
                f"PathParams.waypoints must start at the contact point [0, 0], got {points[0]!r}"
            )
        lengths = np.linalg.norm(np.diff(np.array(points, dtype=float), axis=0), axis=1)
        if np.any(lengths == 0.0):
            raise ValueError(f"PathParams.waypoints: two in a row are the same point: {points!r}")
        if not self.settle_band < self.slow_band:
            raise ValueError(
                f"PathParams: settle_band ({self.settle_band}) must be below slow_band "
                f"({self.slow_band}): the feed falls between them"
            )
        if self.min_feed > 1.0:
            raise ValueError(f"PathParams.min_feed must be at most 1, got {self.min_feed!r}")
        turns = self.turns
        if turns and len(turns) != len(points) - 1:
            raise ValueError(
                f"PathParams.turns: one angle per segment ({len(points) - 1}), got {len(turns)}"
            )
        if any(not math.isfinite(t) or abs(t) >= 360.0 for t in turns):
            raise ValueError(f"PathParams.turns must be finite degrees within +-360, got {turns!r}")
        for i, R in enumerate(Path(points, turns).radius):
            if self.speed**2 / R > self.accel:
                raise ValueError(
                    f"PathParams: the arc of segment {i} (radius {R:.4g} m) asks "
                    f"speed^2 / R = {self.speed**2 / R:.3g} m/s^2 of centripetal acceleration, "
                    f"above accel ({self.accel}): a lower speed or a larger arc"
                )


#: The most passes a raster may have (each is two waypoints: a path a person can wait for).
MAX_PASSES = 1000


def _raster_args(values: tuple[float, ...]) -> tuple[float, float, int]:
    if len(values) != 3:
        raise ValueError(f"PathParams.raster must be [length, pitch, passes], got {values!r}")
    length, pitch, passes = values
    if not (math.isfinite(length) and length > 0 and math.isfinite(pitch) and pitch > 0):
        raise ValueError(f"PathParams.raster: length and pitch must be > 0 (m), got {values!r}")
    if passes != int(passes) or not 1 <= passes <= MAX_PASSES:
        raise ValueError(
            f"PathParams.raster: passes must be a whole number from 1 to {MAX_PASSES}, "
            f"got {passes!r}"
        )
    return float(length), float(pitch), int(passes)


def raster(
    length: float, pitch: float, passes: int
) -> tuple[tuple[tuple[float, float], ...], tuple[float, ...]]:
    """The waypoints and turns of a raster (module docstring): passes along +x and -x in
    turn, ``pitch`` apart along +y, joined by half circles (+180 degrees, then -180)."""
    points, turns = [(0.0, 0.0)], []
    for k in range(passes):
        y = k * pitch
        x_end = length if k % 2 == 0 else 0.0
        points.append((x_end, y))
        turns.append(0.0)
        if k < passes - 1:
            points.append((x_end, y + pitch))
            turns.append(180.0 if k % 2 == 0 else -180.0)
    return tuple(points), tuple(turns)


class Path:
    """Straight segments and arcs in the tangent plane: its ``length`` (m), the length done
    at each waypoint (``reached``) and at each corner where the tool rests (``stops``, the
    end included), each segment's ``radius`` (m, ``inf`` if straight), the point at a
    length done (:meth:`point`) and a point's distance from the path (:meth:`lateral`)."""

    def __init__(
        self, waypoints: tuple[tuple[float, float], ...], turns: tuple[float, ...] = ()
    ) -> None:
        self.points = np.array(waypoints, dtype=float)
        chords = np.diff(self.points, axis=0)
        c = np.linalg.norm(chords, axis=1)
        theta = np.radians(np.asarray(turns, dtype=float)) if turns else np.zeros(len(c))
        self._theta, self._chords, self._c = theta, chords, c
        half = np.abs(theta) / 2.0
        arc = theta != 0.0
        self._R = np.full(len(c), np.inf)
        self._R[arc] = c[arc] / (2.0 * np.sin(half[arc]))
        self._lengths = c.copy()
        self._lengths[arc] = self._R[arc] * np.abs(theta[arc])
        alpha = np.arctan2(chords[:, 1], chords[:, 0])  # the chord's direction
        normal = np.stack([-chords[:, 1], chords[:, 0]], axis=1) / c[:, None]  # its left
        mid = (self.points[:-1] + self.points[1:]) / 2.0
        offset = np.zeros(len(c))
        offset[arc] = np.sign(theta[arc]) * self._R[arc] * np.cos(half[arc])
        self._center = mid + offset[:, None] * normal
        start = self.points[:-1] - self._center
        self._phi0 = np.arctan2(start[:, 1], start[:, 0])
        self.reached = np.concatenate([[0.0], np.cumsum(self._lengths)])  # at each waypoint
        self.length = float(self.reached[-1])
        self.radius = self._R.tolist()  # per segment (inf: straight)
        heading_in, heading_out = alpha - theta / 2.0, alpha + theta / 2.0
        bend = np.angle(np.exp(1j * (heading_in[1:] - heading_out[:-1])))
        corners = np.flatnonzero(np.abs(bend) > 1e-9) + 1
        self.stops = [*self.reached[corners].tolist(), self.length]

    @classmethod
    def of(cls, p: PathParams) -> Path:
        """The path of a ``[path]`` section: its waypoints and turns."""
        return cls(p.waypoints, p.turns)

    def point(self, s: float) -> np.ndarray:
        """The point (m, task x and y) at path length ``s`` (clipped to the path)."""
        s = min(max(s, 0.0), self.length)
        i = min(int(np.searchsorted(self.reached, s, side="right")) - 1, len(self._lengths) - 1)
        done = s - self.reached[i]
        if self._theta[i] == 0.0:
            return self.points[i] + done / self._c[i] * self._chords[i]
        phi = self._phi0[i] + math.copysign(done / self._R[i], self._theta[i])
        return self._center[i] + self._R[i] * np.array([math.cos(phi), math.sin(phi)])

    def lateral(self, p: np.ndarray) -> float:
        """The distance (m) of ``p`` (task x and y) from the path."""
        straight = self._theta == 0.0
        best = math.inf
        if np.any(straight):
            a, d = self.points[:-1][straight], self._chords[straight]
            along = np.einsum("ij,ij->i", p - a, d) / self._c[straight] ** 2
            nearest = a + np.clip(along, 0.0, 1.0)[:, None] * d
            best = float(np.min(np.linalg.norm(p - nearest, axis=1)))
        for i in np.flatnonzero(~straight):
            r = p - self._center[i]
            swept = math.copysign(1.0, self._theta[i]) * (math.atan2(r[1], r[0]) - self._phi0[i])
            if swept % (2.0 * math.pi) <= abs(self._theta[i]):  # within the arc's angle
                best = min(best, abs(float(np.hypot(*r)) - self._R[i]))
            else:
                ends = self.points[i : i + 2]
                best = min(best, float(np.min(np.linalg.norm(ends - p, axis=1))))
        return best


def feed(error: float, F_r: float, p: PathParams) -> float:
    """The feed-rate override (module docstring): 1 for ``|error| <= settle_band F_r``,
    ``min_feed`` from ``slow_band F_r`` on, linear between."""
    share = (abs(error) / max(abs(F_r), 1e-12) - p.settle_band) / (p.slow_band - p.settle_band)
    return 1.0 - (1.0 - p.min_feed) * min(max(share, 0.0), 1.0)


class Motion:
    """The path length done, ``s``, on jerk-limited (or cosine) profiles from waypoint to
    waypoint, each reached at rest (a corner is never taken at speed), the speed limit set
    every period (:meth:`step`); ``done`` once it rests at the path's end. A halt brakes
    either within ``accel`` and ``jerk``."""

    def __init__(self, path: Path, p: PathParams, dt: float) -> None:
        from ruckig import InputParameter, OutputParameter, Ruckig

        self.p = p
        self._ends = [float(e) for e in path.stops]  # the corners ahead, and the end
        self._otg = Ruckig(1, dt)
        self._in, self._out = InputParameter(1), OutputParameter(1)
        i = self._in
        i.current_position, i.current_velocity, i.current_acceleration = [0.0], [0.0], [0.0]
        i.target_position, i.target_velocity, i.target_acceleration = [self._ends[0]], [0.0], [0.0]
        i.max_acceleration, i.max_jerk = [p.accel], [p.jerk]
        self.s, self.v, self.done = 0.0, 0.0, False
        self.halted = False
        self.dt = dt
        self._start, self._phase = 0.0, 0.0  # the cosine segment's start (m) and phase

    def _cosine(self, speed: float) -> float:
        """One period of the cosine profile (module docstring), its phase advanced at
        ``speed / p.speed`` of its rate."""
        end = self._ends[0]
        L = end - self._start
        rate = 2.0 * self.p.speed / (math.pi * L) * (speed / self.p.speed)  # dphase/dt, 1/s
        self._phase = min(self._phase + rate * self.dt, 1.0)
        theta = math.pi * self._phase
        self.s = self._start + 0.5 * L * (1.0 - math.cos(theta))
        self.v = 0.5 * L * math.pi * math.sin(theta) * rate
        i = self._in  # the state a halt brakes from
        i.current_position, i.current_velocity = [self.s], [self.v]
        i.current_acceleration = [0.5 * L * math.pi**2 * math.cos(theta) * rate**2]
        if self._phase >= 1.0:
            self.s, self.v = end, 0.0
            i.current_velocity, i.current_acceleration = [0.0], [0.0]
            self._ends.pop(0)
            self.done = not self._ends
            self._start, self._phase = end, 0.0
        return self.s

    def step(self, speed: float) -> float:
        """One period at the speed limit ``speed`` (m/s, > 0): the new ``s``."""
        from ruckig import Result

        if self.done:
            return self.s
        if self.p.profile == "cosine" and not self.halted:
            return self._cosine(speed)
        self._in.max_velocity = [speed]
        result = self._otg.update(self._in, self._out)
        if result not in (Result.Working, Result.Finished):
            raise RuntimeError(f"the path's profile failed: ruckig {result}")
        self._out.pass_to_input(self._in)
        self.s, self.v = float(self._out.new_position[0]), float(self._out.new_velocity[0])
        if result == Result.Finished:
            if not self.halted:  # at the waypoint, not within ruckig's tolerance of it
                self.s = self._ends[0]
                self._in.current_position = [self.s]
            self._ends.pop(0)
            self.done = self.halted or not self._ends
            if not self.done:  # on to the next waypoint, from rest
                self._in.target_position = [self._ends[0]]
        return self.s

    def halt(self) -> float:
        """One period of braking to rest where the path is (a fault: the path stops there)."""
        from ruckig import ControlInterface

        self.halted = True
        self._in.control_interface = ControlInterface.Velocity
        self._in.target_velocity = [0.0]
        return self.step(self.p.speed)
