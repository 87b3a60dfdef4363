"""Contact environments: a spring surface, a series force sensor and a damper (2), §6.

Sections ``§n`` are those of docs/equations.md.

Sign convention: positive ``x`` points into the surface; ``F > 0`` is compressive.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._numeric import as_number, check_params, namespace

__all__ = [
    "FreeSpace",
    "Surface",
    "SurfaceParams",
    "contact_coefficients",
    "contact_force",
    "force_jump",
    "series_stiffness",
    "strips_at",
    "strips_blended",
]


def series_stiffness(k_en: Any, k_sn: Any) -> Any:
    """Effective stiffness of the environment in series with the sensor (2).

    ``k_e = (1/k_en + 1/k_sn)^-1``; an infinite ``k_sn`` is a rigid sensor.

    >>> series_stiffness(100.0, float("inf")), series_stiffness(100.0, 100.0)
    (100.0, 50.0)
    """
    xp = namespace(k_en, k_sn)
    k_e = 1.0 / (1.0 / xp.asarray(k_en, dtype=float) + 1.0 / xp.asarray(k_sn, dtype=float))
    return as_number(k_e) if xp is np else k_e


@dataclass(frozen=True, slots=True)
class SurfaceParams:
    """A surface at ``x_e`` whose stiffness may change with time and tangent position.

    Units: ``x_e`` in; stiffnesses lb/in; ``c_e`` lb s/in; times s; positions in (or SI).

    - ``k_en``: environment stiffness; ``k_sn``: sensor stiffness in series (``inf``:
      rigid sensor).
    - ``c_e``: the one-directional damper of docs/equations.md §6, acting only while moving in
      (``v > 0``): ``F = k_e (x - x_e) + c_e v``; moving out ``F = k_e (x - x_e)``.
    - ``changes``: ``((t, k_en), ...)``: from time ``t`` on the environment stiffness is
      ``k_en`` (an abrupt change, e.g. 100 -> 25 lb/in at 2.5 s).
    - ``strips``: ``((s_min, s_max, k_en), ...)``: two or more materials side by side; where
      the tangent position ``s`` lies in ``[s_min, s_max)`` the stiffness is that strip's
      (the first match wins; a strip overrides the time schedule). ``strip_width``: the
      width of the transition at each edge (0: a step), over which the stiffness passes
      geometrically from one material's to the next (the logarithm of the stiffness
      averaged over ``strip_width`` about ``s``).
    - ``friction``: Coulomb's coefficient along the surface, ``|F_t| = friction F``
      against the tangent motion (the robot simulators'; the one-axis plant has no
      tangent force).
    - ``misalign``: degrees: the robot simulators' plane is the task frame's turned by
      this rotation vector about its tangent axes ``t1``, ``t2`` (a surface that is not
      where the scenario's frame says: a flat tool's moments (:mod:`compliant.models.face`)
      can find it).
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
    strip_width: float = 0.0
    friction: float = 0.0
    misalign: tuple[float, float] = (0.0, 0.0)
    absent: tuple[tuple[float, float], ...] = ()
    keep_force: bool = False
    jump_time: float = math.inf
    jump_ratio: float = 1.0

    def __post_init__(self) -> None:
        check_params(
            self,
            positive=("k_en", "k_sn", "jump_ratio"),
            nonnegative=("c_e", "strip_width", "friction"),
            allow_inf=("k_sn", "jump_time"),
        )
        if np.any(np.asarray(self.jump_ratio) != 1.0) and not np.all(np.isfinite(self.jump_time)):
            raise ValueError("SurfaceParams.jump_ratio needs a jump_time (the jump never comes)")
        for i, change in enumerate(self.changes):
            if len(change) != 2 or not all(np.isfinite(change)) or change[1] <= 0:
                raise ValueError(
                    f"SurfaceParams.changes[{i}] must be (t, k_en > 0), got {change!r}"
                )
        turn = self.misalign
        if len(turn) != 2 or not all(isinstance(a, float) and math.isfinite(a) for a in turn):
            raise ValueError(
                f"SurfaceParams.misalign must be two angles in degrees (about the task "
                f"frame's t1, t2), got {turn!r}"
            )
        if not math.hypot(*turn) < 90.0:
            raise ValueError(
                f"SurfaceParams.misalign turns the plane by {math.hypot(*turn):.3g} degrees in "
                f"all: at 90 or more it no longer faces the tool, got {turn!r}"
            )
        for i, window in enumerate(self.absent):
            if len(window) != 2 or not window[0] <= window[1]:
                raise ValueError(f"SurfaceParams.absent[{i}] must be (t0 <= t1), got {window!r}")
        for i, strip in enumerate(self.strips):
            if len(strip) != 3 or np.isnan(strip).any() or not strip[0] < strip[1] or strip[2] <= 0:
                raise ValueError(
                    f"SurfaceParams.strips[{i}] must be (s_min < s_max, k_en > 0), got {strip!r}"
                )


