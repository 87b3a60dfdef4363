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
and 1.70 s after a fall to 1/100 (measured 0.84 s and 1.79 s, the test's). Accuracy on a
known 100 lb/in spring (``tests/estimation_test.py``, 1 kHz, a 5 mm, 2 Hz motion, from a
guess ten times too low): within 5% in 4 ms and 1% in 7 ms without noise; with 0.05 lb of
sensor noise and 0.5 lb of bias, within 5% in 19 ms and 0.33 lb/in off after 2 s (its
stated standard error 0.80); with 2e-5 in of encoder noise, 0.06 lb/in off.

**Excitation and consistency.** A sample updates the estimate only if it informs it:
in contact (``F > F_min``, or a positive force that has moved with the position, both
up or both down, for ``excitation_samples`` samples in a row: a contact whose force is
still below a threshold set for the sensor's noise, which noise moves that way only by
a chance of ``2^-excitation_samples``; where a model that ``excitation_samples`` updates
stand behind puts the tool off the surface, its prediction at most 0, from ``2 F_min``:
with ``F_min`` at twice the noise's standard deviation, one noise sample in 40 passed it
off a 1e4 lb/in surface, reset the estimate against the model's -30 lb and drew the
stiffness to 0 within a few samples; at four, one in 30,000), with the position's
spread over the last ``excitation_samples`` samples (an exponentially weighted standard
deviation) above ``x_min`` (the encoder's resolution, or its noise), and with the
position moved since the previous sample (at rest, a force that drifts says nothing of
the stiffness);
otherwise the estimate freezes,
``informed`` says so, and nothing is forgotten. While it learns, forgetting is skipped
at any sample where it would lift the trace of ``P`` above ``P_GROWTH`` times ``P0``
(bounded-covariance forgetting: a direction the data do not excite keeps what it knew
instead of winding up).

**Covariance resetting** (Goodwin and Sin, *Adaptive Filtering, Prediction and Control*,
1984, §3.4), where ``reset_ratio`` is finite: a force in contact that differs from the
model's prediction by more than ``reset_ratio`` times the prediction (or ``F_min``), once
``excitation_samples`` updates stand behind the model, is a surface the data so far do not
describe (a tool that slid onto another material at the same depth: the force x100 within
a sample). The covariance goes back to the prior's, the damping's to ``P0`` (as uncertain
as the stiffness), the stiffness and the offset are kept as a first guess, the damping
goes back to its prior's ``c_e0``, and ``resets`` counts it. (A damping kept that had
drifted at rest, under its prior's small variance, was pinned, and the stiffness took the
blame for the force's fall: -1.4e4 lb/in on a 1000 lb/in surface; a damping pinned at 0
behind a filtered sensor, whose lag looks like a negative damping, drew it to 1.5 lb/in on
the same surface.) The new surface is learnt from the next few samples instead of being
averaged with the old ones for the forgetting's memory (a rise of 100x: within 2% in 3
samples against 911, ``tests/estimation_test.py``). A force that falls, or changes in step
with the motion (a force-continuous change), is left to the forgetting.

``k_e_sigma`` is the standard error of
``k_e_hat``: ``sqrt(P0)``, the prior's, until the data outnumber the parameters, then
``sqrt(P_kk s^2 / (1 + lambda))`` with ``s^2`` the residuals' weighted
variance (the covariance of the forgetting-weighted estimate for stationary data, about
``s^2 P / (1 + lambda)``); ``confidence`` is
``1 - k_e_sigma / k_e_hat`` clipped to ``[0, 1]``. With ``damping=False`` the damping
has no prior variance (``c_e`` is known to be 0: a pure spring) and ``c_e_hat`` stays 0.

The update is written out for the three parameters (``P`` as its six entries), so that
it runs on one loop's floats and, elementwise, on a batch's arrays, numpy or traced by
:mod:`compliant.sim.compiled` (:func:`estimate`, which a compensator calls on its own
state).

