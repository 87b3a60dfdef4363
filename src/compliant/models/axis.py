"""The position-controlled servo axis (1): ``J_m x'' + B_m x' + K_m (x - x_c) = -F``.

One Cartesian coordinate of a position-controlled arm (docs/equations.md §1). In free space
``G(s) = b/(s^2 + a s + b)`` with ``a = B_m/J_m``, ``b = K_m/J_m``; in contact with a spring
``k_e``, ``b' = (K_m + k_e)/J_m`` (3)-(4).

Integration: the commanded position ``x_c`` is held (zero-order hold) over each control
period. Inside one contact regime (free, in contact moving in, in contact moving out)
the axis with its environment is linear, and one period is propagated exactly by the
matrix exponential (cached per regime and stiffness). A period in which the regime
changes is integrated again by RK4 sub-steps that re-evaluate the regime at every stage.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache, partial
from typing import Any

import numpy as np
import scipy.linalg

from .._numeric import check_params, namespace, on_host, repeat, require_finite
from .environment import Surface, contact_coefficients, contact_force

__all__ = ["ServoAxis", "ServoAxisParams"]


@dataclass(frozen=True, slots=True)
class ServoAxisParams:
    """Servo inertia ``J_m``, damping ``B_m`` and position-loop stiffness ``K_m`` (1).

    Units: ``K_m`` lb/in, ``B_m`` lb s/in, ``J_m`` lb s^2/in (or N/m, N s/m, kg), so that
    ``a = B_m/J_m`` is in 1/s and ``b = K_m/J_m`` in 1/s^2.
    """

    J_m: float
    B_m: float
    K_m: float

    def __post_init__(self) -> None:
        check_params(self, positive=("J_m", "K_m"), nonnegative=("B_m",))

    @classmethod
    def from_ab(cls, a: float, b: float, K_m: float) -> ServoAxisParams:
        """From the paper's ``a = B_m/J_m``, ``b = K_m/J_m`` and the stiffness ``K_m``.

        >>> p = ServoAxisParams.from_ab(a=10.0, b=100.0, K_m=1e4)
        >>> p.J_m, p.B_m, p.a, p.b
        (100.0, 1000.0, 10.0, 100.0)
        """
        for name, value in (("a", a), ("b", b), ("K_m", K_m)):
            if not (isinstance(value, int | float) and np.isfinite(value) and value > 0):
                raise ValueError(
                    f"ServoAxisParams.{name} must be a finite number > 0, got {value!r}"
                )
        J_m = K_m / b
        return cls(J_m=J_m, B_m=a * J_m, K_m=K_m)

    @property
    def a(self) -> float:
        """Attenuation ``a = B_m/J_m``."""
        return self.B_m / self.J_m

    @property
    def b(self) -> float:
        """Free-space servo gain ``b = K_m/J_m``."""
        return self.K_m / self.J_m

    def b_prime(self, k_e: float) -> float:
        """In-contact gain ``b' = (K_m + k_e)/J_m`` (4)."""
        return (self.K_m + k_e) / self.J_m

    def forward_gain(self, k_e: float) -> float:
        """Static force per unit command ``b k_e / b'`` (5), as Section 6.1 identifies it."""
        return self.b * k_e / self.b_prime(k_e)


def expm(A: np.ndarray) -> np.ndarray:
    """``scipy.linalg.expm`` of a stack of matrices ``(..., m, m)``, to the bit.

    scipy's own kernels (Pade order and scaling, then the Pade solve, then squaring)
    called once per matrix, without the work its wrapper adds per matrix (about 4 of
    7 us for the axis's 3x3 maps; the campaign engine's regime maps are two per loop).
    A diagonal or triangular matrix, for which scipy takes other branches, or a scipy
    without these kernels, goes to ``scipy.linalg.expm`` itself.
    """
    kernels = _expm_kernels()
    stack = A.reshape(-1, *A.shape[-2:])
    inside = ~np.eye(A.shape[-1], dtype=bool)
    upper, lower = np.triu(inside), np.tril(inside)
    generic = np.any(stack[:, upper] != 0, axis=1) & np.any(stack[:, lower] != 0, axis=1)
    if kernels is None or A.dtype != np.float64 or not np.all(generic):
        return scipy.linalg.expm(A)
    out = np.empty_like(stack)
    work = np.empty((5, *A.shape[-2:]))
    for i, a in enumerate(stack):
        e = _pade(kernels, a, work)
        if e is None:  # scipy raises here; let it say why
            return scipy.linalg.expm(A)
        out[i] = e
    return out.reshape(A.shape)


def _pade(kernels: tuple[Any, Any], a: np.ndarray, work: np.ndarray) -> np.ndarray | None:
    """The exponential of one generic matrix ``a`` by scipy's kernels (None: they failed)."""
    order, solve = kernels
    work[0] = a
    m, squarings = order(work)
    if m < 0 or solve(work, m) != 0:
        return None
    e = work[0]
    for _ in range(squarings):
        e = e @ e
    return e


