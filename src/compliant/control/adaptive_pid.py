"""Adaptive PID force compensator by model-reference adaptive control (15)-(20).

Admittance mode (``e = F_r - F``, ``x_c = x_r + x_f``). docs/equations.md §2.1-2.2.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
import scipy.linalg

from .._numeric import (
    check_params,
    finite_output,
    force_error,
    lowpass_coefficients,
    require_finite,
    require_finite_derived,
)
from .base import Compensator
from .linear import Condition, Linearisation, pid_fraction

if TYPE_CHECKING:
    from ..models import ServoAxisParams

__all__ = [
    "AdaptivePID",
    "AdaptivePIDParams",
    "AdaptivePIDVelocity",
    "AdaptivePIDVelocityParams",
    "leaky_integral",
    "lyapunov_weights",
]


def lyapunov_weights(
    zeta: float, omega: float, Q: tuple[float, float] = (1.0, 1.0)
) -> tuple[float, float]:
    """Weights ``(w_p, w_d) = (p2, p3)`` of the reference model's Lyapunov matrix (81).

    ``P A_m + A_m^T P = -Q`` with ``A_m = [[0, 1], [-omega^2, -2 zeta omega]]`` (17) and
    ``Q = diag(Q)``.

    >>> w_p, w_d = lyapunov_weights(1.0, 10.0)
    >>> round(w_p, 6), round(w_d, 6)
    (0.005, 0.02525)
    >>> tuple(round(w, 6) for w in lyapunov_weights(1.0, 10.0, (20.0, 1.0)))
    (0.1, 0.03)
    """
    A_m = np.array([[0.0, 1.0], [-omega * omega, -2.0 * zeta * omega]])
    P = scipy.linalg.solve_continuous_lyapunov(A_m.T, -np.diag(Q))
    return float(P[0, 1]), float(P[1, 1])


def leaky_integral(
    base: Any, sigma: Any, h: float, integral: Any, previous: Any
) -> tuple[Any, Any]:
    """Solve ``y = base - sigma ∫y dt`` for this sample with trapezoidal ``∫``.

    ``∫y dt = integral + h (y + previous)`` with ``h = dt/2`` (``h = 0`` on the first
    sample). Returns ``(y, ∫y dt)``. This is the sigma-modification (leakage) of (20),
    (67) and (68), solved exactly rather than lagged by a sample.
    """
    y = (base - sigma * (integral + h * previous)) / (1.0 + sigma * h)
    return y, integral + h * (y + previous)


@dataclass(frozen=True, slots=True, kw_only=True)
class AdaptivePIDParams:
    """Parameters of the adaptive PID compensator (15)-(18).

    ``error="model"`` (default) drives the adaptation with the model-following error
    ``E = e - e_m`` of Appendix I, where ``e_m`` obeys the reference model (17) started
    from the first error sample; ``error="plain"`` uses ``e`` itself as (18) prints it.
    The default is the model form because the printed form stalls with ``Q = I``: its
    ``∫q`` holds ``w_d (e - e(0))``, a constant ``-alpha1 w_d e(0)`` in ``g`` that takes
    ``∫e >= (w_d/w_p) e(0)`` to work off (docs/equations.md §2.1).

    ``(w_p, w_d)`` are computed from ``(zeta, omega, Q)`` by (81) unless both are given.
    ``omega_f`` is the cut-off (rad/s) of the first-order filter whose derivative is ``e'``.
    Units: ``dt`` s; ``g0`` in, ``k_p0`` in/lb, ``k_d0`` in s/lb; ``omega`` rad/s; the
    adaptation rates make ``g``, ``k_p``, ``k_d`` those units from ``q`` (lb/s weighted).
    """

    dt: float
    alpha1: float
    alpha2: float
    beta1: float
    beta2: float
    gamma1: float
    gamma2: float
    g0: float = 0.0
    k_p0: float = 0.0
    k_d0: float = 0.0
    zeta: float = 1.0
    omega: float = 10.0
    Q: tuple[float, float] = (1.0, 1.0)
    w_p: float | None = None
    w_d: float | None = None
    omega_f: float = 100.0
    error: Literal["model", "plain"] = "model"

    def __post_init__(self) -> None:
        check_params(
            self,
            positive=("dt", "zeta", "omega", "omega_f"),
            nonnegative=("alpha1", "alpha2", "beta1", "beta2", "gamma1", "gamma2"),
        )
        if self.error not in ("model", "plain"):
            raise ValueError(
                f"AdaptivePIDParams.error must be 'model' or 'plain', got {self.error!r}"
            )
        if len(self.Q) != 2 or not all(np.isfinite(q) and q > 0 for q in self.Q):
            raise ValueError(f"AdaptivePIDParams.Q must be two finite numbers > 0, got {self.Q!r}")
        if (self.w_p is None) != (self.w_d is None):
            raise ValueError("AdaptivePIDParams.w_p and w_d must be given together or not at all")
        for name in ("w_p", "w_d"):
            w = getattr(self, name)
            if w is not None and not (np.isfinite(w) and w > 0):
                raise ValueError(f"AdaptivePIDParams.{name} must be finite and > 0, got {w!r}")

    def weights(self) -> tuple[float, float]:
        """``(w_p, w_d)``: as given, or from the Lyapunov equation (81)."""
        if self.w_p is not None and self.w_d is not None:
            return self.w_p, self.w_d
        return lyapunov_weights(self.zeta, self.omega, self.Q)

    def linearise(self, axis: ServoAxisParams, k_e: float) -> Linearisation:
        """Frozen at the initial gains through the decomposition (19); the reference model
        is an exogenous signal and does not enter the loop."""
        w_p, w_d = self.weights()
        fraction = pid_fraction(
            self.alpha2 * w_p + self.k_p0,
            self.alpha1 * w_p,
            self.alpha2 * w_d + self.k_d0,
            self.omega_f,
            k_f=self.alpha1 * w_d,
        )
        return Linearisation(
            *fraction, "admittance", "frozen at the initial gains, decomposition (19)"
        )

    def conditions(self, axis: ServoAxisParams, k_e: float) -> list[Condition]:
        """The paper states none for the adaptive PID (its argument is Lyapunov's, (81))."""
        return []


@dataclass(slots=True)
class AdaptivePIDState:
    steps: int = 0  # samples taken since reset
    e: Any = 0.0  # force error
    e_f: Any = 0.0  # low-passed error (its derivative is e_dot)
    e_dot: Any = 0.0
    e_m: Any = 0.0  # reference-model error (17); stays 0 in the plain form
    e_m_dot: Any = 0.0
    q: Any = 0.0  # w_p E + w_d E'
    qe: Any = 0.0
    qd: Any = 0.0
    int_q: Any = 0.0
    int_qe: Any = 0.0
    int_qd: Any = 0.0
    g: Any = 0.0
    k_p: Any = 0.0
    k_d: Any = 0.0
    x_f: Any = 0.0


class AdaptivePID(Compensator):
    """Adaptive PID force compensator (15), (18): ``x_f = g + k_p e + k_d e'``.

    ::

        q   = w_p E + w_d E'
        g   = g(0)   + alpha1 ∫q dt    + alpha2 q
        k_p = k_p(0) + beta1  ∫q e dt  + beta2  q e
        k_d = k_d(0) + gamma1 ∫q e' dt + gamma2 q e'

    With the plain error it decomposes sample by sample as (19):
    ``x_f = g(0) - alpha1 w_d e(0) + (alpha1 w_d) e_f + (alpha2 w_p + k_p) e
    + alpha1 w_p ∫e dt + (alpha2 w_d + k_d) e'``, ``e_f`` the filtered error.
    """

    mode = "admittance"
    inputs = ("F_r", "F")
    signal_names = ("e", "e_m", "g", "k_p", "k_d", "x_f")
    gains = ("g", "k_p", "k_d")
    integrals = ("int_q", "int_qe", "int_qd")

    def __init__(self, params: AdaptivePIDParams) -> None:
        super().__init__(params)
        self.w_p, self.w_d = params.weights()
        self._h = params.dt / 2.0
        self._c, self._gf = lowpass_coefficients(params.omega_f, params.dt)
        model = params.error == "model"
        self._model = 1.0 if model else 0.0
        with np.errstate(over="ignore", invalid="ignore"):
            A_m = np.array([[0.0, 1.0], [-(params.omega**2), -2.0 * params.zeta * params.omega]])
            finite = bool(np.all(np.isfinite(A_m)))
            Phi = scipy.linalg.expm(A_m * params.dt) * self._model if finite else A_m
        require_finite_derived(params, self._c, self._gf, Phi, self.w_p, self.w_d)
        self._Phi = tuple(float(v) for v in Phi.ravel())

    def _initial_state(self) -> AdaptivePIDState:
        p = self.params
        return AdaptivePIDState(g=p.g0, k_p=p.k_p0, k_d=p.k_d0)

    def step(self, F_r: Any, F: Any) -> Any:
        """One sample: force setpoint ``F_r`` and measured force ``F`` in, ``x_f`` out."""
        e = force_error(F_r, F)
        s, p = self.state, self.params
        if s.steps:
            h = self._h
            s.e_f = self._c * s.e_f + self._gf * (e + s.e)
            p00, p01, p10, p11 = self._Phi
            s.e_m, s.e_m_dot = p00 * s.e_m + p01 * s.e_m_dot, p10 * s.e_m + p11 * s.e_m_dot
        else:
            h = 0.0
            s.e_f = e
            s.e_m = self._model * e
        s.e_dot = e_dot = p.omega_f * (e - s.e_f)
        q = self.w_p * (e - s.e_m) + self.w_d * (e_dot - s.e_m_dot)
        qe, qd = q * e, q * e_dot
        s.int_q += h * (q + s.q)
        s.int_qe += h * (qe + s.qe)
        s.int_qd += h * (qd + s.qd)
        s.e, s.q, s.qe, s.qd = e, q, qe, qd
        s.steps += 1
        s.g = p.g0 + p.alpha1 * s.int_q + p.alpha2 * q
        s.k_p = p.k_p0 + p.beta1 * s.int_qe + p.beta2 * qe
        s.k_d = p.k_d0 + p.gamma1 * s.int_qd + p.gamma2 * qd
        s.x_f = s.g + s.k_p * e + s.k_d * e_dot
        return finite_output(s.x_f, self)


@dataclass(frozen=True, slots=True, kw_only=True)
class AdaptivePIDVelocityParams:
    """Velocity form of the adaptive PID with sigma-modification (20), docs/equations.md §2.2.

    ``w_v = k_e w_d``, ``k_v = k_e k_d`` and ``lambda_i = gamma_i k_e^2`` absorb the
    unknown environment stiffness; the ``sigma_i`` are the leakage rates (1/s).
    Units: ``dt`` s; ``g0`` in, ``k_p0`` in/lb, ``k_v0`` s (in per in/s of velocity).
    """

    dt: float
    w_p: float
    w_v: float
    alpha1: float
    alpha2: float
    beta1: float
    beta2: float
    lambda1: float
    lambda2: float
    sigma1: float = 0.0
    sigma2: float = 0.0
    sigma3: float = 0.0
    g0: float = 0.0
    k_p0: float = 0.0
    k_v0: float = 0.0

    def __post_init__(self) -> None:
        check_params(
            self,
            positive=("dt", "w_p", "w_v"),
            nonnegative=(
                "alpha1",
                "alpha2",
                "beta1",
                "beta2",
                "lambda1",
                "lambda2",
                "sigma1",
                "sigma2",
                "sigma3",
            ),
        )


@dataclass(slots=True)
class AdaptivePIDVelocityState:
    steps: int = 0  # samples taken since reset
    e: Any = 0.0
    q: Any = 0.0
    qe: Any = 0.0
    qv: Any = 0.0
    int_q: Any = 0.0
    int_qe: Any = 0.0
    int_qv: Any = 0.0
    g: Any = 0.0
    k_p: Any = 0.0
    k_v: Any = 0.0
    int_g: Any = 0.0
    int_k_p: Any = 0.0
    int_k_v: Any = 0.0
    x_f: Any = 0.0


class AdaptivePIDVelocity(Compensator):
    """Adaptive PID in velocity form with sigma-modification (20).

    With ``F_r`` constant, ``e' = -k_e x'``, so the measured end-effector velocity ``v``
    replaces the force rate::

        q   = w_p e - w_v v
        g   = g(0)   + alpha1  ∫q dt    + alpha2  q    - sigma1 ∫g dt
        k_p = k_p(0) + beta1   ∫q e dt  + beta2   q e  - sigma2 ∫k_p dt
        k_v = k_v(0) - lambda1 ∫q v dt  - lambda2 q v  - sigma3 ∫k_v dt
        x_f = g + k_p e - k_v v
    """

    mode = "admittance"
    inputs = ("F_r", "F", "v")
    signal_names = ("e", "g", "k_p", "k_v", "x_f")
    gains = ("g", "k_p", "k_v")
    integrals = ("int_q", "int_qe", "int_qv", "int_g", "int_k_p", "int_k_v")

    def __init__(self, params: AdaptivePIDVelocityParams) -> None:
        super().__init__(params)
        self._h = params.dt / 2.0

    def _initial_state(self) -> AdaptivePIDVelocityState:
        p = self.params
        return AdaptivePIDVelocityState(g=p.g0, k_p=p.k_p0, k_v=p.k_v0)

    def step(self, F_r: Any, F: Any, v: Any) -> Any:
        """One sample: setpoint ``F_r``, measured force ``F`` and velocity ``v`` in."""
        e = force_error(F_r, F)
        require_finite(v, "velocity v")
        s, p = self.state, self.params
        h = self._h if s.steps else 0.0
        q = p.w_p * e - p.w_v * v
        qe, qv = q * e, q * v
        s.int_q += h * (q + s.q)
        s.int_qe += h * (qe + s.qe)
        s.int_qv += h * (qv + s.qv)
        s.e, s.q, s.qe, s.qv = e, q, qe, qv
        s.steps += 1
        base_g = p.g0 + p.alpha1 * s.int_q + p.alpha2 * q
        base_k_p = p.k_p0 + p.beta1 * s.int_qe + p.beta2 * qe
        base_k_v = p.k_v0 - p.lambda1 * s.int_qv - p.lambda2 * qv
        s.g, s.int_g = leaky_integral(base_g, p.sigma1, h, s.int_g, s.g)
        s.k_p, s.int_k_p = leaky_integral(base_k_p, p.sigma2, h, s.int_k_p, s.k_p)
        s.k_v, s.int_k_v = leaky_integral(base_k_v, p.sigma3, h, s.int_k_v, s.k_v)
        s.x_f = s.g + s.k_p * e - s.k_v * v
        return finite_output(s.x_f, self)