Units: consistent ones (lb, in, s or N, m, s): ``F_min`` force, ``x_min`` and ``x_0``
length, stiffness force/length, damping force s/length.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._numeric import check_params, namespace, require_finite, select

__all__ = ["P_GROWTH", "EnvironmentEstimator", "EstimatorParams", "EstimatorState", "estimate"]

#: The trace of the covariance is never forgotten beyond this many times ``P0``.
P_GROWTH = 1e3


@dataclass(frozen=True, slots=True)
class EstimatorParams:
    """Forgetting ``lam`` (0 < lam <= 1, memory ``1/(1 - lam)`` samples), the initial
    covariance ``P0`` (large against ``1 / (memory x spread^2)``, in the
    square of force per length: little trust in the initial guesses ``k_e0``, ``c_e0``,
    and room to forget), the origin ``x_0``, the contact threshold ``F_min``, the excitation
    threshold ``x_min`` over ``excitation_samples``; ``damping`` whether ``c_e`` is
    estimated, with the initial variance ``P0_c`` (the square of damping's units; ``P0``
    if None); ``reset_ratio``: covariance resetting on a force the model cannot explain
    (module docstring; ``inf``, the default: never)."""

    lam: float = 0.995
    P0: float = 1e9
    excitation_samples: int = 20
    k_e0: float = 1.0
    c_e0: float = 0.0
    x_0: float = 0.0
    F_min: float = 0.1
    x_min: float = 1e-6
    damping: bool = False
    P0_c: float | None = None
    reset_ratio: float = math.inf

    def __post_init__(self) -> None:
        check_params(
            self,
            positive=("lam", "P0", "k_e0", "x_min", "reset_ratio"),
            nonnegative=("c_e0", "F_min"),
            allow_inf=("reset_ratio",),
        )
        P0_c = self.P0_c
        if P0_c is not None and not (np.all(np.isfinite(P0_c)) and np.all(np.asarray(P0_c) > 0)):
            raise ValueError(f"EstimatorParams.P0_c must be a finite number > 0, got {P0_c!r}")
        if not np.all(np.asarray(self.lam) <= 1.0):
            raise ValueError(f"EstimatorParams.lam must be <= 1, got {self.lam!r}")
        n = self.excitation_samples
        if not (isinstance(n, int) and not isinstance(n, bool) and n >= 2):
            raise ValueError(
                f"EstimatorParams.excitation_samples must be an integer >= 2, got {n!r}"
            )


@dataclass(slots=True)
class EstimatorState:
    """The estimate (``k``, ``c``, ``o`` = theta), its covariance's entries and monitors."""

    k: Any = 1.0  # theta: stiffness,
    c: Any = 0.0  # damping,
    o: Any = 0.0  # offset -k_e (x_e - x_0)
    P_kk: Any = 0.0
    P_kc: Any = 0.0
    P_ko: Any = 0.0
    P_cc: Any = 0.0
    P_co: Any = 0.0
    P_oo: Any = 0.0
    updates: Any = 0  # samples that informed the estimate
    resets: Any = 0  # covariance resets on a contradiction (reset_ratio)
    x_mean: Any = math.nan  # exponentially weighted mean of x
    x_var: Any = 0.0  # and its variance
    x_last: Any = math.nan  # the previous sample's position
    F_last: Any = math.nan  # and force
    rises: Any = 0  # samples in a row in which force and position moved together
    residual_var: Any = 0.0  # weighted variance of the prediction errors
    weight: Any = 0.0  # sum of the forgetting weights of the updates
    informed: Any = False
    k_e_hat: Any = 1.0
    c_e_hat: Any = 0.0
    x_e_hat: Any = math.nan
    k_e_sigma: Any = math.inf  # (sqrt(P0) from the start)
    confidence: Any = 0.0

    @property
    def theta(self) -> np.ndarray:
        """The estimated parameters: ``(k_e, [c_e,] offset)``."""
        return np.array([self.k, self.c, self.o] if self.P_cc else [self.k, self.o])

    @property
    def P(self) -> np.ndarray:
        """Their covariance (the damping's row and column only where it is estimated)."""
        P = np.array(
            [
                [self.P_kk, self.P_kc, self.P_ko],
                [self.P_kc, self.P_cc, self.P_co],
                [self.P_ko, self.P_co, self.P_oo],
            ]
        )
        return P if self.P_cc else P[np.ix_([0, 2], [0, 2])]


