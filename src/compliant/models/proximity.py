"""Proximity sensing and world-model fictitious forces: virtual forces (Section 3).

- :class:`ProximitySensor`: the infra-red triangulation sensor of Fig. 3 and (6),
  ``F_s = F_0 + k_s (d_0 - d_s)`` in its linear range 180-520 mm (4-20 mA, or 1-5 V across
  250 ohm), saturated outside it, where the reading says it is blind.
- :class:`VirtualSurface`: a fictitious surface ``margin`` in front of an object of the
  world model (plane, sphere, box or capsule, static or moving), with the fictitious
  spring (7): ``F_w = k_w (margin - clearance)`` while ``clearance < margin``, else 0.
- Probes (:class:`ProfileProbe`, :class:`WorldModelProbe`) turn the end-effector's
  position into the virtual force ``F_v`` that an admittance compensator acts on, with
  the quantities worth recording.

Positions are in the paper's inches (the task frame: ``x`` tangent, ``y`` normal, ``z``
up); the sensor's own figures are in mm, mA and V.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._numeric import check_params

__all__ = [
    "MM_PER_IN",
    "ProfileParams",
    "ProfileProbe",
    "ProximityReading",
    "ProximitySensor",
    "ProximitySensorParams",
    "VirtualSurface",
    "VirtualSurfaceParams",
    "WorldModelProbe",
]

MM_PER_IN = 25.4


@dataclass(frozen=True, slots=True)
class ProximitySensorParams:
    """The sensor's characteristic (6): ``F_far`` at ``d_far``, ``F_near`` at ``d_near``.

    Defaults are Fig. 3's: 4 mA at 520 mm to 20 mA at 180 mm, a 250 ohm load for 1-5 V;
    ``noise_std`` (mA) of seeded white noise on the current.
    """

    d_near: float = 180.0
    d_far: float = 520.0
    F_near: float = 20.0
    F_far: float = 4.0
    resistor: float = 250.0
    noise_std: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        check_params(self, positive=("d_near", "resistor"), nonnegative=("noise_std",))
        if not self.d_near < self.d_far:
            raise ValueError(
                f"ProximitySensorParams needs d_near < d_far, got {self.d_near}, {self.d_far}"
            )
        if not self.F_far < self.F_near:
            raise ValueError(
                f"ProximitySensorParams needs F_far < F_near, got {self.F_far}, {self.F_near}"
            )

    @property
    def k_s(self) -> float:
        """Slope of (6), mA/mm: ``(20 - 4)/(520 - 180) = 0.047``."""
        return (self.F_near - self.F_far) / (self.d_far - self.d_near)

    def current(self, d: float) -> float:
        """The linear characteristic (6) at distance ``d`` (mm), not saturated."""
        return self.F_far + self.k_s * (self.d_far - d)


@dataclass(frozen=True, slots=True)
class ProximityReading:
    """One reading: ``current`` (mA), ``voltage`` (V); ``distance`` (mm) only in range."""

    current: float
    voltage: float
    in_range: bool
    distance: float | None


class ProximitySensor:
    """The proximity sensor: distance in, a saturated (and possibly noisy) current out.

    >>> s = ProximitySensor(ProximitySensorParams())
    >>> r = s.read(350.0)
    >>> round(r.current, 3), round(r.voltage, 3), r.in_range, round(r.distance, 3)
    (12.0, 3.0, True, 350.0)
    >>> s.read(600.0).in_range, s.read(600.0).current, s.read(600.0).distance
    (False, 4.0, None)
    """

    def __init__(self, params: ProximitySensorParams) -> None:
        self.params = params
        self.reset()

    def reset(self) -> None:
        """Restart the noise sequence from the seed."""
        self._rng = np.random.default_rng(self.params.seed)

    def read(self, d: float) -> ProximityReading:
        """The reading at true distance ``d`` (mm). Outside the range the current saturates
        and the reading is flagged: the sensor does not extrapolate."""
        p = self.params
        in_range = p.d_near <= d <= p.d_far
        current = min(max(p.current(d), p.F_far), p.F_near)
        if p.noise_std and in_range:
            current = min(
                max(current + p.noise_std * float(self._rng.standard_normal()), p.F_far), p.F_near
            )
        return ProximityReading(
            current,
            current * 1e-3 * p.resistor,
            in_range,
            self.distance_of(current) if in_range else None,
        )

    def distance_of(self, current: float) -> float:
        """The inverse of (6): the distance (mm) a current in the linear range means."""
        p = self.params
        if not p.F_far <= current <= p.F_near:
            raise ValueError(
                f"a current of {current} mA is outside the linear range {p.F_far}-{p.F_near}"
            )
        return p.d_far - (current - p.F_far) / p.k_s


@dataclass(frozen=True, slots=True)
class ProfileParams:
    """A surface to follow: ``y = y0 + slope x + amplitude sin(2 pi x / wavelength)`` (in).

    A proximity sensor on the end-effector looks along ``+y`` at it.
    """

    y0: float = 0.0
    slope: float = 0.0
    amplitude: float = 0.0
    wavelength: float = 10.0

    def __post_init__(self) -> None:
        check_params(self, positive=("wavelength",), nonnegative=("amplitude",))

    def height(self, x: float) -> float:
        return (
            self.y0 + self.slope * x + self.amplitude * math.sin(2 * math.pi * x / self.wavelength)
        )


class ProfileProbe:
    """Constant-distance following (9): the sensor's current is the virtual force ``F_v``.

    ``F_v = F_s`` of (6) (mA), rising as the gap closes, like a contact force. Out of
    range the saturated current is what the controller gets: at the far end (4 mA) it
    reads as "too far" and the loop closes in, at the near end (20 mA) as "too close" and
    it backs off; the recorded ``in_range`` says when the sensor was blind.
    """

    columns = ("distance", "distance_target", "in_range", "F_v")

    def __init__(
        self, profile: ProfileParams, sensor: ProximitySensor, distance_target: float
    ) -> None:
        self.profile = profile
        self.sensor = sensor
        self.distance_target = distance_target  # mm

    @property
    def F_r(self) -> float:
        """The virtual-force setpoint (mA) that means ``distance_target``."""
        return self.sensor.params.current(self.distance_target)

    def reset(self) -> None:
        self.sensor.reset()

    def sense(self, t: float, position: np.ndarray) -> tuple[float, dict[str, Any]]:
        """``F_v`` at the end-effector ``position`` (in), and the record of this sample."""
        gap = (self.profile.height(float(position[0])) - float(position[1])) * MM_PER_IN
        reading = self.sensor.read(gap)
        return reading.current, {
            "distance": gap,
            "distance_target": self.distance_target,
            "in_range": float(reading.in_range),
            "F_v": reading.current,
        }


@dataclass(frozen=True, slots=True)
class VirtualSurfaceParams:
    """An object of the world model and the fictitious surface ``margin`` in front of it.

    ``shape``: ``"plane"`` (``center`` a point on it, ``normal`` outward), ``"sphere"``
    (``radius``), ``"box"`` (``half`` sizes, axis-aligned) or ``"capsule"`` (from
    ``center - half`` to ``center + half``, ``radius``). ``motion``: ``((t, dx, dy, dz),
    ...)`` offsets of the object, linear in between and held after the last.
    ``attach``: name of a simulation body the object rides on (the arm loop moves it).
    """

    shape: str = "sphere"
    center: tuple[float, float, float] = (0.0, 0.0, 0.0)
    radius: float = 1.0
    half: tuple[float, float, float] = (1.0, 1.0, 1.0)
    normal: tuple[float, float, float] = (0.0, -1.0, 0.0)
    k_w: float = 10.0
    margin: float = 2.0
    motion: tuple[tuple[float, float, float, float], ...] = ()
    attach: str = ""

    def __post_init__(self) -> None:
        check_params(self, positive=("k_w", "margin"), nonnegative=("radius",))
        if self.shape not in ("plane", "sphere", "box", "capsule"):
            raise ValueError(
                f"VirtualSurfaceParams.shape must be plane, sphere, box or capsule: {self.shape!r}"
            )
        if self.shape == "plane" and not np.linalg.norm(self.normal) > 0:
            raise ValueError("VirtualSurfaceParams.normal must not be zero for a plane")
        times = [m[0] for m in self.motion]
        if any(len(m) != 4 for m in self.motion) or times != sorted(times):
            raise ValueError(
                "VirtualSurfaceParams.motion must be (t, dx, dy, dz) rows in time order"
            )


class VirtualSurface:
    """Signed clearance to the object and the fictitious force (7) on the end-effector."""

    def __init__(self, params: VirtualSurfaceParams) -> None:
        self.params = params
        self.center = np.asarray(params.center, dtype=float)
        n = np.asarray(params.normal, dtype=float)
        self._normal = n / np.linalg.norm(n)
        self._motion = np.asarray(params.motion, dtype=float).reshape(-1, 4)

    def offset(self, t: float) -> np.ndarray:
        """The object's displacement at time ``t`` (piecewise linear through ``motion``)."""
        m = self._motion
        if not len(m):
            return np.zeros(3)
        return np.array([np.interp(t, m[:, 0], m[:, i]) for i in (1, 2, 3)])

    def clearance(self, p: np.ndarray, center: np.ndarray) -> tuple[float, np.ndarray]:
        """Distance from ``p`` to the object's real surface (negative inside) and the
        outward unit normal there."""
        prm, r = self.params, p - center
        if prm.shape == "plane":
            return float(r @ self._normal), self._normal
        if prm.shape == "capsule":
            axis = np.asarray(prm.half, dtype=float)
            u = float(np.clip((r @ axis) / (axis @ axis), -1.0, 1.0))
            r = r - u * axis
        if prm.shape in ("sphere", "capsule"):
            norm = float(np.linalg.norm(r))
            return norm - prm.radius, (r / norm if norm > 0 else np.array([0.0, -1.0, 0.0]))
        q = np.abs(r) - np.asarray(prm.half, dtype=float)  # box
        outside = np.maximum(q, 0.0)
        if np.any(q > 0):
            d = float(np.linalg.norm(outside))
            return d, np.sign(r) * outside / d
        i = int(np.argmax(q))
        n = np.zeros(3)
        n[i] = 1.0 if r[i] >= 0 else -1.0
        return float(q[i]), n

    def force(
        self, p: np.ndarray, t: float, center: np.ndarray | None = None
    ) -> tuple[np.ndarray, float]:
        """The fictitious force (7) on a point ``p`` at time ``t``, and its clearance.

        ``center``: where the object is now, when a simulation body carries it; otherwise
        it is at ``params.center`` displaced by ``motion``.
        """
        c = self.center + self.offset(t) if center is None else center
        d, n = self.clearance(p, c)
        depth = self.params.margin - d
        return (self.params.k_w * depth * n if depth > 0 else np.zeros(3)), d


class WorldModelProbe:
    """Collision avoidance (8): the fictitious force along the task's ``axis`` is ``F_v``.

    ``F_v`` is the force pushing the end-effector back, positive when it points along
    ``-axis`` (away from the object ahead), like a contact force.
    """

    columns = ("F_v", "F_T", "clearance")

    def __init__(self, surface: VirtualSurface, F_T: float, axis: int = 1) -> None:
        self.surface = surface
        self.F_T = F_T
        self.axis = axis
        self.center: np.ndarray | None = None  # set each sample when attached to a body

    def reset(self) -> None:
        self.center = None

    def sense(self, t: float, position: np.ndarray) -> tuple[float, dict[str, Any]]:
        """``F_v`` at the end-effector ``position`` (in), and the record of this sample."""
        F, clearance = self.surface.force(np.asarray(position, dtype=float), t, self.center)
        F_v = float(-F[self.axis])
        return F_v, {"F_v": F_v, "F_T": self.F_T, "clearance": clearance}
