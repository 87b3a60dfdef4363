"""Implicit force control with fixed compliance compensators (Section 5.1).

Compliance mode: no force setpoint; ``x_c = x_r - x_f`` with ``x_f = K(s) F``
(docs/equations.md §3). Discretised by the trapezoidal (Tustin) rule at ``dt``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .._numeric import (
    as_number,
    check_params,
    finite_output,
    first_order_coefficients,
    require_finite,
    require_finite_derived,
    static_gain,
)
from .base import Compensator
from .linear import Condition, Linearisation, lead_lag_conditions, lead_lag_fraction

if TYPE_CHECKING:
    from ..models import ServoAxisParams

__all__ = [
    "Impedance",
    "ImpedanceParams",
    "Lag",
    "LagFeedforward",
    "LagFeedforwardParams",
    "LagParams",
    "damping_control",
]


@dataclass(slots=True)
class FilterState:
    steps: int = 0  # samples taken since reset
    F: Any = 0.0
    F_hat: Any = 0.0
    x_f: Any = 0.0


class ForceFilterCompensator(Compensator):
    """A compliance compensator built on the low-pass ``F^ = F/(k_d s + k_s)`` of (70).

    Its state has fields ``steps`` (samples taken), ``F`` (last force) and ``F_hat``. The
    first sample seeds ``F^`` at its static value ``F/k_s`` (0 for ``k_s = 0``), so that
    activation in contact causes no jump.
    """

    mode = "compliance"

    def __init__(self, params: Any) -> None:
        super().__init__(params)
        self._fc, self._fg0, self._fg1 = first_order_coefficients(params.k_d, params.k_s, params.dt)
        self._fseed = static_gain(params.k_s)
        require_finite_derived(params, self._fc, self._fg0, self._fg1, self._fseed)

    def _initial_state(self) -> Any:
        return FilterState()

    def _filter(self, F: Any) -> Any:
        """Advance ``F^`` by one sample of ``F`` and return it (call before ``k += 1``)."""
        s = self.state
        if s.steps:
            s.F_hat = self._fc * s.F_hat + self._fg0 * F + self._fg1 * s.F
        else:
            s.F_hat = self._fseed * F
        s.F = F
        return s.F_hat


@dataclass(frozen=True, slots=True)
class LagParams:
    """Conventional lag compensator ``K(s) = 1/(k_d s + k_s)`` (33)-(34).

    ``k_d = 0`` is a pure spring (stiffness control); ``k_s = 0`` is Whitney's damping
    control. Root locus (Fig. 10): asymptotes at ±60°, unstable above some ``k_e``.
    Units: ``dt`` s, ``k_d`` lb s/in, ``k_s`` lb/in (``x_f`` in for ``F`` in lb).
    """

    dt: float
    k_d: float
    k_s: float

    def __post_init__(self) -> None:
        check_params(self, positive=("dt",), nonnegative=("k_d", "k_s"))
        if not np.all(np.asarray(self.k_d) + np.asarray(self.k_s) > 0):
            raise ValueError("LagParams.k_d and k_s must not both be 0")

    def linearise(self, axis: ServoAxisParams, k_e: float) -> Linearisation:
        """The law itself: ``1/(k_d s + k_s)``."""
        return Linearisation(
            np.array([1.0]), np.array([self.k_d, self.k_s]), "compliance", "lag (33)"
        )

    def conditions(self, axis: ServoAxisParams, k_e: float) -> list[Condition]:
        """None stated: the lag's limit in ``k_e`` is what the root locus (Fig. 10) gives."""
        return []


class Lag(ForceFilterCompensator):
    """Conventional lag compliance compensator: ``k_d x_f' + k_s x_f = F`` (34).

    >>> lag = Lag(LagParams(dt=0.001, k_d=0.0, k_s=0.02))  # a pure spring
    >>> lag.step(10.0)
    500.0
    """

    inputs = ("F",)
    signal_names = ("F_hat", "x_f")

    def step(self, F: Any) -> Any:
        """One sample: measured force ``F`` in, ``x_f`` out."""
        require_finite(F, "force F")
        s = self.state
        s.x_f = self._filter(F)
        s.steps += 1
        return finite_output(s.x_f, self)


def damping_control(dt: float, k_d: float) -> Lag:
    """Whitney's damping (accommodation) control ``k_d x_f' = F``: the lag with ``k_s = 0``."""
    return Lag(LagParams(dt=dt, k_d=k_d, k_s=0.0))


@dataclass(frozen=True, slots=True)
class LagFeedforwardParams:
    """Lag-plus-feedforward compensator (35): ``K(s) = (alpha s + beta)/(k_d s + k_s)``.

    ``alpha = k_f k_d``, ``beta = k_f k_s + k`` (see :meth:`from_feedforward`). ``beta``
    may be negative (positive force feedback, which the adaptive scheme reaches on soft
    surfaces). Routh (40): ``beta < beta_max``; sufficient for stiff environments (41):
    ``beta/alpha < a + k_s/k_d``. Units: ``dt`` s, ``k_d`` s, ``k_s`` 1 (dimensionless
    filter), ``alpha`` in s/lb, ``beta`` in/lb.
    """

    dt: float
    k_d: float
    k_s: float
    alpha: float
    beta: float

    def __post_init__(self) -> None:
        check_params(self, positive=("dt", "k_d"), nonnegative=("k_s",))

    def linearise(self, axis: ServoAxisParams, k_e: float) -> Linearisation:
        """The law itself, (35)."""
        fraction = lead_lag_fraction(self.alpha, self.beta, self.k_d, self.k_s)
        return Linearisation(*fraction, "compliance", "fixed gains (35)")

    def conditions(self, axis: ServoAxisParams, k_e: float) -> list[Condition]:
        """(40), the constant term of (38), (41) and (42)."""
        return lead_lag_conditions(axis, k_e, self.k_d, self.k_s, self.alpha, self.beta)

    @classmethod
    def from_feedforward(
        cls, dt: float, k_d: float, k_s: float, k_f: float, k: float
    ) -> LagFeedforwardParams:
        """From the feedforward gain ``k_f`` and lag gain ``k`` of (35)."""
        return cls(dt=dt, k_d=k_d, k_s=k_s, alpha=k_f * k_d, beta=k_f * k_s + k)