def initial_state(p: EstimatorParams, state: Any) -> None:
    """Put ``state`` (an :class:`EstimatorState`, or a state with its fields) at the
    initial guesses, nothing learnt."""
    for name in EstimatorState.__slots__:
        setattr(state, name, getattr(_BLANK, name))
    state.k = state.k_e_hat = p.k_e0
    state.c = p.c_e0 if p.damping else 0.0
    state.P_kk = state.P_oo = p.P0
    state.k_e_sigma = p.P0**0.5
    state.P_cc = (p.P0 if p.P0_c is None else p.P0_c) if p.damping else 0.0


_BLANK = EstimatorState()


def estimate(p: EstimatorParams, s: Any, F: Any, x: Any, v: Any) -> Any:
    """One sample of the estimator on state ``s`` (its fields: :class:`EstimatorState`):
    measured force ``F``, position ``x``, velocity ``v``; returns ``k_e_hat``. Floats, or
    arrays of independent loops (numpy, or traced)."""
    a = 1.0 / p.excitation_samples  # the position's recent spread (West's update)
    x_mean = select(s.x_mean != s.x_mean, x, s.x_mean)  # the first sample: x itself
    d = x - x_mean
    s.x_mean = x_mean + a * d
    s.x_var = (1.0 - a) * (s.x_var + a * d * d)
    moved = x != s.x_last
    together = ((F - s.F_last) * (x - s.x_last) > 0.0) & (F > 0.0)  # nan at first: False
    s.rises = select(together, s.rises + 1, 0)
    s.x_last, s.F_last = x, F
    predicted = s.k * (x - p.x_0) + s.c * v + s.o
    known = s.updates >= p.excitation_samples
    apart = known & (predicted <= 0.0)  # the model puts the tool off the surface
    F_contact = select(apart, 2.0 * p.F_min, p.F_min)
    contact = (F_contact < F) | (s.rises >= p.excitation_samples)
    if not (isinstance(p.reset_ratio, float) and p.reset_ratio == math.inf):  # (arrays: per loop)
        _reset_on_contradiction(p, s, F, predicted, contact & known)
    informed = contact & (s.x_var > p.x_min * p.x_min) & moved
    if isinstance(informed, bool | np.bool_):
        s.informed = bool(informed)
        if informed:
            for name, value in _learnt(p, s, F, x - p.x_0, v).items():
                setattr(s, name, value)
        return s.k_e_hat
    s.informed = 1.0 * informed  # a batch carries it as a number
    xp = namespace(informed, x)
    for name, value in _learnt(p, s, F, x - p.x_0, v).items():
        setattr(s, name, xp.where(informed, value, getattr(s, name)))
    return s.k_e_hat


def _reset_on_contradiction(
    p: EstimatorParams, s: Any, F: Any, predicted: Any, contact: Any
) -> None:
    """Covariance resetting: a force in contact that differs from the model's ``predicted``
    (none where it puts the tool off the surface) by more than ``reset_ratio`` times the
    prediction (or ``F_min``, where it predicts less) is a surface the data so far do not
    describe (a tool that slid onto another material): the covariance goes back to the
    prior's (the damping's to ``P0``), the stiffness and offset are kept as a first guess,
    the damping goes back to ``c_e0``, what was learnt is forgotten."""
    predicted = select(predicted > 0.0, predicted, 0.0)  # a contact pushes, never pulls
    scale = select(predicted > p.F_min, predicted, p.F_min)
    reset = contact & (abs(F - predicted) > p.reset_ratio * scale)
    if reset is False or reset is np.False_:  # one loop, nothing to reset: the usual sample
        return
    blank: dict[str, Any] = {
        "c": s.c if not p.damping else p.c_e0,
        "P_kk": p.P0,
        "P_kc": 0.0,
        "P_ko": 0.0,
        "P_cc": s.P_cc if not p.damping else p.P0,
        "P_co": 0.0,
        "P_oo": p.P0,
        "updates": 0,
        "weight": 0.0,
        "residual_var": 0.0,
        "k_e_sigma": p.P0**0.5,
        "confidence": 0.0,
    }
    for name, value in blank.items():
        setattr(s, name, select(reset, value, getattr(s, name)))
    s.resets = select(reset, s.resets + 1, s.resets)


