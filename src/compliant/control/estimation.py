"""An online estimate of the environment: stiffness, surface position and damping.

The contact model of docs/equations.md §6 in contact is linear in its parameters::

    F = k_e (x - x_e) + c_e x'  =  theta . phi,   phi = (x - x_0, x', 1),
    theta = (k_e, c_e, -k_e (x_e - x_0))

with ``x_0`` a fixed origin near the surface (it keeps the regressor well scaled). The
estimate is recursive least squares with exponential forgetting (Ljung and Söderström,
*Theory and Practice of Recursive Identification*, 1983, §2.6; the estimator behind the
"indirect adaptive" scheme that Erickson, Weber and Sharf, *Contact stiffness and damping
estimation for robotic systems*, IJRR 22(1), 2003, found most accurate of four): per
sample, with gain ``K = P phi / (lambda + phi' P phi)``::

    theta <- theta + K (F - theta . phi),    P <- (P - K phi' P) / lambda

It minimises ``sum_i lambda^(n-i) (F_i - theta . phi_i)^2`` over the samples it took
(``tests/estimation_test.py`` checks it against that weighted least-squares problem
solved directly). A memory of about ``1/(1 - lambda)`` samples lets it follow a
stiffness that changes: after a change from ``k_old`` to ``k_new``, with the excitation
unchanged, the old samples keep a share ``lambda^N`` of the weight ``N`` samples on, so
the estimate is within ``eps`` of ``k_new`` after ``N = ln(eps / |k_old/k_new - 1|) /
ln(lambda)`` samples: at ``lambda = 0.995`` and 1 kHz, 2% in 0.78 s after a rise of 100x
and 1.70 s after a fall to 1/100 (measured 0.84 s and 1.79 s, the test's).

**Excitation and consistency.** A sample updates the estimate only if it informs it:
in contact (``F > F_min``), with the position's spread over the last
``excitation_samples`` samples (an exponentially weighted standard deviation) above
``x_min`` (the encoder's resolution, or its noise), and with the position moved since
the previous sample (at rest, a force that drifts says nothing of the stiffness);
otherwise the estimate freezes,
``informed`` says so, and nothing is forgotten. While it learns, forgetting is skipped
at any sample where it would lift ``P`` above ``P_GROWTH`` times ``P0`` (bounded-
covariance forgetting: a direction the data do not excite keeps what it knew instead of
winding up). ``k_e_sigma`` is the standard error of
``k_e_hat``, ``sqrt(P_kk s^2 / (1 + lambda))`` with ``s^2`` the residuals' weighted
variance (the covariance of the forgetting-weighted estimate for stationary data, about
``s^2 P / (1 + lambda)``); ``confidence`` is
``1 - k_e_sigma / k_e_hat`` clipped to ``[0, 1]``. With ``damping=False`` the regressor
drops ``x'`` (a pure spring) and ``c_e_hat`` stays 0.

Units: consistent ones (lb, in, s or N, m, s): ``F_min`` force, ``x_min`` and ``x_0``
length, stiffness force/length, damping force s/length.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._numeric import check_params, require_finite

__all__ = ["P_GROWTH", "EnvironmentEstimator", "EstimatorParams"]

#: The covariance is never forgotten beyond this many times its initial value ``P0``.
P_GROWTH = 1e3


@dataclass(frozen=True, slots=True)
class EstimatorParams:
    """Forgetting ``lam`` (0 < lam <= 1, memory ``1/(1 - lam)`` samples), the initial
    covariance ``P0`` (large against ``1 / (memory x spread^2)``, in the
    square of force per length: little trust in the initial guesses ``k_e0``, ``c_e0``,
    and room to forget), the origin ``x_0``, the contact threshold ``F_min``, the excitation
    threshold ``x_min`` over ``excitation_samples``; ``damping`` whether ``c_e`` is
    estimated."""

    lam: float = 0.995
    P0: float = 1e9
    excitation_samples: int = 20
    k_e0: float = 1.0
    c_e0: float = 0.0
    x_0: float = 0.0
    F_min: float = 0.1
    x_min: float = 1e-6
    damping: bool = False

    def __post_init__(self) -> None:
        check_params(self, positive=("lam", "P0", "k_e0", "x_min"), nonnegative=("c_e0", "F_min"))
        if not self.lam <= 1.0:
            raise ValueError(f"EstimatorParams.lam must be <= 1, got {self.lam!r}")
        n = self.excitation_samples
        if not (isinstance(n, int) and not isinstance(n, bool) and n >= 2):
            raise ValueError(
                f"EstimatorParams.excitation_samples must be an integer >= 2, got {n!r}"
            )


@dataclass(slots=True)
class EstimatorState:
    theta: np.ndarray  # (k_e, [c_e,] offset)
    P: np.ndarray
    steps: int = 0  # samples taken
    updates: int = 0  # samples that informed the estimate
    x_mean: float = math.nan  # exponentially weighted mean of x
    x_var: float = 0.0  # and its variance
    x_last: float = math.nan  # the previous sample's position
    residual_var: float = 0.0  # weighted variance of the prediction errors
    weight: float = 0.0  # sum of the forgetting weights of the updates
    informed: bool = False
    k_e_hat: float = 0.0
    c_e_hat: float = 0.0
    x_e_hat: float = math.nan
    k_e_sigma: float = math.inf
    confidence: float = 0.0


class EnvironmentEstimator:
    """RLS with forgetting of the contact's stiffness, position and damping (module
    docstring). ``update(F, x, v)`` takes one sample of the measured force, the tool's
    measured position and velocity, and returns ``k_e_hat``; ``signals`` has
    ``k_e_hat``, ``x_e_hat``, ``c_e_hat``, ``k_e_sigma``, ``confidence``, ``informed``.

    >>> est = EnvironmentEstimator(EstimatorParams(lam=0.99))
    >>> for i in range(200):
    ...     x = 0.1 + 0.01 * math.sin(i / 10)  # in
    ...     _ = est.update(100.0 * x, x, 0.0)  # a 100 lb/in spring at x_e = 0
    >>> round(est.state.k_e_hat, 2), abs(est.state.x_e_hat) < 1e-5, est.state.informed
    (100.0, True, True)
    """

    signal_names = ("k_e_hat", "x_e_hat", "c_e_hat", "k_e_sigma", "confidence", "informed")

    def __init__(self, params: EstimatorParams) -> None:
        self.params = params
        self._n = 3 if params.damping else 2
        self.reset()

    def reset(self) -> None:
        """Back to the initial guesses, nothing learnt."""
        p, n = self.params, self._n
        theta = np.zeros(n)
        theta[0] = p.k_e0
        if p.damping:
            theta[1] = p.c_e0
        self.state = EstimatorState(theta=theta, P=np.eye(n) * p.P0, k_e_hat=p.k_e0)

    @property
    def signals(self) -> dict[str, Any]:
        s = self.state
        return {name: getattr(s, name) for name in self.signal_names}

    def update(self, F: float, x: float, v: float = 0.0) -> float:
        """One sample: measured force ``F``, position ``x``, velocity ``v``; ``k_e_hat``."""
        for value, name in ((F, "force F"), (x, "position x"), (v, "velocity v")):
            require_finite(value, name)
        s, p = self.state, self.params
        s.steps += 1
        if math.isnan(s.x_mean):
            s.x_mean = x
        a = 1.0 / p.excitation_samples  # the position's recent spread (West's update)
        d = x - s.x_mean
        s.x_mean += a * d
        s.x_var = (1.0 - a) * (s.x_var + a * d * d)
        moved = x != s.x_last
        s.x_last = x
        s.informed = p.F_min < F and math.sqrt(s.x_var) > p.x_min and moved
        if s.informed:
            self._learn(F, x, v)
        return s.k_e_hat

    def _learn(self, F: float, x: float, v: float) -> None:
        s, p = self.state, self.params
        phi = np.array([x - p.x_0, v, 1.0] if p.damping else [x - p.x_0, 1.0])
        P_phi = s.P @ phi
        K = P_phi / (p.lam + phi @ P_phi)
        error = F - s.theta @ phi
        s.theta = s.theta + K * error
        P = s.P - np.outer(K, P_phi)  # forgetting only while P stays below its bound
        forgotten = P / p.lam
        s.P = forgotten if np.max(np.linalg.eigvalsh(forgotten)) <= P_GROWTH * p.P0 else P
        s.P = 0.5 * (s.P + s.P.T)  # keep it symmetric against rounding
        s.updates += 1
        s.weight = p.lam * s.weight + 1.0
        s.residual_var += (error * error - s.residual_var) / s.weight
        k, offset = s.theta[0], s.theta[-1]
        s.k_e_hat = float(k)
        s.c_e_hat = float(s.theta[1]) if p.damping else 0.0
        s.x_e_hat = float(p.x_0 - offset / k) if k != 0.0 else math.nan
        sigma = math.sqrt(max(s.P[0, 0], 0.0) * s.residual_var / (1.0 + p.lam))
        s.k_e_sigma = sigma if s.updates > self._n else math.inf
        s.confidence = float(min(1.0, max(0.0, 1.0 - s.k_e_sigma / abs(k)))) if k else 0.0