@cache
def _expm_kernels() -> tuple[Any, Any] | None:
    """scipy's expm kernels, if this scipy has them and they give its ``expm`` exactly."""
    try:
        from scipy.linalg._matfuncs_expm import pade_UV_calc, pick_pade_structure
    except ImportError:
        return None
    kernels = (pick_pade_structure, pade_UV_calc)
    # the axis in contact over one second: scipy takes its largest Pade order and
    # squares six times, so each of its three steps is checked
    probe = np.array([[0.0, 1.0, 0.0], [-2.5e4, -10.0, 1.0], [0.0, 0.0, 0.0]])
    e = _pade(kernels, probe, np.empty((5, 3, 3)))
    return kernels if e is not None and np.array_equal(e, scipy.linalg.expm(probe)) else None


def transition(J_m: Any, B_m: Any, K_m: Any, k: Any, c: Any, dt: float) -> np.ndarray:
    """The exact one-period map of (1) in contact regime ``(k, c)``, ``x_c`` held.

    ``[x, x']`` one period later is ``[[f00, f01], [f10, f11]] [x, x'] + [g0, g1] u`` with
    ``u = (K_m x_c + k x_e)/J_m``; returns ``(..., 6)``: ``f00, f01, f10, f11, g0, g1``,
    the matrix exponential of the augmented system (arrays: one per loop, batched).
    """
    shape = np.broadcast(J_m, B_m, K_m, k, c).shape
    M = np.zeros((*shape, 3, 3))
    M[..., 0, 1] = 1.0
    M[..., 1, 0] = -(K_m + k) / J_m
    M[..., 1, 1] = -(B_m + c) / J_m
    M[..., 1, 2] = 1.0
    E = expm(M * dt)
    return np.stack(
        [E[..., 0, 0], E[..., 0, 1], E[..., 1, 0], E[..., 1, 1], E[..., 0, 2], E[..., 1, 2]], -1
    )


def _regimes(k_e: Any, J_m: Any, B_m: Any, K_m: Any, c_e: Any, dt: float) -> np.ndarray:
    """``(3, 6, n)``: :func:`transition` of every loop free, moving in and moving out.
    scipy's exponential costs about 6 us a matrix, so a map the same for every loop (the
    free one, on a servo the loops share) is computed once, and where ``c_e`` is 0 for
    every loop the map moving in is the one moving out."""
    zero = k_e * 0.0

    def maps(k: Any, c: Any) -> np.ndarray:
        J, B, K, k, c = np.broadcast_arrays(J_m, B_m, K_m, k, c)
        if k.size > 1 and all(np.all(a == a.flat[0]) for a in (J, B, K, k, c)):
            one = transition(J.flat[0], B.flat[0], K.flat[0], k.flat[0], c.flat[0], dt)
            return np.broadcast_to(one.reshape(6, *(1,) * k.ndim), (6, *k.shape))
        return np.moveaxis(transition(J, B, K, k, c, dt), -1, 0)

    out = maps(k_e, zero)
    inward = out if np.all(c_e == 0.0) else maps(k_e, c_e + zero)
    return np.stack([maps(zero, zero), inward, out])


def select(table: Any, k: Any, c: Any) -> tuple[Any, ...]:
    """The six coefficients of each loop's regime from a ``(3, 6, n)`` table
    (:meth:`ServoAxis.regimes`): free where ``k = 0``, moving in where ``c > 0``, else out."""
    xp = namespace(table, k, c)
    return tuple(
        xp.where(k != 0.0, xp.where(c != 0.0, table[1, j], table[2, j]), table[0, j])
        for j in range(6)
    )


