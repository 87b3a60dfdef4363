"""Uniform force control: a PI admittance law scheduled on the estimated stiffness.

Beyond the paper. Its PI (21) with constant gains is stable only below a stiffness limit
(25), and uniform nowhere: the loop's gain is ``k_e`` times the law's. Here the law is
divided by the stiffness it assumes, ``k_s``: the proportional part by ``k_s`` itself,
the integral by the static force per unit command of the servo on that surface,
``g(k) = K_m k / (K_m + k)`` (the paper's ``b k_e / b'``, (5): the surface in series with
the position loop's stiffness ``K_m``)::

    x_f = kappa e / k_s + ∫ e / (tau g(k_s)) dt                           (U1)

(the rate is integrated, so a change of ``k_s`` moves no command at once). The stiffness
comes from :class:`compliant.control.EnvironmentEstimator` (recursive least squares with
forgetting on the measured force and the tool's measured position and velocity, the
contact's damping ``c_e_hat`` estimated with it), taken at its upper confidence bound,
never above ``k_max`` unless the estimate itself is, never below ``k_min``, nor below
what the contact's damping asks (``k_c``, below)::

    k_s = max(min(k_e_hat + sigmas k_e_sigma, k_max), k_e_hat, k_min, k_c)     (U2)

and, wherever the upper bound ``k_e_hat + sigmas k_e_sigma <= 0`` (a stiffness no
surface has: a force that rises as the tool backs off, the tool sliding onto a stiffer
material, say), the last ``k_s`` holds, but never below ``k_max / R``::

    k_s = max(k_s (the previous sample's), k_max / R)                        (U2h)

with ``R`` the ratio of true to assumed stiffness the sampled loop tolerates
(:func:`ratio_bound`, from the servo's ``a``, ``b``, ``K_m``, the period and the delay):
every surface up to ``k_max`` is then within the loop's bound, and the data that say
nothing do not take the gains to ``k_min``'s largest, nor to ``k_max``'s smallest (which
left a force rising under a sliding tool to run away: a wipe onto a 10 times stiffer
strip reached the force stop). Not told ``a``, the law holds ``k_max``. Before the estimate
has data (``k_e_sigma`` is the prior's, ``k_max``), and wherever it is uncertain,
``k_s = k_max``: the smallest gains, the worst case, are the start. A force that the
estimate cannot explain (more than twice the predicted, a tool that slid onto a stiffer
material) resets the estimate's covariance: the start again, at that sample.

**Recovery.** Such a jump, with the loop at rest on its setpoint (within 10%) and the
force to more than ``JUMP`` (20) times it, leaves the force ``F_jump`` where ``F_before``
was, at the same command ``x_f0``: the new surface gives ``F_r`` once the tool has backed
off ``(F_jump - F_r) / k_e`` and the servo's deflection is ``F_r / K_m`` again. The command
goes there along a first-order path of time constant ``T = recovery``::

    x_f <- x_f + (1 - exp(-dt/T)) (x_f0 + (F_r - F_jump)/k + (F_r - F_before)/K_m - x_f)   (U4)

with ``k = k_s`` (the stiffest surface the data allow: never past the surface) until the
estimate is confident (``k_e_sigma < k_e_hat / 10``), then ``k_e_hat`` as it was at that
sample, and ``F_jump`` the largest force until then (through a filter the jump takes a
few samples); the PI's integral is set so that its output is the command, and the PI goes
on from it once the force is down to the setpoint (a strip crossed during the path: the
soft surface behind it gets no force from a command set for the hard one) or ``5 T`` after
the estimate was confident. The PI alone drove its command at the rate of the jump's
error and left the servo's 400 lb s^2/in coasting off the surface: 100 -> 10,000 lb/in,
contact lost 0.44 s, within 5% after 2.51 s; with (U4) contact kept, 1.94 s (2.1 s at 2
to 10 ms; ``tests/uniform_test.py``). Smaller jumps (x2, x10) the PI answers without
losing contact, and sooner; a jump while the force still rises, where the command before
it is no equilibrium, is the PI's too.

**Damping.** On a damped contact the force answers the command's rate: above the servo's
bandwidth the proportional part's loop is an integrator, ``kappa b c_e / (k_s s)``, whose
crossover a sampled loop with ``delay`` samples of measurement delay and the hold
(together ``(delay + 1/2) dt``) bounds: 60 degrees of phase margin ask for
``kappa b c_e / k_s <= (pi/6) / ((delay + 1/2) dt)``, so::

    k_c = kappa b max(c_e_hat, 0) (delay + 1/2) dt / (pi/6)                (U2c)

(1 lb/in with 1000 lb s/in, a viscous foam: without it the loop limit-cycled at 166 Hz,
+-11%; with it the force holds within 3%). The damping only ever raises ``k_s``: the
gains fall, the loop slows, never the other way.

**Stability (docs/uniformity.md).** On the servo (1) in contact with a spring ``k_e``,
with the law assuming ``k_s = k_e / r`` (``r > 1``: the surface is stiffer than assumed,
as after a jump) and its gains frozen, the loop's characteristic polynomial is
``s^3 + a s^2 + b'(1 + r kappa K_m/(K_m + k_e)) s + rho b'/tau`` with
``rho = g(k_e)/g(k_s) = (r K_m + k_e)/(K_m + k_e)``. Routh's condition
``a tau (1 + r kappa K_m/(K_m + k_e)) > rho`` is, multiplied out,
``r K_m (a kappa tau - 1) + k_e (a tau - 1) + a tau K_m > 0``: with ``a tau >= 1`` and
``a kappa tau >= 1`` (U3) it holds for every stiffness and every ratio ``r``, too low or
too high. With the estimate right, ``b'`` (which the series ``K_m`` keeps within a
factor 2 of ``b`` for ``k_e < K_m``) is the only stiffness left in the response, and the
proportional share ``kappa K_m/(K_m + k_e)`` fades where the surface is stiffer than
the servo, whose resonance is lightly damped there (``a / (2 sqrt(b'))``). Its limits:
the period and the measurement delay (the sampled loop is stable for ``r`` up to
``0.69 / ((1 + 2 delay) dt)`` on the paper's servo, 230 at 1 ms one sample late, 23 at
10 ms: every ``r <= 1`` that (U2) schedules on consistent data, but not a x100 jump at
10 ms before the estimate follows it), a servo whose ``a``, ``b`` and ``K_m`` are not
what the law is told, and the excitation the estimate needs (at rest it freezes, and its
bound drifts up: slower, never less stable).

Units: ``dt``, ``tau`` and ``recovery`` s, ``kappa`` and ``sigmas`` 1, ``K_m``, ``k_min``, ``k_max``
force per length (lb/in or N/m), ``b`` 1/s^2, ``delay`` samples, ``F_min`` force,
``x_min`` length; the estimator's
forgetting's ``memory`` s (``memory / dt`` samples, whatever the period) and its
``excitation_samples``.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from .._numeric import (
    check_params,
    finite_output,
    force_error,
    require_finite,
    select,
)
from .base import Compensator
from .estimation import EstimatorParams, EstimatorState, estimate, initial_state
from .linear import Condition, Linearisation, condition_25, make_condition, pid_fraction

if TYPE_CHECKING:
    from ..models import ServoAxisParams

__all__ = ["DAMPING_PRIOR", "Uniform", "UniformParams", "ratio_bound"]

#: The damping's prior standard deviation, as a time times ``k_max`` (s): 10 us, a damper
#: that hardly counts even on the stiffest surface, so that a spring is slowed less by a
#: third unknown; a damped contact's data lift it within a few samples.
DAMPING_PRIOR = 1e-5


@dataclass(frozen=True, slots=True)
class UniformParams:
    """Uniform force control (U1)-(U2) (module docstring).

    ``tau``: the integral's time constant, ``kappa``: the proportional share (force per
    force); ``K_m``: the servo's position-loop stiffness, ``b``: its free-space gain
    ``K_m / J_m`` (1/s^2), ``a``: its damping (1/s; optional: with it the law knows the
    sampled loop's bound, :func:`ratio_bound`, for (U2h)), ``delay``: the samples by which
    the measured force is late (for (U2c) and (U2h)); ``k_min``, ``k_max``: the
    stiffness range the law is built for (``k_max``, the stiffest, is the start);
    ``sigmas``: how many standard errors above the estimate ``k_s`` is taken;
    ``memory`` (s): the estimator's forgetting, ``lam = 1 - dt / memory`` per sample, so
    that it forgets in the same time at every period (a memory counted in samples, 200
    at 1 ms, took 2 s at 10 ms to follow a stiffness jump, long enough for the loop to
    go unstable); ``F_min``, ``x_min``, ``excitation_samples``, ``reset_ratio``: the
    estimator's (:class:`compliant.control.EstimatorParams`; ``reset_ratio = 1``: a force
    that differs from the model's prediction by more than the prediction itself, a tool
    that slid onto a stiffer material, resets the estimate's covariance, so that ``k_s``
    falls back to ``k_max`` at that sample and the new surface is learnt in a few samples;
    ``inf``: never); ``recovery`` (s): the time constant of the path (U4) that takes the
    command, after such a reset, to where the new surface gives ``F_r`` (0: no path, the
    PI answers the jump).
    """

    dt: float
    K_m: float
    b: float
    k_min: float
    k_max: float
    a: float | None = None
    delay: int = 1
    tau: float = 0.4
    kappa: float = 0.8
    sigmas: float = 2.0
    memory: float = 0.2
    F_min: float = 0.1
    x_min: float = 1e-6
    excitation_samples: int = 20
    reset_ratio: float = 1.0
    recovery: float = 0.2

    def __post_init__(self) -> None:
        check_params(
            self,
            positive=("dt", "K_m", "b", "k_min", "k_max", "tau", "memory", "x_min", "reset_ratio"),
            nonnegative=("kappa", "sigmas", "F_min", "recovery"),
            allow_inf=("reset_ratio",),
        )
        a = self.a
        if a is not None and not np.all((np.asarray(a) >= 1e-100) & (np.asarray(a) < 1e100)):
            raise ValueError(
                f"UniformParams.a must be a number > 0 (1/s, 1e-100 to 1e100), got {a!r}"
            )
        if not (isinstance(self.delay, int) and not isinstance(self.delay, bool)) or self.delay < 0:
            raise ValueError(
                f"UniformParams.delay must be an integer >= 0 (samples), got {self.delay!r}"
            )
        if not np.all(np.asarray(self.memory) > self.dt):
            raise ValueError(
                f"UniformParams: memory ({self.memory!r} s) must exceed the period dt "
                f"({self.dt!r} s): the estimator forgets 1 - dt / memory per sample"
            )
        if not np.all(np.asarray(self.k_min) <= self.k_max):
            raise ValueError(
                f"UniformParams: k_min ({self.k_min!r}) must not exceed k_max ({self.k_max!r})"
            )
        try:  # the estimator's own checks, under this class's name
            _ = self.estimator
        except ValueError as exc:
            raise ValueError(str(exc).replace("EstimatorParams.", "UniformParams.")) from None

    @property
    def estimator(self) -> EstimatorParams:
        """The estimator's parameters: its guess ``k_max``, with a prior variance ``k_max^2``;
        the damping's guess 0, with a prior variance ``(k_max DAMPING_PRIOR)^2``."""
        return EstimatorParams(
            lam=1.0 - self.dt / self.memory,
            P0=self.k_max**2,
            excitation_samples=self.excitation_samples,
            k_e0=self.k_max,
            F_min=self.F_min,
            x_min=self.x_min,
            damping=True,
            P0_c=(self.k_max * DAMPING_PRIOR) ** 2,
            reset_ratio=self.reset_ratio,
        )

    def g(self, k: Any) -> Any:
        """The static force per unit command on stiffness ``k``: ``K_m k / (K_m + k)``."""
        return self.K_m * k / (self.K_m + k)

    def linearise(self, axis: ServoAxisParams, k_e: float) -> Linearisation:
        """The PI (U1) with the estimate converged (``k_s = k_e``)."""
        fraction = pid_fraction(self.kappa / k_e, 1.0 / (self.tau * self.g(k_e)), 0.0, 1.0)
        return Linearisation(*fraction, "admittance", "estimate converged: k_s = k_e")

    def conditions(self, axis: ServoAxisParams, k_e: float) -> list[Condition]:
        """(25) at the converged gains, and the condition for any estimation error."""
        g = self.g(k_e)
        a_tau = axis.a * self.tau
        robust = make_condition(
            "(U3)",
            "a tau >= 1 and a kappa tau >= 1: stable for every stiffness and estimate",
            min(a_tau, a_tau * self.kappa) - 1.0 + 1e-12,
        )
        return [condition_25(axis, k_e, self.kappa / k_e, 1.0 / (self.tau * g)), robust]


