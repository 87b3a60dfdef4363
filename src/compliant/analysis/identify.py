"""Identification from an open-loop force step (Section 6.1) and gain design from it.

Section 6.1 commands a step ``x_r`` with no force feedback (``x_f = 0``) and reads the
force response as a second-order loop ``F/x_r = G b'/(s^2 + a s + b')`` with forward gain
``G = b k_e/b'`` and attenuation ``a``. :func:`identify_step` fits ``(a, b', G)`` by
nonlinear least squares (scipy) to the whole recorded response. From them:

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
import scipy.optimize
import scipy.signal

from .loop import AnalysisError

__all__ = ["PIDesign", "StepFit", "design_adaptive_pi", "design_beta", "identify_step"]


@dataclass(frozen=True)
class StepFit:
    """Estimates from one open-loop step; ``b`` and ``K_m`` only when ``k_e`` was known."""

    a: float
    b_prime: float
    forward_gain: float
    x_r: float
    rms_residual: float
    k_e: float | None = None
    b: float | None = None
    K_m: float | None = None

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def _response(theta: np.ndarray, t: np.ndarray, x_r: float) -> np.ndarray:
    a, b_prime, gain = theta
    _, y = scipy.signal.step(([gain * b_prime], [1.0, a, b_prime]), T=t)
    return x_r * y


def identify_step(t: Any, F: Any, x_r: float, *, k_e: float | None = None) -> StepFit:
    """Fit ``(a, b', G)`` to a force response ``F(t)`` to a step ``x_r`` applied at ``t[0]``.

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
    tail = F[t >= 0.8 * t[-1]]
    gain0 = float(np.mean(tail) / x_r)
    if gain0 <= 0:
        raise AnalysisError("identify: the response does not settle to a positive force")
    t63 = float(t[np.argmax(F / (gain0 * x_r) >= 0.63)]) or float(t[-1]) / 10
    best = None
    for zeta in (0.4, 1.0, 2.0):
        w = 2.0 / max(t63, 1e-9)
        fit = scipy.optimize.least_squares(
            lambda th: _response(th, t, x_r) - F,
            x0=[2 * zeta * w, w * w, gain0],
            bounds=([1e-9, 1e-9, 1e-12], [np.inf, np.inf, np.inf]),
            x_scale="jac",
        )
        if best is None or fit.cost < best.cost:
            best = fit
    assert best is not None
    a, b_prime, gain = (float(v) for v in best.x)
    rms = float(np.sqrt(np.mean(best.fun**2)))
    b = K_m = None
    if k_e is not None:
        if not (math.isfinite(k_e) and k_e > 0):
            raise AnalysisError(f"identify: k_e must be finite and > 0, got {k_e!r}")
        b = gain * b_prime / k_e
        K_m = b * k_e / (b_prime - b) if b_prime > b else math.inf
    return StepFit(a, b_prime, gain, x_r, rms, k_e, b, K_m)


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