def force_jump(p: SurfaceParams) -> Any:
    """The factor by which the surface's own changes may multiply the contact force at once,
    before any controller can answer (1 where none does): a change of stiffness in time
    that does not keep the force (``keep_force`` false: the largest rise from one
    stiffness to the next, ``changes`` then the jump), or strips side by side with sharp
    edges (``strip_width = 0``; the stiffest over the softest: the tool may slide either
    way; an edge of some width is crossed in a time the loop answers in). A tool that slides onto a
    material 100 times stiffer at the same depth meets 100 times the force within a
    sample; the stability verdict allows that much (:mod:`compliant.sim.metrics`).
    Elementwise for a batch's arrays of parameters."""
    k_en = np.asarray(p.k_en, dtype=float)
    stiffnesses = [k_en] + [np.asarray(k, dtype=float) for _, k in sorted(p.changes)]
    rise = np.ones_like(k_en)
    for before, after in itertools.pairwise(stiffnesses):
        rise = np.maximum(rise, after / before)
    ratio = np.asarray(p.jump_ratio, dtype=float)
    rise = np.maximum(rise, np.where(np.isfinite(p.jump_time), ratio, 1.0))
    factor = np.where(np.asarray(p.keep_force), 1.0, rise)
    if p.strips and p.strip_width == 0:
        materials = [k for _, _, k in p.strips]
        factor = np.maximum(
            factor, np.maximum(k_en, max(materials)) / np.minimum(k_en, min(materials))
        )
    return factor.item() if factor.ndim == 0 else factor


def contact_coefficients(x: Any, v: Any, k_e: Any, x_e: Any, c_e: Any) -> tuple[Any, Any]:
    """``(k, c)`` of the contact regime at ``(x, v)``: the force is ``k (x - x_e) + c v``.

    Out of contact (``x <= x_e``, or ``k_e = 0``: no surface) ``(0, 0)``; in contact
    moving in (``v > 0``) ``(k_e, c_e)``; moving out ``(k_e, 0)``. Floats or arrays
    (elementwise), the same arithmetic for both.
    """
    contact = (x > x_e) & (k_e != 0.0)
    return k_e * contact, c_e * (contact & (v > 0.0))


def contact_force(x: Any, v: Any, k_e: Any, x_e: Any, c_e: Any) -> Any:
    """The contact force of the surface of Section 6 (lb for inch and lb/in; N for SI).

    ``F = k_e (x - x_e) + c_e x'`` in contact moving in, ``k_e (x - x_e)`` moving out, 0
    out of contact: a spring with the one-directional damper (:func:`contact_coefficients`).
    """
    k, c = contact_coefficients(x, v, k_e, x_e, c_e)
    return k * (x - x_e) + c * v


def strips_at(p: SurfaceParams, k_en: Any, s: Any, xp: Any = np) -> Any:
    """The stiffness at tangent positions ``s`` with ``p``'s strips on the base ``k_en``
    (``SurfaceParams``: the first strip that holds a point wins; edges ``strip_width``
    wide, :func:`strips_blended`)."""
    if p.strips and p.strip_width > 0:
        return strips_blended(k_en, s, p.strips, p.strip_width, xp)
    for s_min, s_max, k in reversed(p.strips):
        k_en = xp.where((s >= s_min) & (s < s_max), k, k_en)
    return k_en


def strips_blended(k_en: Any, s: Any, strips: Any, width: float, xp: Any = np) -> Any:
    """The stiffness at tangent positions ``s`` of ``strips`` on a base ``k_en``, each edge
    a transition of ``width``: the logarithm of the strips' step function (the first strip
    that holds a point wins, as without a width) averaged over ``[s - width/2, s +
    width/2]``, in closed form: the step function is constant between its edges."""
    lo, hi = s - width / 2.0, s + width / 2.0
    total = 0.0 * s
    for a, b, log_k in _intervals(strips):
        overlap = xp.maximum(xp.minimum(hi, b) - xp.maximum(lo, a), 0.0)
        total = total + overlap * (xp.log(k_en) if log_k is None else log_k + 0.0 * k_en)
    return xp.exp(total / width)


def _intervals(strips: Any) -> list[tuple[float, float, float | None]]:
    """:func:`strips_blended`'s intervals of the strips' step function: ``(start, end,
    log k)``, ``None`` where the base stiffness holds (it may change with time)."""
    edges = sorted({e for s_min, s_max, _ in strips for e in (s_min, s_max)})

    def at(u: float) -> float | None:  # the log of the step function on one interval
        for s_min, s_max, k in strips:
            if s_min <= u < s_max:
                return math.log(k)
        return None

    mids = [(a + b) / 2.0 for a, b in itertools.pairwise(edges)]
    values = [at(edges[0] - 1.0), *(at(m) for m in mids), at(edges[-1] + 1.0)]
    bounds = [-math.inf, *edges, math.inf]
    return [(a, b, v) for (a, b), v in zip(itertools.pairwise(bounds), values, strict=True)]