def ratio_bound(p: UniformParams) -> float:
    """The largest ratio ``r`` of true to assumed stiffness at which the sampled loop (the
    servo (1) with ``p.a``, ``p.b``, ``p.K_m``, the law's gains frozen at ``k_s = k_e / r``,
    ``p.delay`` samples late, at ``p.dt``: :func:`compliant.analysis.sampled_poles`) is
    stable: bisection in ``log r`` up to 1e6, the least over ``k_min``, ``sqrt(k_min
    k_max)`` and ``k_max``. 230 on the paper's servo at 1 ms one sample late
    (docs/uniformity.md: ``0.69 / ((1 + 2 delay) dt)``); 1 where the loop is not stable
    even with the estimate right (gains too fast for the servo: ``compliant analyze``
    says so), so that (U2h) holds ``k_max``."""
    from ..analysis import sampled_poles
    from ..models import ServoAxisParams

    if p.a is None:
        raise ValueError("UniformParams.a (the servo's damping) is needed for the sampled bound")
    servo = ServoAxisParams.from_ab(p.a, p.b, p.K_m)

    def stable(k_e: float, r: float) -> bool:
        k_s = k_e / r
        law = Linearisation(
            *pid_fraction(p.kappa / k_s, 1.0 / (p.tau * p.g(k_s)), 0.0, 1.0), "", ""
        )
        return bool(np.max(np.abs(sampled_poles(servo, law, k_e, p.dt, delay=p.delay))) < 1.0)

    bounds = []
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")  # parameters at the edge of a float's range
        for k_e in (p.k_min, math.sqrt(p.k_min * p.k_max), p.k_max):
            if not stable(k_e, 1.0):
                return 1.0
            lo, hi = 0.0, 6.0  # log10 r
            for _ in range(30):
                mid = (lo + hi) / 2.0
                lo, hi = (mid, hi) if stable(k_e, 10.0**mid) else (lo, mid)
            bounds.append(10.0**lo)
    return min(bounds)