def _learnt(p: EstimatorParams, s: Any, F: Any, X: Any, v: Any) -> dict[str, Any]:
    """The RLS update with regressor ``(X, v, 1)``: the new values of the fields learning changes
    (frozen where a sample does not inform)."""
    lam = p.lam  # without damping, P_cc = P_kc = P_co = 0 keep c at 0
    a_k = s.P_kk * X + s.P_kc * v + s.P_ko  # a = P phi
    a_c = s.P_kc * X + s.P_cc * v + s.P_co
    a_o = s.P_ko * X + s.P_co * v + s.P_oo
    den = lam + X * a_k + v * a_c + a_o
    error = F - (s.k * X + s.c * v + s.o)
    gain = error / den
    k, c, o = s.k + a_k * gain, s.c + a_c * gain, s.o + a_o * gain
    P = {  # P - a a' / den
        "P_kk": s.P_kk - a_k * a_k / den,
        "P_kc": s.P_kc - a_k * a_c / den,
        "P_ko": s.P_ko - a_k * a_o / den,
        "P_cc": s.P_cc - a_c * a_c / den,
        "P_co": s.P_co - a_c * a_o / den,
        "P_oo": s.P_oo - a_o * a_o / den,
    }
    trace = P["P_kk"] + P["P_cc"] + P["P_oo"]
    forget = select(trace <= P_GROWTH * p.P0 * lam, 1.0 / lam, 1.0)  # bounded forgetting
    P = {name: value * forget for name, value in P.items()}
    updates = s.updates + 1
    weight = lam * s.weight + 1.0
    residual_var = s.residual_var + (error * error - s.residual_var) / weight
    nonzero = k != 0.0
    k_safe = select(nonzero, k, 1.0)
    sigma = (select(P["P_kk"] > 0.0, P["P_kk"], 0.0) * residual_var / (1.0 + lam)) ** 0.5
    sigma = select(updates > (3 if p.damping else 2), sigma, p.P0**0.5)
    confidence = 1.0 - sigma / abs(k_safe)
    confidence = select(confidence > 0.0, select(confidence < 1.0, confidence, 1.0), 0.0)
    return {
        "k": k,
        "c": c,
        "o": o,
        **P,
        "updates": updates,
        "weight": weight,
        "residual_var": residual_var,
        "k_e_hat": k,
        "c_e_hat": c,
        "x_e_hat": select(nonzero, p.x_0 - o / k_safe, math.nan),
        "k_e_sigma": sigma,
        "confidence": select(nonzero, confidence, 0.0),
    }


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
        self.state = EstimatorState()
        self.reset()

    def reset(self) -> None:
        """Back to the initial guesses, nothing learnt."""
        initial_state(self.params, self.state)

    @property
    def signals(self) -> dict[str, Any]:
        s = self.state
        return {name: getattr(s, name) for name in self.signal_names}

    def update(self, F: float, x: float, v: float = 0.0) -> float:
        """One sample: measured force ``F``, position ``x``, velocity ``v``; ``k_e_hat``."""
        for value, name in ((F, "force F"), (x, "position x"), (v, "velocity v")):
            require_finite(value, name)
        return float(estimate(self.params, self.state, F, x, v))
