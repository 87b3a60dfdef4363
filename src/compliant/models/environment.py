"""Contact environments: a spring surface with a series force sensor and a damper (2), SPEC §6.

Sign convention: positive ``x`` points into the surface; ``F > 0`` is compressive.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._numeric import as_number, check_params

__all__ = ["FreeSpace", "Surface", "SurfaceParams", "series_stiffness"]


def series_stiffness(k_en: Any, k_sn: Any) -> Any:
    """Effective stiffness of the environment in series with the sensor (2).

    ``k_e = (1/k_en + 1/k_sn)^-1``; an infinite ``k_sn`` is a rigid sensor.

    >>> series_stiffness(100.0, float("inf")), series_stiffness(100.0, 100.0)
    (100.0, 50.0)
    """
    return as_number(
        1.0 / (1.0 / np.asarray(k_en, dtype=float) + 1.0 / np.asarray(k_sn, dtype=float))
    )


@dataclass(frozen=True, slots=True)
class SurfaceParams:
    """A surface at ``x_e`` whose stiffness may change with time and tangent position.

    - ``k_en``: environment stiffness; ``k_sn``: sensor stiffness in series (``inf``:
      rigid sensor).
    - ``c_e``: the one-directional damper of SPEC §6, acting only while moving in
      (``v > 0``): ``F = k_e (x - x_e) + c_e v``; moving out ``F = k_e (x - x_e)``.
    - ``changes``: ``((t, k_en), ...)``: from time ``t`` on the environment stiffness is
      ``k_en`` (an abrupt change, e.g. 100 -> 25 lb/in at 2.5 s).
    - ``strips``: ``((s_min, s_max, k_en), ...)``: two or more materials side by side; where
      the tangent position ``s`` lies in ``[s_min, s_max)`` the stiffness is that strip's
      (the first match wins; a strip overrides the time schedule).
    - ``absent``: ``((t0, t1), ...)``: the surface is removed over ``[t0, t1)`` (contact
      loss) and restored after (re-contact).
    - ``keep_force``: a time change of stiffness keeps the force continuous (the new
      material begins at the tool's depth), instead of scaling it at once.
    - ``jump_time``, ``jump_ratio``: from ``jump_time`` on the stiffness is ``jump_ratio``
      times what it was (a relative change, after ``changes``: the axis a campaign varies).
    """

    x_e: float = 0.0
    k_en: float = 100.0
    k_sn: float = math.inf
    c_e: float = 0.0
    changes: tuple[tuple[float, float], ...] = ()
    strips: tuple[tuple[float, float, float], ...] = ()
    absent: tuple[tuple[float, float], ...] = ()
    keep_force: bool = False
    jump_time: float = math.inf
    jump_ratio: float = 1.0

    def __post_init__(self) -> None:
        check_params(
            self,
            positive=("k_en", "k_sn", "jump_ratio"),
            nonnegative=("c_e",),
            allow_inf=("k_sn", "jump_time"),
        )
        for i, change in enumerate(self.changes):
            if len(change) != 2 or not all(np.isfinite(change)) or change[1] <= 0:
                raise ValueError(
                    f"SurfaceParams.changes[{i}] must be (t, k_en > 0), got {change!r}"
                )
        for i, window in enumerate(self.absent):
            if len(window) != 2 or not window[0] <= window[1]:
                raise ValueError(f"SurfaceParams.absent[{i}] must be (t0 <= t1), got {window!r}")
        for i, strip in enumerate(self.strips):
            if len(strip) != 3 or np.isnan(strip).any() or not strip[0] < strip[1] or strip[2] <= 0:
                raise ValueError(
                    f"SurfaceParams.strips[{i}] must be (s_min < s_max, k_en > 0), got {strip!r}"
                )


class Surface:
    """The contact model: stiffness over time and position, and the regime's force law."""

    def __init__(self, params: SurfaceParams) -> None:
        self.params = params
        self.x_e = params.x_e  # where the surface's spring is at rest now (see ``keep_force``)

    def reset(self) -> None:
        """The surface back where its parameters put it."""
        self.x_e = self.params.x_e

    def change(self, x: float, k_old: float, k_new: float) -> None:
        """At a stiffness change with the tool at ``x``: with ``keep_force``, move the rest
        position so that the force is continuous (a layer of the new material begins at
        the tool's depth); otherwise the force jumps with the stiffness."""
        if self.params.keep_force and k_old > 0 and k_new > 0 and x > self.x_e:
            self.x_e = x - (k_old / k_new) * (x - self.x_e)

    def stiffness(self, t: Any, s: Any = 0.0) -> np.ndarray:
        """Effective stiffness ``k_e`` (sensor in series) at times ``t`` and positions ``s``."""
        p = self.params
        t = np.asarray(t, dtype=float)
        k_en = np.full(np.broadcast(t, np.asarray(s)).shape, p.k_en)
        for t_change, k in sorted(p.changes):
            k_en = np.where(t >= t_change, k, k_en)
        k_en = np.where(t >= p.jump_time, k_en * p.jump_ratio, k_en)
        s = np.broadcast_to(np.asarray(s, dtype=float), k_en.shape)
        for s_min, s_max, k in reversed(p.strips):
            k_en = np.where((s >= s_min) & (s < s_max), k, k_en)
        k_e = series_stiffness(k_en, p.k_sn)
        for t0, t1 in p.absent:
            k_e = np.where((t >= t0) & (t < t1), 0.0, k_e)
        return as_number(k_e)

    def coefficients(self, x: float, v: float, k_e: float) -> tuple[float, float]:
        """``(k, c)`` of the regime at ``(x, v)``: the force is ``k (x - x_e) + c v``.

        ``k_e = 0`` is no surface (``absent``): no spring and no damper.
        """
        if x <= self.x_e or k_e == 0.0:
            return 0.0, 0.0
        return (k_e, self.params.c_e) if v > 0.0 else (k_e, 0.0)

    def force(self, x: float, v: float, k_e: float) -> float:
        """Contact force ``F`` (SPEC §6): 0 out of contact, spring plus damper moving in."""
        k, c = self.coefficients(x, v, k_e)
        return k * (x - self.x_e) + c * v


class FreeSpace(Surface):
    """No surface at all: the servo axis in free space (``F = 0`` everywhere)."""

    def __init__(self) -> None:
        super().__init__(SurfaceParams())

    def coefficients(self, x: float, v: float, k_e: float) -> tuple[float, float]:
        return 0.0, 0.0

    def stiffness(self, t: Any, s: Any = 0.0) -> Any:
        return np.zeros(np.broadcast(np.asarray(t), np.asarray(s)).shape)