#: (U4) answers a jump to more than this many times the setpoint; the PI a smaller one
#: (x2 and x10 jumps: the PI back within 5% 10 to 80% sooner than the path, without
#: losing contact: an independent review's runs).
JUMP = 20.0

#: The fields :func:`ratio_bound` depends on (beyond ``delay``, an integer).
_BOUND_FIELDS = ("dt", "K_m", "b", "a", "k_min", "k_max", "tau", "kappa")


def _held(p: UniformParams) -> Any:
    """The least ``k_s`` (U2h) holds: ``k_max / R`` (:func:`ratio_bound`), ``k_max`` where
    the servo's ``a`` is not told; elementwise for a batch's parameter arrays."""
    if p.a is None:
        return p.k_max
    values = np.broadcast_arrays(*(np.asarray(getattr(p, n), dtype=float) for n in _BOUND_FIELDS))
    if values[0].ndim == 0:
        return p.k_max / ratio_bound(p)
    held, known = np.empty(values[0].shape), {}
    for index in np.ndindex(held.shape):
        key = tuple(float(v[index]) for v in values)
        if key not in known:
            one = replace(p, **dict(zip(_BOUND_FIELDS, key, strict=True)))  # type: ignore[arg-type]
            known[key] = one.k_max / ratio_bound(one)
        held[index] = known[key]
    return held


