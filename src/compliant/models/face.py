"""A flat tool face on a plane: a bed of springs that gives a tilted tool a moment.

A point contact (the robot simulators' tool centre point) has no moment to control. A
flat circular face of radius ``r`` (m) pressed on a plane of stiffness ``k`` (N/m) is
modelled as a Winkler foundation: each element ``dA`` of the face pushes back with
``(k / A) d(p) dA`` where it is below the plane (``d(p) > 0``, the depth of the face's
point ``p`` along the plane's normal ``n``, into the surface), so that

(C1)  ``F = (k / A) integral max(d(p), 0) dA``, the normal force on the tool, and
(C2)  ``M = -(k / A) integral max(d(p), 0) (p - c) dA x n``, the surface's moment on the
      tool about the face's centre ``c`` (the tool centre point).

In full contact ``d`` is linear over the face, ``d(p) = d_c + n . (p - c)``, so (C1) is
``k d_c``: the point contact's force, whatever the tilt; and (C2) is
``-k (r^2 / 4) (P n) x n`` with ``P n`` the normal's projection on the face's plane
(``(r^2/4)`` the disc's second moment of area over its area): a tilt ``theta`` about a
tangent axis ``t`` gives the restoring moment ``k r^2 theta / 4`` about ``-t``, for small
``theta``. Where the face lifts off (an edge contact) the integrals are over the part
below the plane only.

The integrals are a quadrature over equal-area rings: ``RINGS`` rings at radii
``r sqrt((j + 1/2) / RINGS)``, ``SPOKES`` points on each, equal weights. It is exact for
the full contact's linear depth (the force and the moment above, to rounding), and
converges as the rings' spacing where the face lifts off.
"""

from __future__ import annotations

import math

import numpy as np

from .._numeric import cross3

__all__ = ["RINGS", "SPOKES", "Face"]

RINGS = 8
SPOKES = 32


class Face:
    """The quadrature of a flat circular face of ``radius`` (m) on a plane (module
    docstring): :meth:`press` gives (C1) and (C2)."""

    def __init__(self, radius: float) -> None:
        if not (math.isfinite(radius) and radius > 0.0):
            raise ValueError(f"Face: radius must be a finite number > 0 (m), got {radius!r}")
        self.radius = radius
        rings = radius * np.sqrt((np.arange(RINGS) + 0.5) / RINGS)
        turns = 2.0 * np.pi * (np.arange(SPOKES) + 0.5 * (np.arange(RINGS)[:, None] % 2)) / SPOKES
        self.points = np.stack(  # (RINGS * SPOKES, 2): the face's own x, y (m)
            [(rings[:, None] * np.cos(turns)).ravel(), (rings[:, None] * np.sin(turns)).ravel()],
            axis=1,
        )

    def press(
        self, depth: float, R: np.ndarray, n: np.ndarray, k: float | np.ndarray
    ) -> tuple[float, np.ndarray]:
        """``(F, M)``: (C1), N, and (C2), N m about the centre (frame of ``n``), for the
        face's centre ``depth`` (m) below the plane of unit normal ``n`` (into the
        surface), the face's orientation ``R`` (its columns x, y span the face) and the
        stiffness ``k`` (N/m; or one per point of :meth:`offsets`, for strips)."""
        offsets = self.offsets(R)
        below = np.maximum(depth + offsets @ n, 0.0) * (k / len(offsets))
        F = float(below.sum())
        if F == 0.0:
            return 0.0, np.zeros(3)
        return F, -cross3(below @ offsets, n)

    def offsets(self, R: np.ndarray) -> np.ndarray:
        """The quadrature points from the centre (m, the frame of ``R``), one per row."""
        return self.points @ R[:, :2].T
