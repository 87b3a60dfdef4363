"""Identification from an open-loop force step (Section 6.1) and gain design from it.

Section 6.1 commands a step ``x_r`` with no force feedback (``x_f = 0``) and reads the
force response as a second-order loop ``F/x_r = G b'/(s^2 + a s + b')`` with forward gain
``G = b k_e/b'`` and attenuation ``a``. A damper in the surface (docs/equations.md §6:
``F = k_e x + c_e x'`` while moving in) adds a zero, ``G b' (tau_z s + 1)/(s^2 + a s + b')`` with
``tau_z = c_e/k_e``, near the loop's bandwidth: it is fitted too (0 for a plain spring),
else it biases ``a`` several-fold. :func:`identify_step` fits ``(a, b', G)`` to the
whole recorded response: linear least squares on the twice-integrated equation for a
start, then nonlinear least squares (scipy) on the step response itself. From them:

- :func:`design_adaptive_pi` picks ``k_p0`` and ``k_i`` for the adaptive PI (27), (31) with
  a stated margin against (29) over a declared stiffness range;
- :func:`design_beta` gives the ``beta`` of a lag-plus-feedforward compliance compensator
  for a target apparent stiffness ``k_m`` (47): ``beta = k_s (1/k_m - 1/G)``, since
  ``b'/(b k_e) = 1/G`` on the identification surface.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import scipy.integrate
import scipy.optimize
import scipy.signal

from .loop import AnalysisError

__all__ = [
    "PIDesign",
    "StepFit",
    "design_adaptive_pi",
    "design_beta",
    "design_from_step",
    "identify_step",
]


@dataclass(frozen=True)
class StepFit:
    """Estimates from one open-loop step; ``b`` and ``K_m`` only when ``k_e`` was known."""

    a: float
    b_prime: float
    forward_gain: float
    tau_z: float  # time constant of the zero: c_e/k_e for a damper moving in (docs/equations.md §6)
    x_r: float
    rms_residual: float
    k_e: float | None = None
    b: float | None = None
    K_m: float | None = None

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def _response(theta: np.ndarray, t: np.ndarray, x_r: float) -> np.ndarray:
    """The model's force step response for ``theta = (a, b', G, tau_z)``."""
    a, b_prime, gain, tau_z = theta
    c0 = gain * b_prime  # controllable canonical form: no ill-conditioned leading zero
    system = ([[0.0, 1.0], [-b_prime, -a]], [[0.0], [1.0]], [[c0, c0 * tau_z]], [[0.0]])
    _, y = scipy.signal.step(system, T=t)
    return x_r * y


def _integral_fit(t: np.ndarray, F: np.ndarray, x_r: float) -> np.ndarray:
    """Linear least squares on the twice-integrated model, the starting point of the fit.

    From rest, ``F'' + a F' + b' F = G b' (x_r + tau_z x_r')`` integrates twice to
    ``F + a ∫F + b' ∫∫F = G b' x_r (t^2/2 + tau_z t)``: linear in its unknowns, and no
    derivative of the noisy force is needed.
    """
    I1 = scipy.integrate.cumulative_trapezoid(F, t, initial=0.0)
    I2 = scipy.integrate.cumulative_trapezoid(I1, t, initial=0.0)
    X = np.column_stack([-I1, -I2, t**2 / 2, t])
    (a, b_prime, c2, c1), *_ = np.linalg.lstsq(X, F, rcond=None)
    if not (a > 0 and b_prime > 0 and c2 / x_r > 0):
        raise AnalysisError("identify: the response is not that of a stable second-order step")
    return np.array([a, b_prime, c2 / (b_prime * x_r), max(c1 / c2, 0.0)])


def identify_step(t: Any, F: Any, x_r: float, *, k_e: float | None = None) -> StepFit:
    """Fit ``(a, b', G, tau_z)`` to the force response ``F(t)`` to a step ``x_r`` at ``t[0]``.

    With the stiffness ``k_e`` of the identification surface also known, the servo
    separates: ``b = G b'/k_e`` and ``K_m = b k_e/(b' - b)`` (``inf`` when ``b' = b``).
    """
    t = np.asarray(t, dtype=float)
    F = np.asarray(F, dtype=float)
    if t.ndim != 1 or t.shape != F.shape or len(t) < 10:
        raise AnalysisError("identify: need t and F of the same length, at least 10 samples")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(F))):
        raise AnalysisError("identify: t and F must be finite")
    if not (math.isfinite(x_r) and x_r != 0):
        raise AnalysisError(f"identify: the step x_r must be finite and non-zero, got {x_r!r}")
    if np.any(np.diff(t) <= 0):
        raise AnalysisError("identify: t must increase")
    t = t - t[0]
    fit = scipy.optimize.least_squares(
        lambda th: _response(th, t, x_r) - F,
        x0=_integral_fit(t, F, x_r),
        bounds=([1e-12, 1e-12, 1e-12, 0.0], np.inf),
        x_scale="jac",
    )
    a, b_prime, gain, tau_z = (float(v) for v in fit.x)
    rms = float(np.sqrt(np.mean(fit.fun**2)))
    b = K_m = None
    if k_e is not None:
        if not (math.isfinite(k_e) and k_e > 0):
            raise AnalysisError(f"identify: k_e must be finite and > 0, got {k_e!r}")
        b = gain * b_prime / k_e
        K_m = b * k_e / (b_prime - b) if b_prime > b else math.inf
    return StepFit(a, b_prime, gain, tau_z, x_r, rms, k_e, b, K_m)


@dataclass(frozen=True)
class PIDesign:
    """Adaptive PI gains with the margin they keep against (29) over ``k_e_range``."""

    k_p0: float
    k_i: float
    alpha: float
    k_e_range: tuple[float, float]
    margin: float  # 1 - k_i / (a (k_p0 + 1/k_max)): the fraction of (29) left unused

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def design_adaptive_pi(
    fit: StepFit,
    k_e_range: tuple[float, float],
    *,
    margin: float = 0.3,
    loop_gain: float = 0.4,
    alpha_ratio: float = 0.025,
) -> PIDesign:
    """Gains for the adaptive PI over ``k_e_range = (k_min, k_max)``.

    ``k_p0 = loop_gain / sqrt(k_min k_max)`` (the paper's ``k_e k_p0 = 100 x 0.004 = 0.4``
    at the middle of the range), ``k_i = (1 - margin) a (k_p0 + 1/k_max)`` so that (29)
    holds with that margin at every stiffness in the range (its bound falls as ``k_e``
    grows, and ``b'/(b k_e) >= 1/k_e`` whatever ``K_m``), and
    ``alpha = alpha_ratio k_p0`` (the paper's ``1e-4 / 0.004``).
    """
    k_min, k_max = k_e_range
    if not (0 < k_min <= k_max and math.isfinite(k_max)):
        raise AnalysisError(f"design: need 0 < k_min <= k_max, got {k_e_range!r}")
    if not 0 <= margin < 1:
        raise AnalysisError(f"design: margin must be in [0, 1), got {margin!r}")
    k_p0 = loop_gain / math.sqrt(k_min * k_max)
    k_i = (1.0 - margin) * fit.a * (k_p0 + 1.0 / k_max)
    return PIDesign(k_p0, k_i, alpha_ratio * k_p0, (k_min, k_max), margin)


def design_beta(fit: StepFit, k_m: float, k_s: float = 1.0) -> float:
    """(47): ``beta = k_s/k_m - b' k_s/(b k_e) = k_s (1/k_m - 1/G)`` on the identified surface."""
    if not (math.isfinite(k_m) and k_m > 0):
        raise AnalysisError(f"design: k_m must be finite and > 0, got {k_m!r}")
    return k_s * (1.0 / k_m - 1.0 / fit.forward_gain)


def design_from_step(
    fit: StepFit,
    k_e_range: tuple[float, float] | None = None,
    *,
    k_m: float | None = None,
    period: float = 0.001,
) -> dict[str, Any]:
    """What ``compliant identify`` reports: the fit, the adaptive PI designed for
    ``k_e_range`` (default 0.25 to 4 times the forward gain) with its predicted stiffness
    limits (continuous and sampled at ``period`` s), and the ``beta`` of (47) for ``k_m``.
    """
    from ..control import AdaptivePIParams
    from ..models import ServoAxisParams
    from .limits import k_e_max_continuous, k_e_max_sampled

    k_e_range = k_e_range or (0.25 * fit.forward_gain, 4.0 * fit.forward_gain)
    design = design_adaptive_pi(fit, k_e_range)
    exact = fit.K_m is not None and fit.b is not None and math.isfinite(fit.K_m)
    if exact and fit.b is not None and fit.K_m is not None:
        axis = ServoAxisParams.from_ab(fit.a, fit.b, fit.K_m)
    else:
        axis = ServoAxisParams.from_ab(fit.a, fit.b_prime, 1.0)
    params = AdaptivePIParams(dt=period, k_p0=design.k_p0, k_i=design.k_i, alpha=design.alpha)
    K = params.linearise(axis, k_e_range[1])
    report: dict[str, Any] = {
        "fit": fit.as_dict(),
        "servo_model": "exact" if exact else "rigid (b' = b): give --k-e to separate K_m",
        "adaptive_pi": design.as_dict(),
        "predicted_k_e_max_continuous": k_e_max_continuous(axis, K, rigid=not exact),
        "predicted_k_e_max_sampled": k_e_max_sampled(axis, K, period, rigid=not exact),
    }
    if k_m is not None:
        report["compliance"] = {"k_m": k_m, "k_s": 1.0, "beta": design_beta(fit, k_m)}
    return report
