"""The position-controlled servo axis (1): ``J_m x'' + B_m x' + K_m (x - x_c) = -F``.

One Cartesian coordinate of a position-controlled arm (SPEC §1). In free space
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

import numpy as np
import scipy.linalg

from .._numeric import check_params, require_finite
from .environment import Surface

__all__ = ["ServoAxis", "ServoAxisParams"]


@dataclass(frozen=True, slots=True)
class ServoAxisParams:
    """Servo inertia ``J_m``, damping ``B_m`` and position-loop stiffness ``K_m`` (1)."""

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


class ServoAxis:
    """The axis coupled to a :class:`Surface`, advanced one control period at a time.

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
        self.dt = dt
        self._cache: dict[tuple[float, float], tuple[float, ...]] = {}
        self.events = 0  # periods that needed RK4 because the regime changed

    def _exact(self, k: float, c: float) -> tuple[float, ...]:
        """``(phi00, phi01, phi10, phi11, psi0, psi1)`` of one period in regime ``(k, c)``."""
        key = (k, c)
        if key not in self._cache:
            p = self.params
            M = np.zeros((3, 3))
            M[0, 1] = 1.0
            M[1, 0] = -(p.K_m + k) / p.J_m
            M[1, 1] = -(p.B_m + c) / p.J_m
            M[1, 2] = 1.0
            E = scipy.linalg.expm(M * self.dt)
            self._cache[key] = tuple(
                float(E[i, j]) for i, j in ((0, 0), (0, 1), (1, 0), (1, 1), (0, 2), (1, 2))
            )
        return self._cache[key]

    def acceleration(self, x: float, v: float, x_c: float, k_e: float) -> float:
        """``x''`` from (1) with the surface's force at ``(x, v)``."""
        p = self.params
        return (-p.B_m * v - p.K_m * (x - x_c) - self.surface.force(x, v, k_e)) / p.J_m

    def advance(self, x: float, v: float, x_c: float, k_e: float) -> tuple[float, float]:
        """Position and velocity one period later, ``x_c`` held and stiffness ``k_e``."""
        require_finite(x_c, "commanded position x_c")
        surface = self.surface
        k, c = surface.coefficients(x, v, k_e)
        f00, f01, f10, f11, g0, g1 = self._exact(k, c)
        u = (self.params.K_m * x_c + k * surface.x_e) / self.params.J_m
        x1 = f00 * x + f01 * v + g0 * u
        v1 = f10 * x + f11 * v + g1 * u
        if surface.coefficients(x1, v1, k_e) == (k, c):
            return x1, v1
        self.events += 1
        return self._rk4(x, v, x_c, k_e)

    def _rk4(self, x: float, v: float, x_c: float, k_e: float) -> tuple[float, float]:
        h = self.dt / self.RK4_SUBSTEPS
        acc = self.acceleration
        for _ in range(self.RK4_SUBSTEPS):
            a1 = acc(x, v, x_c, k_e)
            a2 = acc(x + 0.5 * h * v, v + 0.5 * h * a1, x_c, k_e)
            v2 = v + 0.5 * h * a1
            a3 = acc(x + 0.5 * h * v2, v + 0.5 * h * a2, x_c, k_e)
            v3 = v + 0.5 * h * a2
            a4 = acc(x + h * v3, v + h * a3, x_c, k_e)
            v4 = v + h * a3
            x += h * (v + 2.0 * v2 + 2.0 * v3 + v4) / 6.0
            v += h * (a1 + 2.0 * a2 + 2.0 * a3 + a4) / 6.0
        return x, v
