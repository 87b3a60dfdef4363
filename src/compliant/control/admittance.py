"""Explicit force control with fixed and adaptive-proportional gains (Section 4).

Admittance mode: ``e = F_r - F``, ``x_c = x_r + x_f``, ``x_f = K(s) e`` (docs/equations.md §2).
Integrals use the trapezoidal rule at the period ``dt``, as the paper does.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from .._numeric import (
    check_params,
    finite_output,
    force_error,
    lowpass_coefficients,
    require_finite_derived,
)
from .base import Compensator
from .linear import Condition, Linearisation, condition_25, condition_26, pid_fraction

if TYPE_CHECKING:
    from ..models import ServoAxisParams

__all__ = ["PID", "AdaptivePI", "AdaptivePIParams", "PIDParams", "condition_29"]


@dataclass(frozen=True, slots=True)
class PIDParams:
    """Fixed-gain PID force compensator ``x_f = k_p e + k_i ∫e dt + k_d e'``.

    ``k_d = 0`` gives the fixed PI compensator of (21)-(26). ``e'`` is the derivative of
    the error low-passed at ``omega_f`` rad/s (first order, docs/equations.md §2.1).
    Units (inch, pound-force, second; or SI): ``dt`` s, ``k_p`` in/lb, ``k_i`` in/(lb s),
    ``k_d`` in s/lb.
    """

    dt: float
    k_p: float
    k_i: float
    k_d: float = 0.0
    omega_f: float = 100.0

    def __post_init__(self) -> None:
        check_params(self, positive=("dt", "omega_f"), nonnegative=("k_p", "k_i", "k_d"))

    def linearise(self, axis: ServoAxisParams, k_e: float) -> Linearisation:
        """The law itself (constant gains), derivative filter included."""
        fraction = pid_fraction(self.k_p, self.k_i, self.k_d, self.omega_f)
        return Linearisation(*fraction, "admittance", "fixed gains")

    def conditions(self, axis: ServoAxisParams, k_e: float) -> list[Condition]:
        """(25) and (26) for the PI (``k_d = 0``); none for the PID."""
        if self.k_d != 0.0:
            return []
        return [condition_25(axis, k_e, self.k_p, self.k_i), condition_26(axis, self.k_p, self.k_i)]


@dataclass(slots=True)
class PIDState:
    steps: int = 0  # samples taken since reset
    e: Any = 0.0  # last force error
    e_f: Any = 0.0  # low-passed error
    e_dot: Any = 0.0  # derivative of e_f
    integral: Any = 0.0  # ∫e dt
    x_f: Any = 0.0


class PID(Compensator):
    """Fixed-gain PI/PID admittance compensator (the paper's non-adaptive baseline).

    >>> pi = PID(PIDParams(dt=0.001, k_p=0.004, k_i=0.1))
    >>> round(pi.step(10.0, 0.0), 6)  # first sample: integral still 0
    0.04
    """

    mode = "admittance"
    inputs = ("F_r", "F")
    signal_names = ("e", "e_dot", "x_f")
    integrals = ("integral",)

    def __init__(self, params: PIDParams) -> None:
        super().__init__(params)
        self._h = params.dt / 2.0
        self._c, self._g = lowpass_coefficients(params.omega_f, params.dt)
        require_finite_derived(params, self._c, self._g)

    def _initial_state(self) -> PIDState:
        return PIDState()

    def step(self, F_r: Any, F: Any) -> Any:
        """One sample: force setpoint ``F_r`` and measured force ``F`` in, ``x_f`` out."""
        e = force_error(F_r, F)
        s, p = self.state, self.params
        if s.steps:
            s.integral += self._h * (e + s.e)
            s.e_f = self._c * s.e_f + self._g * (e + s.e)
        else:
            s.e_f = e
        s.e_dot = p.omega_f * (e - s.e_f)
        s.e = e
        s.steps += 1
        s.x_f = p.k_p * e + p.k_i * s.integral + p.k_d * s.e_dot
        return finite_output(s.x_f, self)


@dataclass(frozen=True, slots=True)
class AdaptivePIParams:
    """Adaptive PI force compensator (27), (31): ``k_p = k_p0 + alpha e^2``.

    Stability for every gain history (29): ``0 < k_i < a (k_p0 + b'/(b k_e))``.
    Units: ``dt`` s, ``k_p0`` in/lb, ``k_i`` in/(lb s), ``alpha`` in/lb^3 (or SI).
    """

    dt: float
    k_p0: float
    k_i: float
    alpha: float

    def __post_init__(self) -> None:
        check_params(self, positive=("dt", "k_i"), nonnegative=("k_p0", "alpha"))

    def linearise(self, axis: ServoAxisParams, k_e: float) -> Linearisation:
        """Frozen at ``k_p = k_p0``, the gain of the settled loop, as (29) assumes."""
        fraction = pid_fraction(self.k_p0, self.k_i, 0.0, 1.0)
        return Linearisation(*fraction, "admittance", "frozen at k_p = k_p0 (29)")

    def conditions(self, axis: ServoAxisParams, k_e: float) -> list[Condition]:
        """(29) and (26) at ``k_p0``."""
        return [
            condition_29(axis, k_e, self.k_p0, self.k_i),
            condition_26(axis, self.k_p0, self.k_i),
        ]


def condition_29(axis: ServoAxisParams, k_e: float, k_p0: float, k_i: float) -> Condition:
    """(29), the adaptive PI for every gain history: ``0 < k_i < a (k_p0 + b'/(b k_e))``."""
    c = condition_25(axis, k_e, k_p0, k_i)
    return Condition("(29)", "0 < k_i < a (k_p0 + b'/(b k_e))", c.margin, c.holds)


@dataclass(slots=True)
class AdaptivePIState:
    steps: int = 0  # samples taken since reset
    e: Any = 0.0
    integral: Any = 0.0
    k_p: Any = 0.0
    x_f: Any = 0.0


class AdaptivePI(Compensator):
    """Adaptive PI: ``x_f = (k_p0 + alpha e^2) e + k_i ∫e dt`` (27), (31), (71).

    No force rate is needed. The mechanical analogue (32) is a nonlinear spring
    ``1/k_p`` in series with a damper ``1/k_i``.

    >>> c = AdaptivePI(AdaptivePIParams(dt=0.001, k_p0=0.004, k_i=0.1, alpha=1e-4))
    >>> round(c.step(10.0, 0.0), 6), round(c.state.k_p, 6)
    (0.14, 0.014)
    """

    mode = "admittance"
    inputs = ("F_r", "F")
    signal_names = ("e", "k_p", "x_f")
    gains = ("k_p",)
    integrals = ("integral",)

    def __init__(self, params: AdaptivePIParams) -> None:
        super().__init__(params)
        self._h = params.dt / 2.0

    def _initial_state(self) -> AdaptivePIState:
        return AdaptivePIState(k_p=self.params.k_p0)

    def step(self, F_r: Any, F: Any) -> Any:
        """One sample: force setpoint ``F_r`` and measured force ``F`` in, ``x_f`` out."""
        e = force_error(F_r, F)
        s, p = self.state, self.params
        if s.steps:
            s.integral += self._h * (e + s.e)
        s.e = e
        s.steps += 1
        s.k_p = p.k_p0 + p.alpha * e * e
        s.x_f = s.k_p * e + p.k_i * s.integral
        return finite_output(s.x_f, self)