@dataclass(slots=True)
class UniformState(EstimatorState):
    steps: int = 0  # samples taken since reset
    e: Any = 0.0
    rate: Any = 0.0  # e / (tau g(k_s)), the integrand
    integral: Any = 0.0
    k_s: Any = 0.0  # the scheduled stiffness (U2)
    x_f: Any = 0.0
    phase: Any = 0  # (U4): 1 on the path after a reset, 0 the PI
    F_jump: Any = 0.0  # the largest force from the reset until the estimate is confident,
    F_before: Any = 0.0  # and the one before the reset
    x_from: Any = 0.0  # the command before the reset
    since: Any = 0.0  # s since the reset, or since the estimate was confident
    k_to: Any = 0.0  # the confident estimate the path's end is set on (0: not yet)


class Uniform(Compensator):
    """Uniform force control: PI admittance (U1) scheduled on the estimated stiffness (U2),
    with the recovery (U4) after a stiffness jump.

    Inputs: the setpoint ``F_r``, the measured force ``F``, the tool's measured position
    ``x`` along the axis from the nominal surface (penetration) and its velocity ``v``.

    >>> c = Uniform(UniformParams(dt=0.001, K_m=1e4, b=25.0, k_min=1.0, k_max=1e5))
    >>> round(c.step(10.0, 0.0, 0.0, 0.0) * 1e4, 4), c.state.k_s  # no data: k_max; 1e-4 in
    (0.8, 100000.0)
    """

    mode = "admittance"
    inputs = ("F_r", "F", "x", "v")
    signal_names = ("e", "k_e_hat", "k_e_sigma", "c_e_hat", "k_s", "x_f")
    gains = ("k_e_hat", "k_s")
    integrals = ("integral",)

    def __init__(self, params: UniformParams) -> None:
        self._estimator = params.estimator  # before the state is made
        super().__init__(params)
        self._h = params.dt / 2.0
        # (U2c)'s k_c per unit of damping, s^-1: kappa b (delay + 1/2) dt / (pi/6)
        self._k_per_c = params.kappa * params.b * (params.delay + 0.5) * params.dt / (math.pi / 6)
        self._k_held = _held(params)
        # (U4)'s path per sample: 1 - exp(-dt / recovery), 0 without a path
        T = np.where(np.asarray(params.recovery) > 0.0, params.recovery, np.inf)
        alpha = -np.expm1(-np.asarray(params.dt) / T)
        self._alpha = float(alpha) if alpha.ndim == 0 else alpha

    def _initial_state(self) -> UniformState:
        state = UniformState()
        initial_state(self._estimator, state)
        state.k_s = self.params.k_max
        return state

    def step(self, F_r: Any, F: Any, x: Any, v: Any) -> Any:
        """One sample: setpoint ``F_r``, measured force ``F``, position ``x`` (from the
        nominal surface) and velocity ``v`` in, ``x_f`` out."""
        e = force_error(F_r, F)
        require_finite(x, "position x")
        require_finite(v, "velocity v")
        s, p = self.state, self.params
        F_before, x_f_before, resets = s.F_last, s.x_f, s.resets
        estimate(self._estimator, s, F, x, v)
        upper = s.k_e_hat + p.sigmas * s.k_e_sigma
        k_s = select(upper < p.k_max, upper, p.k_max)
        k_s = select(s.k_e_hat > k_s, s.k_e_hat, k_s)  # stiffer than k_max: the data say so
        k_s = select(k_s > p.k_min, k_s, p.k_min)
        c_e = select(s.c_e_hat > 0.0, s.c_e_hat, 0.0)
        k_c = self._k_per_c * c_e  # (U2c)
        k_s = select(k_c > k_s, k_c, k_s)
        # a stiffness no surface has (below 0) is no knowledge: the safe end, k_max
        held = select(s.k_s > self._k_held, s.k_s, self._k_held)
        s.k_s = select(upper > 0.0, k_s, held)
        g = p.g(s.k_s)
        rate = e / (p.tau * g)
        if s.steps:
            s.integral += self._h * (rate + s.rate)
        s.e, s.rate = e, rate
        s.steps += 1
        s.x_f = p.kappa * e / s.k_s + s.integral
        self._recover(F_r, e, F, F_before, x_f_before, s.resets != resets)
        return finite_output(s.x_f, self)

    def _recover(
        self, F_r: Any, e: Any, F: Any, F_before: Any, x_f_before: Any, reset: Any
    ) -> None:
        """(U4): after a reset (module docstring) from rest on the setpoint (within 10%) to
        more than ``JUMP`` times it, the command along a first-order path to where the new
        surface gives ``F_r``: on the stiffest surface the estimate allows (``k_s``) until
        it is confident, then on its estimate, frozen; the PI's integral set so that its
        output is the command. The PI goes on from it, bumplessly, once the force is down
        to the setpoint or ``5 recovery`` s after the estimate was confident (or after the
        reset, if it never is). ``F_jump`` is the largest force until then (a filtered
        sensor's jump takes some samples)."""
        s, p = self.state, self.params
        if (reset is False or reset is np.False_) and isinstance(s.phase, int) and not s.phase:
            return  # one loop, on the PI: the usual sample
        holding = abs(F_before - F_r) <= 0.1 * abs(F_r)  # at rest on its setpoint
        start = reset & holding & (JUMP * abs(F_r) < F) & (p.recovery > 0.0)
        sure = (s.phase == 1) & (s.k_to == 0.0) & (s.k_e_sigma < 0.1 * s.k_e_hat)
        s.F_jump = select(start, F, select((s.k_to == 0.0) & (s.F_jump < F), F, s.F_jump))
        s.k_to = select(start, 0.0, select(sure, s.k_e_hat, s.k_to))
        s.since = select(start | sure, 0.0, s.since + p.dt)
        s.F_before = select(start, F_before, s.F_before)
        s.x_from = select(start, x_f_before, s.x_from)
        over = (s.since >= 5.0 * p.recovery) | (e >= 0.0)
        s.phase = select(start, 1, select(over, 0, s.phase))
        k_to = select(s.k_to == 0.0, s.k_s, s.k_to)
        to = s.x_from + (F_r - s.F_jump) / k_to + (F_r - s.F_before) / p.K_m
        path = x_f_before + self._alpha * (to - x_f_before)
        s.x_f = select(s.phase == 1, path, s.x_f)
        s.integral = select(s.phase == 1, s.x_f - p.kappa * e / s.k_s, s.integral)