class Surface:
    """The contact model: stiffness over time and position, and the regime's force law.

    Its parameters may be arrays of ``n`` loops (``x_e``, ``c_e``, ``keep_force``): every
    method then works elementwise, as the batch engine steps it.
    """

    def __init__(self, params: SurfaceParams) -> None:
        self.params = params
        self.x_e: Any = params.x_e  # where the spring is at rest now (see ``keep_force``)
        scalars = (params.k_en, params.k_sn, params.jump_time, params.jump_ratio)
        self._one = all(v.__class__ is float for v in scalars)  # one loop: the float path
        self._changes = sorted(params.changes)
        self._intervals = (
            _intervals(params.strips) if params.strips and params.strip_width > 0 else []
        )

    def reset(self) -> None:
        """The surface back where its parameters put it."""
        self.x_e = as_number(self.params.x_e)

    def change(self, x: Any, k_old: Any, k_new: Any) -> None:
        """At a stiffness change with the tool at ``x``: with ``keep_force``, move the rest
        position so that the force is continuous (a layer of the new material begins at
        the tool's depth); otherwise the force jumps with the stiffness."""
        xp = namespace(x, k_old, k_new)
        moved = (
            xp.asarray(self.params.keep_force)
            & (k_old != k_new)
            & (k_old > 0)
            & (k_new > 0)
            & (x > self.x_e)
        )
        if xp is np and not np.any(moved):
            return
        ratio = k_old / xp.where(moved, k_new, 1.0)
        x_e = xp.where(moved, x - ratio * (x - self.x_e), self.x_e)
        self.x_e = as_number(x_e) if xp is np else x_e

    def stiffness(self, t: Any, s: Any = 0.0) -> Any:
        """Effective stiffness ``k_e`` (sensor in series) at times ``t`` and positions ``s``
        (arrays of samples; or, for a batch of loops, one time and per-loop parameters)."""
        if self._one and isinstance(t, float) and isinstance(s, float):  # numpy's too
            return self._stiffness_at(float(t), float(s))
        p = self.params
        xp = namespace(t, s)
        t, s = xp.asarray(t, dtype=float), xp.asarray(s, dtype=float)
        k_en = xp.asarray(p.k_en, dtype=float) + 0.0 * (t + s)
        for t_change, k in sorted(p.changes):
            k_en = xp.where(t >= t_change, k, k_en)
        k_en = xp.where(t >= p.jump_time, k_en * p.jump_ratio, k_en)
        k_en = strips_at(p, k_en, s, xp)
        k_e = series_stiffness(k_en, p.k_sn)
        for t0, t1 in p.absent:
            k_e = xp.where((t >= t0) & (t < t1), 0.0, k_e)
        return as_number(k_e) if xp is np else k_e

    def _stiffness_at(self, t: float, s: float) -> float:
        """:meth:`stiffness` at one time and position, in floats (every loop's per-sample
        call): the same operations in the same order, numpy's ``log`` and ``exp``."""
        p = self.params
        k_en = p.k_en
        for t_change, k in self._changes:
            if t >= t_change:
                k_en = k
        if t >= p.jump_time:
            k_en = k_en * p.jump_ratio
        if self._intervals:
            lo, hi = s - p.strip_width / 2.0, s + p.strip_width / 2.0
            total = 0.0
            for a, b, log_k in self._intervals:
                overlap = max(min(hi, b) - max(lo, a), 0.0)
                total = total + overlap * (float(np.log(k_en)) if log_k is None else log_k)
            k_en = float(np.exp(total / p.strip_width))
        else:
            for s_min, s_max, k in reversed(p.strips):
                if s_min <= s < s_max:
                    k_en = k
        k_e = 1.0 / (1.0 / k_en + 1.0 / p.k_sn)
        for t0, t1 in p.absent:
            if t0 <= t < t1:
                k_e = 0.0
        return k_e

    def force(self, x: Any, v: Any, k_e: Any) -> Any:
        """Contact force ``F`` at ``(x, v)`` with stiffness ``k_e`` (:func:`contact_force`)."""
        return contact_force(x, v, k_e, self.x_e, self.params.c_e)


class FreeSpace(Surface):
    """No surface at all: the servo axis in free space (``F = 0`` everywhere)."""

    def __init__(self) -> None:
        super().__init__(SurfaceParams())

    def stiffness(self, t: Any, s: Any = 0.0) -> Any:
        return np.zeros(np.broadcast(np.asarray(t), np.asarray(s)).shape)