def lead_lag_output(alpha: Any, beta: Any, k_d: Any, k_s: Any, F: Any, F_hat: Any) -> Any:
    """Control law (70): ``x_f = (alpha/k_d) F + (beta - (k_s/k_d) alpha) F^``.

    For constant gains this is ``(alpha s + beta)/(k_d s + k_s)`` applied to ``F``.
    """
    return (alpha / k_d) * F + (beta - (k_s / k_d) * alpha) * F_hat


class LagFeedforward(ForceFilterCompensator):
    """Lag-plus-feedforward compliance compensator with constant gains (35), (49).

    ``k_d x_f' + k_s x_f = alpha F' + beta F``, realised as (70) so no force rate is used.
    """

    inputs = ("F",)
    signal_names = ("F_hat", "x_f")

    def step(self, F: Any) -> Any:
        """One sample: measured force ``F`` in, ``x_f`` out."""
        require_finite(F, "force F")
        s, p = self.state, self.params
        F_hat = self._filter(F)
        s.steps += 1
        s.x_f = lead_lag_output(p.alpha, p.beta, p.k_d, p.k_s, F, F_hat)
        return finite_output(s.x_f, self)


@dataclass(frozen=True, slots=True)
class ImpedanceParams:
    """Second-order impedance ``K(s) = 1/(m s^2 + d s + k)`` (Section 5.1, (74)).

    As a compliance compensator (``x_c = x_r - x_f``) this is classical position-based
    impedance control (74): target inertia ``m``, damping ``d`` and stiffness ``k``
    between the reference and the commanded position. Root locus (Fig. 10): asymptotes
    at ±45° and ±135°. Its ``x_r -> F`` dynamics depend on ``k_e`` (75).
    Units: ``dt`` s, ``m`` lb s^2/in, ``d`` lb s/in, ``k`` lb/in.
    """

    dt: float
    m: float
    d: float
    k: float

    def __post_init__(self) -> None:
        check_params(self, positive=("dt", "m"), nonnegative=("d", "k"))

    def linearise(self, axis: ServoAxisParams, k_e: float) -> Linearisation:
        """The law itself: ``1/(m s^2 + d s + k)``."""
        den = np.array([self.m, self.d, self.k])
        return Linearisation(np.array([1.0]), den, "compliance", "impedance (74)")

    def conditions(self, axis: ServoAxisParams, k_e: float) -> list[Condition]:
        """None stated (its asymptotes at ±45° and ±135°, Fig. 10, bound ``k_e``)."""
        return []


@dataclass(slots=True)
class ImpedanceState:
    steps: int = 0  # samples taken since reset
    F: Any = 0.0  # F_{k-1}
    F2: Any = 0.0  # F_{k-2}
    x_f: Any = 0.0
    x_f2: Any = 0.0  # x_f at k-2


class Impedance(Compensator):
    """Classical position-based impedance control (74): ``m x_f'' + d x_f' + k x_f = F``.

    Tustin discretisation: ``a0 y_k = u_k + 2 u_{k-1} + u_{k-2} - a1 y_{k-1} - a2 y_{k-2}``.
    The first sample seeds the filter at its static value ``F/k`` (at rest for ``k = 0``).
    """

    mode = "compliance"
    inputs = ("F",)
    signal_names = ("x_f",)

    def __init__(self, params: ImpedanceParams) -> None:
        super().__init__(params)
        m, d, k, T = params.m, params.d, params.k, params.dt
        with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
            a0 = 4.0 * m / T**2 + 2.0 * d / T + k
            self._b0 = as_number(1.0 / a0)
            self._a1 = as_number((2.0 * k - 8.0 * m / T**2) / a0)
            self._a2 = as_number((4.0 * m / T**2 - 2.0 * d / T + k) / a0)
        self._yseed = static_gain(k)
        require_finite_derived(params, self._b0, self._a1, self._a2, self._yseed)
        self._useed = as_number(np.asarray(k) > 0)

    def _initial_state(self) -> ImpedanceState:
        return ImpedanceState()

    def step(self, F: Any) -> Any:
        """One sample: measured force ``F`` in, ``x_f`` out."""
        require_finite(F, "force F")
        s = self.state
        if not s.steps:
            s.F = s.F2 = self._useed * F
            s.x_f = s.x_f2 = self._yseed * F
        x_f = self._b0 * (F + 2.0 * s.F + s.F2) - self._a1 * s.x_f - self._a2 * s.x_f2
        s.F2, s.F = s.F, F
        s.x_f2, s.x_f = s.x_f, x_f
        s.steps += 1
        return finite_output(x_f, self)