class ServoAxis:
    """The axis coupled to a :class:`Surface`, advanced one control period at a time.

    Positions in inch (or m), velocities in/s, stiffness lb/in: consistent units. The
    parameters and the surface may hold arrays of ``n`` independent loops: the compiled
    engine steps them all with :meth:`regimes`, :meth:`propagate` and :meth:`_rk4`, the
    same model as :meth:`advance` steps for one.

    >>> from compliant.models import Surface, SurfaceParams
    >>> servo = ServoAxisParams.from_ab(10.0, 100.0, 1e4)
    >>> axis = ServoAxis(servo, Surface(SurfaceParams()), dt=0.001)
    >>> x, v = 0.0, 0.0
    >>> for _ in range(5000):
    ...     x, v = axis.advance(x, v, 0.2, 100.0)
    >>> round(100.0 * x, 3)  # the open-loop force of Section 6.1: b k_e x_r / b'
    19.802
    """

    RK4_SUBSTEPS = 50

    def __init__(self, params: ServoAxisParams, surface: Surface, dt: float) -> None:
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"ServoAxis.dt must be finite and > 0, got {dt!r}")
        self.params = params
        self.surface = surface
        self.dt = dt  # the control period (s): x_c is held over it
        self._cache: dict[tuple[float, float], tuple[float, ...]] = {}
        self.events = 0  # periods that needed RK4 because the regime changed

    def _exact(self, k: float, c: float) -> tuple[float, ...]:
        """``(f00, f01, f10, f11, g0, g1)`` of one period in regime ``(k, c)``, cached."""
        key = (k, c)
        if key not in self._cache:
            p = self.params
            E = transition(p.J_m, p.B_m, p.K_m, k, c, self.dt)
            self._cache[key] = tuple(float(v) for v in E)
        return self._cache[key]

    def regimes(self, k_e: Any) -> Any:
        """``(3, 6, n)``: the one-period maps of every loop free, in contact moving in
        (``c_e``) and in contact moving out, for stiffnesses ``k_e`` (computed by scipy,
        on the host when a compiled loop asks)."""
        p = self.params
        args = (k_e, p.J_m, p.B_m, p.K_m, self.surface.params.c_e)
        if namespace(*args) is np:
            return _regimes(*args, dt=self.dt)
        return on_host(partial(_regimes, dt=self.dt), args, (3, 6, *np.shape(k_e)))

    def acceleration(self, x: Any, v: Any, x_c: Any, k_e: Any) -> Any:
        """``x''`` from (1) with the surface's force at ``(x, v)``."""
        p = self.params
        return (-p.B_m * v - p.K_m * (x - x_c) - self.surface.force(x, v, k_e)) / p.J_m

    def propagate(self, x: Any, v: Any, x_c: Any, k_e: Any, table: Any = None) -> tuple[Any, ...]:
        """One period by the exact map of the regime at ``(x, v)``: ``(x1, v1, changed)``,
        ``changed`` where the regime at ``(x1, v1)`` differs (those loops need :meth:`_rk4`).
        ``table``: :meth:`regimes` of ``k_e`` (arrays of loops); floats use the cache."""
        surface, p = self.surface, self.params
        x_e, c_e = surface.x_e, surface.params.c_e
        k, c = contact_coefficients(x, v, k_e, x_e, c_e)
        if table is None:
            coefficients = self._cache.get((k, c)) or self._exact(k, c)
        else:
            coefficients = select(table, k, c)
        f00, f01, f10, f11, g0, g1 = coefficients
        u = (p.K_m * x_c + k * x_e) / p.J_m
        x1 = f00 * x + f01 * v + g0 * u
        v1 = f10 * x + f11 * v + g1 * u
        k1, c1 = contact_coefficients(x1, v1, k_e, x_e, c_e)
        return x1, v1, (k1 != k) | (c1 != c)

    def advance(self, x: float, v: float, x_c: float, k_e: float) -> tuple[float, float]:
        """Position and velocity one period later, ``x_c`` held and stiffness ``k_e`` (one
        loop; the compiled engine steps arrays by :meth:`propagate` and :meth:`_rk4`)."""
        require_finite(x_c, "commanded position x_c")
        x1, v1, changed = self.propagate(x, v, x_c, k_e)
        if not changed:
            return x1, v1
        self.events += 1
        return self._rk4(x, v, x_c, k_e)

    def _rk4(
        self, x: Any, v: Any, x_c: Any, k_e: Any, loops: Any = None, n: int = 0
    ) -> tuple[Any, Any]:
        """RK4 sub-steps over one period that re-evaluate the regime at every stage
        (``loops``: the indices of the ``n`` loops this is for, when stepping arrays)."""
        h = self.dt / self.RK4_SUBSTEPS
        p, surface = self.params, self.surface
        J, B, K, x_e, c_e = p.J_m, p.B_m, p.K_m, surface.x_e, surface.params.c_e
        if loops is not None:
            xp = namespace(x)
            J, B, K, x_e, c_e = (xp.broadcast_to(a, (n,))[loops] for a in (J, B, K, x_e, c_e))

        def acc(x: Any, v: Any) -> Any:
            return (-B * v - K * (x - x_c) - contact_force(x, v, k_e, x_e, c_e)) / J

        def substep(_: int, state: tuple[Any, Any]) -> tuple[Any, Any]:
            x, v = state
            a1 = acc(x, v)
            a2 = acc(x + 0.5 * h * v, v + 0.5 * h * a1)
            v2 = v + 0.5 * h * a1
            a3 = acc(x + 0.5 * h * v2, v + 0.5 * h * a2)
            v3 = v + 0.5 * h * a2
            a4 = acc(x + h * v3, v + h * a3)
            v4 = v + h * a3
            x = x + h * (v + 2.0 * v2 + 2.0 * v3 + v4) / 6.0
            v = v + h * (a1 + 2.0 * a2 + 2.0 * a3 + a4) / 6.0
            return x, v

        return repeat(self.RK4_SUBSTEPS, substep, (x, v))
