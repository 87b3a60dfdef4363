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
from typing import Any

import numpy as np
import scipy.signal

from ..control.linear import AnalysisError, Linearisation
from ..models import ServoAxisParams

__all__ = [
    "AnalysisError",
    "Linearisation",
    "characteristic",
    "contact_polynomials",
    "linearise",
    "poles",
    "sampled_loop_matrix",
    "sampled_poles",
]


#: The most samples of delay the sampled loop's matrix is built for: its stiffness limit
#: bisects on the eigenvalues of a matrix of that order (100: 3.4 s for paper-6.1's,
#: 1000: minutes).
MAX_DELAY = 100


def linearise(params: Any, axis: ServoAxisParams, k_e: float) -> Linearisation:
    """The compensator of ``params`` as a constant-gain transfer function.

    Each law says how (its parameters' ``linearise``): adaptive laws are frozen or
    linearised about their settled state, and ``note`` says which. A law without a
    constant-gain form (the velocity-form adaptive PID, whose gains absorb ``k_e``) is an
    :class:`AnalysisError`.
    """
    form = getattr(params, "linearise", None)
    if form is None:
        raise AnalysisError(f"no constant-gain analysis for {type(params).__name__}")
    return form(axis, k_e)


def contact_polynomials(
    axis: ServoAxisParams, K: Linearisation, *, rigid: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """``(A, B)`` with ``Delta(s) = A(s) + k_e B(s)`` (module docstring)."""
    A = np.polymul(K.den, [1.0, axis.a, axis.b])
    B = axis.b * K.num if rigid else np.polyadd(K.den / axis.J_m, axis.b * K.num)
    return A, B


def _check_k_e(k_e: float) -> None:
    if not (math.isfinite(k_e) and 0 < k_e <= 1e12):
        raise AnalysisError(f"k_e must be finite, > 0 and at most 1e12, got {k_e!r}")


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
    if delay > MAX_DELAY:
        raise AnalysisError(
            f"delay: at most {MAX_DELAY} samples (the loop's matrix grows with it, and the "
            f"limit's search with its cube), "
            f"got {delay}"
        )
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
