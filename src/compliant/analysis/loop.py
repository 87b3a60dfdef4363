"""The axis in contact with a spring under a constant-gain compensator: polynomials and poles.

Plant (3)-(4): ``F/x_c = b k_e/(s^2 + a s + b')`` with ``b' = b + k_e/J_m`` (exact), or
``b' = b`` (``rigid=True``: the paper's analysis, a position loop infinitely stiffer than
the surface). Both modes close the loop the same way, ``x_c = x_r -/+ K(s) F``, so with
``K = N/D`` the characteristic polynomial is

    Delta(s) = D(s) (s^2 + a s + b') + b k_e N(s) = A(s) + k_e B(s)
    A = D (s^2 + a s + b),  B = D/J_m + b N   (B = b N when rigid)

linear in ``k_e``: the root locus over the stiffness is an ordinary root locus of
``B/A``. The sampled loop holds ``x_c`` over each period (zero-order hold on the servo)
and uses the compensator's own discretisation, the trapezoidal (Tustin) rule, which is
what :mod:`compliant.control` implements (checked in ``tests/compliance_test.py`` and
``tests/admittance_test.py``), with ``n`` samples of delay in the loop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.signal

from ..control import (
    AdaptivePIDParams,
    AdaptivePIParams,
    ImpedanceParams,
    LagFeedforwardParams,
    LagParams,
    MRACParams,
    PIDParams,
    StabilityBetaParams,
)
from ..models import ServoAxisParams

__all__ = [
    "AnalysisError",
    "Linearisation",
    "characteristic",
    "contact_polynomials",
    "linearise",
    "matched_gains",
    "poles",
    "sampled_loop_matrix",
    "sampled_poles",
]


class AnalysisError(ValueError):
    """An analysis that does not apply, or bad numbers given to one."""


@dataclass(frozen=True)
class Linearisation:
    """A compensator as a transfer function ``K(s) = num/den`` (highest power first)."""

    num: np.ndarray
    den: np.ndarray
    mode: str  # "admittance" or "compliance"
    note: str


def matched_gains(axis: ServoAxisParams, params: MRACParams, k_e: float) -> tuple[float, float]:
    """``(alpha*, beta*)`` that make the reduced model (58)-(61) equal the target (62).

    ``alpha* = tau_m/k_m - (a k_s + b' k_d)/(b k_e)`` and ``beta* = k_s/k_m - b' k_s/(b k_e)``
    (from (47) with the target's ``k_s``): what the MRAC adaptation converges to on ``k_e``.
    """
    bp, b, a = axis.b_prime(k_e), axis.b, axis.a
    p = params
    alpha = p.tau_m / p.k_m - (a * p.k_s + bp * p.k_d) / (b * k_e)
    beta = p.k_s / p.k_m - bp * p.k_s / (b * k_e)
    return float(alpha), float(beta)


def _lead_lag(alpha: float, beta: float, k_d: float, k_s: float) -> tuple[np.ndarray, np.ndarray]:
    return np.array([alpha, beta], dtype=float), np.array([k_d, k_s], dtype=float)


def _pid(
    k_p: float, k_i: float, k_d: float, omega_f: float, k_f: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """``k_p + k_i/s + k_d w s/(s + w) + k_f w/(s + w)`` as one fraction."""
    if k_d == 0.0 and k_f == 0.0:
        return (
            (np.array([k_p, k_i]), np.array([1.0, 0.0]))
            if k_i
            else (np.array([k_p]), np.array([1.0]))
        )
    w = omega_f
    num = np.polyadd(
        np.polyadd(np.polymul([k_p], [1.0, w, 0.0]), [k_i, k_i * w]),
        np.polyadd([k_d * w, 0.0, 0.0], [k_f * w, 0.0]),
    )
    return num, np.array([1.0, w, 0.0])


def linearise(params: object, axis: ServoAxisParams, k_e: float) -> Linearisation:
    """The compensator of ``params`` as a constant-gain transfer function.

    Adaptive compensators are frozen: the adaptive PI at ``k_p = k_p0`` (29); the
    adaptive PID at its initial gains through its decomposition (19) (the reference model
    is an exogenous signal and does not enter the loop); the stability-based ``beta`` as
    the linearisation of (70) about ``F = F_m`` (``alpha + k_d F_m beta'(F_m)/k_s`` in place
    of ``alpha``, ``beta(F_m) = beta0``); MRAC at ``alpha = alpha0`` and the ``beta`` matched
    to the target on ``k_e`` (:func:`matched_gains`): its steady state in Section 6.2, where
    ``beta`` settles at (47) and the slowly adapted ``alpha`` barely moves.
    """
    p = params
    if isinstance(p, PIDParams):
        return Linearisation(*_pid(p.k_p, p.k_i, p.k_d, p.omega_f), "admittance", "fixed gains")
    if isinstance(p, AdaptivePIParams):
        return Linearisation(
            *_pid(p.k_p0, p.k_i, 0.0, 1.0), "admittance", "frozen at k_p = k_p0 (29)"
        )
    if isinstance(p, AdaptivePIDParams):
        w_p, w_d = p.weights()
        num, den = _pid(
            p.alpha2 * w_p + p.k_p0,
            p.alpha1 * w_p,
            p.alpha2 * w_d + p.k_d0,
            p.omega_f,
            k_f=p.alpha1 * w_d,
        )
        return Linearisation(
            num, den, "admittance", "frozen at the initial gains, decomposition (19)"
        )
    if isinstance(p, LagParams):
        return Linearisation(np.array([1.0]), np.array([p.k_d, p.k_s]), "compliance", "lag (33)")
    if isinstance(p, ImpedanceParams):
        return Linearisation(
            np.array([1.0]), np.array([p.m, p.d, p.k]), "compliance", "impedance (74)"
        )
    if isinstance(p, LagFeedforwardParams):
        return Linearisation(
            *_lead_lag(p.alpha, p.beta, p.k_d, p.k_s), "compliance", "fixed gains (35)"
        )
    if isinstance(p, StabilityBetaParams):
        if p.k_s <= 0:
            raise AnalysisError("stability-beta: the linearisation about F_m needs k_s > 0")
        alpha = p.alpha + p.k_d * p.F_m * (p.gamma / p.tau) / p.k_s
        note = f"linearised about F = F_m: alpha_eff = {alpha:.6g}, beta = beta0"
        return Linearisation(*_lead_lag(alpha, p.beta0, p.k_d, p.k_s), "compliance", note)
    if isinstance(p, MRACParams):
        beta = matched_gains(axis, p, k_e)[1]
        note = f"alpha = alpha0 = {p.alpha0:.6g}, beta matched on k_e = {k_e:g}: {beta:.6g}"
        return Linearisation(*_lead_lag(p.alpha0, beta, p.k_d, p.k_s), "compliance", note)
    raise AnalysisError(f"no constant-gain analysis for {type(params).__name__}")


def contact_polynomials(
    axis: ServoAxisParams, K: Linearisation, *, rigid: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """``(A, B)`` with ``Delta(s) = A(s) + k_e B(s)`` (module docstring)."""
    A = np.polymul(K.den, [1.0, axis.a, axis.b])
    B = axis.b * K.num if rigid else np.polyadd(K.den / axis.J_m, axis.b * K.num)
    return A, B


def _check_k_e(k_e: float) -> None:
    if not (math.isfinite(k_e) and k_e > 0):
        raise AnalysisError(f"k_e must be finite and > 0, got {k_e!r}")


def characteristic(
    axis: ServoAxisParams, K: Linearisation, k_e: float, *, rigid: bool = False
) -> np.ndarray:
    """``Delta(s)`` at stiffness ``k_e`` (for the lag-plus-feedforward this is (38))."""
    _check_k_e(k_e)
    A, B = contact_polynomials(axis, K, rigid=rigid)
    return np.trim_zeros(np.polyadd(A, k_e * B), "f")


def poles(
    axis: ServoAxisParams, K: Linearisation, k_e: float, *, rigid: bool = False
) -> np.ndarray:
    """Closed-loop poles in continuous time."""
    return np.roots(characteristic(axis, K, k_e, rigid=rigid))


def _discrete_compensator(K: Linearisation, period: float) -> tuple[np.ndarray, ...]:
    """``(A, B, C, D)`` of ``K`` by the trapezoidal rule (Tustin), as the code runs it."""
    num = np.trim_zeros(np.asarray(K.num, dtype=float), "f")
    den = np.trim_zeros(np.asarray(K.den, dtype=float), "f")
    if len(den) == 1:  # a static gain
        return np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[num[-1] / den[0]]])
    A, B, C, D = scipy.signal.tf2ss(num, den)
    A, B, C, D, _ = scipy.signal.cont2discrete((A, B, C, D), period, "bilinear")
    return A, B, C, D


def sampled_loop_matrix(
    axis: ServoAxisParams,
    K: Linearisation,
    k_e: float,
    period: float,
    delay: int = 0,
    *,
    rigid: bool = False,
) -> np.ndarray:
    """State matrix of the sampled loop: servo with ZOH, Tustin compensator, ``delay`` samples.

    States: the axis ``(x - x_e, x')`` discretised exactly, the compensator's, and a shift
    register of ``delay`` past commands; ``F_k = k_e (x_k - x_e)`` is fed back at the
    sample it is measured (as :func:`compliant.sim.simulate` does), ``x_c = x_r - x_f``
    in effect for both modes (``e = F_r - F``).
    """
    _check_k_e(k_e)
    if not (math.isfinite(period) and period > 0):
        raise AnalysisError(f"period must be finite and > 0, got {period!r}")
    if not (isinstance(delay, int) and delay >= 0):
        raise AnalysisError(f"delay must be an integer >= 0, got {delay!r}")
    b_prime = axis.b if rigid else axis.b_prime(k_e)
    plant = (
        np.array([[0.0, 1.0], [-b_prime, -axis.a]]),
        np.array([[0.0], [axis.b]]),
        np.array([[k_e, 0.0]]),
        np.zeros((1, 1)),
    )
    Ap, Bp, Cp, _, _ = scipy.signal.cont2discrete(plant, period, "zoh")
    Ak, Bk, Ck, Dk = _discrete_compensator(K, period)
    n_p, n_k = Ap.shape[0], Ak.shape[0]
    n = n_p + n_k + delay
    M = np.zeros((n, n))
    # command y_k = Ck xi_k - Dk Cp x_k, applied now (delay 0) or after `delay` samples
    y = np.hstack([-Dk @ Cp, Ck, np.zeros((1, delay))])
    M[n_p : n_p + n_k, :n_p] = -Bk @ Cp
    M[n_p : n_p + n_k, n_p : n_p + n_k] = Ak
    M[:n_p, :n_p] = Ap
    if delay == 0:
        M[:n_p] += Bp @ y
    else:
        M[:n_p, n - 1] = Bp[:, 0]
        M[n_p + n_k] = y
        for i in range(1, delay):
            M[n_p + n_k + i, n_p + n_k + i - 1] = 1.0
    return M


def sampled_poles(
    axis: ServoAxisParams,
    K: Linearisation,
    k_e: float,
    period: float,
    delay: int = 0,
    *,
    rigid: bool = False,
) -> np.ndarray:
    """Eigenvalues (``z``-plane poles) of the sampled loop (:func:`sampled_loop_matrix`)."""
    return np.linalg.eigvals(sampled_loop_matrix(axis, K, k_e, period, delay, rigid=rigid))
