"""Implicit force control with adaptive compliance (Sections 5.2 and 5.3).

Compliance mode (``x_c = x_r - x_f``). Both compensators are the lag-plus-feedforward
law (70) with time-varying gains; neither needs the force rate. docs/equations.md §3.3-3.4.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from .._numeric import (
    as_number,
    check_params,
    finite_output,
    lowpass_coefficients,
    namespace,
    require_finite,
    require_finite_derived,
)
from .adaptive_pid import leaky_integral
from .compliance import ForceFilterCompensator, lead_lag_output
from .linear import (
    AnalysisError,
    Condition,
    Linearisation,
    beta_max,
    lead_lag_conditions,
    lead_lag_fraction,
    make_condition,
)

if TYPE_CHECKING:
    from ..models import ServoAxisParams

__all__ = [
    "MRACParams",
    "MRACompliance",
    "StabilityBeta",
    "StabilityBetaParams",
    "TargetModel",
]


class TargetModel:
    """The user's target interaction dynamics (62)-(63), sampled by the trapezoidal rule.

    ``(tau_m/k_m) F_m' + F_m/k_m = k_d x_r' + k_s x_r``, i.e.
    ``F_m = k_m (k_d s + k_s)/(tau_m s + 1) x_r``, realised as
    ``F_m = (k_m k_d/tau_m) x_r + z`` with ``tau_m z' + z = k_m (k_s - k_d/tau_m) x_r``.
    It starts at rest, so a reference present at the first sample is a step at
    ``t = 0``: ``F_m(0) = k_m k_d x_r(0)/tau_m`` (2.5 lb in Section 6.2).

    >>> m = TargetModel(tau_m=0.2, k_m=50.0, k_d=0.05, k_s=1.0, dt=0.001)
    >>> F_m = m.response([0.2] * 3001)
    >>> round(float(F_m[0]), 6), round(float(F_m[-1]), 4)
    (2.5, 10.0)
    """

    def __init__(self, tau_m: Any, k_m: Any, k_d: Any, k_s: Any, dt: float) -> None:
        h = dt / 2.0
        with np.errstate(over="ignore", invalid="ignore"):
            self.d0 = as_number(k_m * k_d / tau_m)
            self._c = as_number((tau_m - h) / (tau_m + h))
            self._g = as_number(h * k_m * (k_s - k_d / tau_m) / (tau_m + h))

    def advance(self, z: Any, x_r_prev: Any, x_r: Any) -> Any:
        """The state ``z`` one sample later, for references ``x_r_prev`` then ``x_r``."""
        return self._c * z + self._g * (x_r + x_r_prev)

    def response(self, x_r: Any) -> np.ndarray:
        """``F_m`` over a whole reference sequence, from rest."""
        x = np.asarray(x_r, dtype=float)
        z = np.zeros_like(x)
        for k in range(1, len(x)):
            z[k] = self.advance(z[k - 1], x[k - 1], x[k])
        return self.d0 * x + z


@dataclass(frozen=True, slots=True)
class StabilityBetaParams:
    """Stability-based adaptive ``beta`` (Section 5.2, Appendix III).

    ``beta(F) = beta0 + gamma (1 - exp((F_m - F)/tau))``: ``beta`` rises when the force
    exceeds the static target ``F_m = k_m x_ss`` (52) and falls below it. Sufficient
    stability (55): ``beta_m < alpha (a + k_s/k_d)``; conservative (56):
    ``beta_m/alpha < k_s/k_d``, with ``beta_m`` from :meth:`beta_m` (54).
    Units: ``dt`` s, ``k_d`` s, ``k_s`` 1, ``alpha`` in s/lb, ``beta0`` and ``gamma``
    in/lb, ``tau`` and ``F_m`` lb.
    """

    dt: float
    k_d: float
    k_s: float
    alpha: float
    beta0: float
    gamma: float
    tau: float
    F_m: float

    def __post_init__(self) -> None:
        check_params(self, positive=("dt", "k_d", "tau"), nonnegative=("k_s", "gamma"))
        with np.errstate(over="ignore"):
            require_finite_derived(self, self.beta_m())

    def beta_m(self) -> Any:
        """Bound (54), (100): ``beta + F dbeta/dF <= beta0 + gamma (1 + exp(F_m/tau - 2))``."""
        return as_number(
            self.beta0 + self.gamma * (1.0 + np.exp(np.asarray(self.F_m) / self.tau - 2.0))
        )

    def linearise(self, axis: ServoAxisParams, k_e: float) -> Linearisation:
        """(70) linearised about its rest at ``F = F_m`` (``F^ = F_m/k_s``): with
        ``beta' = dbeta/dF = gamma/tau`` there, ``alpha + k_d F_m beta'/k_s`` in place of
        ``alpha`` and ``beta0 + F_m beta'`` (the ``beta + F dbeta/dF`` of (51)) in place of
        ``beta``. ``tests/bite_test.py`` checks both against the law's own small-signal
        gains."""
        if self.k_s <= 0:
            raise AnalysisError("stability-beta: the linearisation about F_m needs k_s > 0")
        slope = self.gamma / self.tau  # dbeta/dF at F = F_m
        alpha = self.alpha + self.k_d * self.F_m * slope / self.k_s
        beta = self.beta0 + self.F_m * slope
        note = f"linearised about F = F_m: alpha_eff = {alpha:.6g}, beta_eff = {beta:.6g}"
        fraction = lead_lag_fraction(alpha, beta, self.k_d, self.k_s)
        return Linearisation(*fraction, "compliance", note)

    def conditions(self, axis: ServoAxisParams, k_e: float) -> list[Condition]:
        """(51) with the bound (54), (55) and (56)."""
        b_m = float(self.beta_m())
        return [
            make_condition(
                "(51)",
                "beta + F dbeta/dF <= beta_m < beta_max",
                beta_max(axis, k_e, self.k_d, self.k_s, self.alpha) - b_m,
            ),
            make_condition(
                "(55)",
                "beta_m < alpha (a + k_s/k_d)",
                self.alpha * (axis.a + self.k_s / self.k_d) - b_m,
            ),
            make_condition(
                "(56)", "beta_m/alpha < k_s/k_d", self.alpha * self.k_s / self.k_d - b_m
            ),
        ]


@dataclass(slots=True)
class StabilityBetaState:
    steps: int = 0  # samples taken since reset
    F: Any = 0.0
    F_hat: Any = 0.0
    beta: Any = 0.0
    x_f: Any = 0.0


class StabilityBeta(ForceFilterCompensator):
    """Lag-plus-feedforward compliance (70) with the force-dependent ``beta(F)`` of (53).

    >>> p = StabilityBetaParams(dt=0.001, k_d=0.05, k_s=1.0, alpha=0.002, beta0=0.0101,
    ...                         gamma=0.012, tau=5.0, F_m=10.0)
    >>> c = StabilityBeta(p)
    >>> _ = c.step(10.0)
    >>> c.state.beta == p.beta0  # at F = F_m, beta = beta0
    True
    """

    inputs = ("F",)
    signal_names = ("beta", "F_hat", "x_f")
    gains = ("beta",)

    def _initial_state(self) -> StabilityBetaState:
        return StabilityBetaState(beta=self.params.beta0)

    def step(self, F: Any) -> Any:
        """One sample: measured force ``F`` in, ``x_f`` out."""
        require_finite(F, "force F")
        s, p = self.state, self.params
        F_hat = self._filter(F)
        s.steps += 1
        u = (p.F_m - F) / p.tau
        if u.__class__ is float:
            grow = math.exp(u) if u < 709.0 else math.inf  # beyond: beta -> -inf, refused
        else:
            with np.errstate(over="ignore"):
                grow = namespace(u).exp(u)
        s.beta = p.beta0 + p.gamma * (1.0 - grow)
        s.x_f = lead_lag_output(p.alpha, s.beta, p.k_d, p.k_s, F, F_hat)
        return finite_output(s.x_f, self)


@dataclass(frozen=True, slots=True, kw_only=True)
class MRACParams:
    """Model-reference adaptive compliance (Section 5.3, Appendix IV).

    Target dynamics (62)-(63): ``(tau_m/k_m) F_m' + F_m/k_m = k_d x_r' + k_s x_r``.
    Adaptation (67)-(68) with ``e = F - F_m``::

        alpha = alpha0 + gamma1  ∫e F' dt + gamma2  e F' - sigma1 ∫alpha dt
        beta  = beta0  + lambda1 ∫e F  dt + lambda2 e F  - sigma2 ∫beta  dt

    ``alpha_form="by-parts"`` (default) evaluates ``∫e F' dt`` by (69), which needs no
    force rate; ``"integral"`` integrates ``e F'`` with ``F'`` the derivative of ``F``
    low-passed at ``omega_f`` rad/s (also used for ``gamma2 > 0``). While ``F`` is
    continuous the two agree only to within the filter's lag (paper-6.2, adapted part of
    ``alpha`` at 2.4 s: -4.4e-8 by parts; +2.8e-7, -1.1e-8 and -4.0e-8 by the integral
    form at ``omega_f`` = 100, 1000 and 10,000 rad/s). Where ``F`` jumps, the filtered rate
    spreads the jump over about ``1/omega_f`` while ``e`` is already at its value after
    it, so the integral form counts the jump with the error after it: about twice the
    by-parts (midpoint) count, 2.3 times at the drop of paper-6.2 for every ``omega_f``.
    Units: ``dt`` and ``tau_m`` s, ``k_m`` lb/in, ``k_d`` s, ``k_s`` 1, ``alpha`` in s/lb,
    ``beta`` in/lb, ``omega_f`` rad/s; the rates make ``alpha`` and ``beta`` so from
    ``∫e F' dt`` and ``∫e F dt`` (lb^2 and lb^2 s).
    """

    dt: float
    tau_m: float
    k_m: float
    k_d: float
    k_s: float
    alpha0: float
    beta0: float
    gamma1: float
    lambda1: float
    gamma2: float = 0.0
    lambda2: float = 0.0
    sigma1: float = 0.0
    sigma2: float = 0.0
    alpha_form: Literal["by-parts", "integral"] = "by-parts"
    omega_f: float = 100.0

    def __post_init__(self) -> None:
        check_params(
            self,
            positive=("dt", "tau_m", "k_m", "k_d", "omega_f"),
            nonnegative=("k_s", "gamma1", "gamma2", "lambda1", "lambda2", "sigma1", "sigma2"),
        )
        if self.alpha_form not in ("by-parts", "integral"):
            raise ValueError(
                f"MRACParams.alpha_form must be 'by-parts' or 'integral', got {self.alpha_form!r}"
            )

    def matched_gains(self, axis: ServoAxisParams, k_e: float) -> tuple[float, float]:
        """``(alpha*, beta*)`` that make the reduced model (58)-(61) equal the target (62).

        ``alpha* = tau_m/k_m - (a k_s + b' k_d)/(b k_e)``, ``beta* = k_s/k_m - b' k_s/(b k_e)``
        (from (47) with the target's ``k_s``): what the adaptation converges to on ``k_e``.
        """
        bp, b, a = axis.b_prime(k_e), axis.b, axis.a
        alpha = self.tau_m / self.k_m - (a * self.k_s + bp * self.k_d) / (b * k_e)
        beta = self.k_s / self.k_m - bp * self.k_s / (b * k_e)
        return float(alpha), float(beta)

    def linearise(self, axis: ServoAxisParams, k_e: float) -> Linearisation:
        """At ``alpha = alpha0`` and the ``beta`` matched to the target on ``k_e``: its steady
        state in Section 6.2, where ``beta`` settles at (47) and ``alpha`` barely moves."""
        beta = self.matched_gains(axis, k_e)[1]
        note = f"alpha = alpha0 = {self.alpha0:.6g}, beta matched on k_e = {k_e:g}: {beta:.6g}"
        return Linearisation(
            *lead_lag_fraction(self.alpha0, beta, self.k_d, self.k_s), "compliance", note
        )

    def conditions(self, axis: ServoAxisParams, k_e: float) -> list[Condition]:
        """The lag-plus-feedforward conditions at ``alpha0`` and the matched ``beta``."""
        beta = self.matched_gains(axis, k_e)[1]
        return lead_lag_conditions(axis, k_e, self.k_d, self.k_s, self.alpha0, beta)


@dataclass(slots=True)
class MRACState:
    steps: int = 0  # samples taken since reset
    F: Any = 0.0  # last force sample
    F_hat: Any = 0.0  # F / (k_d s + k_s)
    x_r: Any = 0.0  # last reference
    z: Any = 0.0  # target model state (TargetModel)
    F_m: Any = 0.0  # target force (62)
    e: Any = 0.0  # F - F_m
    eF: Any = 0.0
    int_eF: Any = 0.0  # ∫e F dt
    int_eFdot: Any = 0.0  # ∫e F' dt
    S: Any = 0.0  # ∫F F_m' dt (by-parts form)
    C0: Any = 0.0  # F(0)^2/2 - F_m(0) F(0)
    F_f: Any = 0.0  # low-passed F (integral form, gamma2)
    F_dot: Any = 0.0
    eFdot: Any = 0.0
    alpha: Any = 0.0
    beta: Any = 0.0
    int_alpha: Any = 0.0
    int_beta: Any = 0.0
    x_f: Any = 0.0


class MRACompliance(ForceFilterCompensator):
    """Model-reference adaptive lag-plus-feedforward compliance (67)-(70).

    ``step(F, x_r)`` takes the measured force and the reference penetration ``x_r``
    (the reference position measured from the nominal surface, which the target
    model (62) relates to ``F_m``). The target model starts at rest, so a reference
    present at the first sample acts as a step at ``t = 0``:
    ``F_m(0) = k_m k_d x_r(0) / tau_m``.
    """

    inputs = ("F", "x_r")
    signal_names = ("F_m", "e", "alpha", "beta", "F_hat", "x_f")
    gains = ("alpha", "beta")
    integrals = ("int_eF", "int_eFdot", "S", "int_alpha", "int_beta")

    def __init__(self, params: MRACParams) -> None:
        super().__init__(params)
        p = params
        self._h = p.dt / 2.0
        self.target = TargetModel(p.tau_m, p.k_m, p.k_d, p.k_s, p.dt)
        self._by_parts = p.alpha_form == "by-parts"
        self._need_rate = not self._by_parts or bool(np.any(np.asarray(p.gamma2) != 0))
        self._rc, self._rg = lowpass_coefficients(p.omega_f, p.dt)
        target = self.target
        require_finite_derived(p, self._rc, self._rg, target.d0, target._c, target._g)

    def _initial_state(self) -> MRACState:
        p = self.params
        return MRACState(alpha=p.alpha0, beta=p.beta0)

    def step(self, F: Any, x_r: Any) -> Any:
        """One sample: measured force ``F`` and reference penetration ``x_r`` in."""
        require_finite(F, "force F")
        require_finite(x_r, "reference x_r")
        s, p = self.state, self.params
        started = s.steps > 0
        h = self._h if started else 0.0
        F_prev, F_m_prev = s.F, s.F_m
        if started:
            s.z = self.target.advance(s.z, s.x_r, x_r)
        s.x_r = x_r
        s.F_m = F_m = self.target.d0 * x_r + s.z
        e = F - F_m
        eF = e * F
        s.int_eF += h * (eF + s.eF)
        if self._need_rate:
            s.F_f = self._rc * s.F_f + self._rg * (F + F_prev) if started else F
            s.F_dot = p.omega_f * (F - s.F_f)
        if self._by_parts:  # (69)
            if started:
                s.S += 0.5 * (F_m - F_m_prev) * (F + F_prev)
            else:
                s.C0 = 0.5 * F * F - F_m * F
            s.int_eFdot = 0.5 * F * F - F_m * F + s.S - s.C0
        else:
            eFdot = e * s.F_dot
            s.int_eFdot += h * (eFdot + s.eFdot)
            s.eFdot = eFdot
        F_hat = self._filter(F)
        s.e, s.eF = e, eF
        s.steps += 1
        base_alpha = p.alpha0 + p.gamma1 * s.int_eFdot + p.gamma2 * e * s.F_dot
        base_beta = p.beta0 + p.lambda1 * s.int_eF + p.lambda2 * eF
        s.alpha, s.int_alpha = leaky_integral(base_alpha, p.sigma1, h, s.int_alpha, s.alpha)
        s.beta, s.int_beta = leaky_integral(base_beta, p.sigma2, h, s.int_beta, s.beta)
        s.x_f = lead_lag_output(s.alpha, s.beta, p.k_d, p.k_s, F, F_hat)
        return finite_output(s.x_f, self)
