"""A supervisor around any compensator: command limits, sensor faults and a force stop.

It wraps a compensator without changing its code and has the same ``step`` (plus an
optional sample ``counter``), so a loop runs it in place of the compensator. Per sample:

1. **Measurement faults.** ``F = None`` is a dropped sample, as is a ``counter`` that does
   not advance (stale; one that jumps back by more than ``COUNTER_WINDOW`` has wrapped);
   up to ``max_dropped`` in a row are bridged by the last good value, one more is a
   fault. A non-finite ``F`` (or setpoint, or reference) is a fault at once, and so is a
   non-finite output of the compensator (its state is put back as it was).
2. **Force stop.** ``|F| > F_stop`` is a fault (a reflex, as libfranka's).
3. **Fault state** (latched until :meth:`clear`): the compensator is no longer stepped; the
   command is held (``stop = "hold"``), or retracts from the surface at ``retract_speed``
   (``"retract"``), within the rate and acceleration limits. Never a silent zero, never a
   NaN passed on.
4. **Command limits** on ``x_f``: magnitude ``x_f_max``, rate ``rate_max`` and acceleration
   ``accel_max`` per sample, with braking so the acceleration limit never forces the
   magnitude limit to be overshot, and a target out of reach chased without overshoot
   (:func:`limit_command`). A command already within every limit comes out
   bit-identical. The compensator's integrals keep a share of each sample's step that
   falls from 1 to 0 as the limited command lags its target (:func:`integration`,
   :func:`windup_lag`: anti-windup, graded so that it never switches sample by sample).

Floats for one loop; arrays of independent loops for the compiled engine
(:meth:`Supervisor._step_loops`, the same rules loop by loop).

Like libfranka's reflexes, this is not a certified safety function (docs/safety.md).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field, fields
from typing import Any, Literal

import numpy as np

from .._numeric import NonFiniteError, check_params, namespace, select, traced
from .base import Compensator, Wrapper

__all__ = ["COUNTER_WINDOW", "KINDS", "Fault", "Supervisor", "SupervisorParams", "limit_command"]

#: The kinds of fault, by the code a supervisor of arrays of loops keeps (0: none).
KINDS = ("non-finite", "dropout", "stale", "force")
_KIND = {kind: code for code, kind in enumerate(KINDS, 1)}

#: A sample counter behind the last one by at most this many is stale; one further back
#: has wrapped (a 16-bit counter passing 65535) or restarted, and counts as new.
COUNTER_WINDOW = 1024


def _finite_float(value: Any) -> float | None:
    """``value`` as a finite float (any real number type, numpy's included), else None."""
    if type(value) is float:  # the loop's own floats: no abstract-class check (the fast path)
        return value if value - value == 0.0 else None
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        return None
    try:
        number = float(value)
    except OverflowError:
        return None
    return number if math.isfinite(number) else None


@dataclass(frozen=True, slots=True)
class SupervisorParams:
    """Limits of the supervised loop (units of the compensator: inch, lb, s in the paper's).

    ``x_f_max`` (in), ``rate_max`` (in/s) and ``accel_max`` (in/s^2) bound the command
    ``x_f``; ``F_stop`` (lb) is the force stop; ``retract_speed`` and ``approach_speed``
    are in in/s, ``contact_force`` in lb, ``F_stop_lead`` in s; the period is the
    compensator's ``params.dt``. ``inf`` switches a limit off. The force stop fires
    when ``F + F_stop_lead dF/dt`` exceeds ``F_stop`` (``dF/dt`` from the last two good
    samples): a lead of about the servo's lag stops a force that is about to cross.

    Admittance only: ``|F| <= contact_force`` (> 0 to enable) is out of contact: the
    compensator is not stepped (its integrals and adaptation freeze) and ``x_f`` moves
    toward the surface at ``approach_speed`` (or holds, if that is ``inf``); the distance
    so moved is added to the compensator's command from then on (a bumpless hand-over:
    taken as it stood, the command undid the approach at every sample the sensor's noise
    put above ``contact_force``). The first
    ``tare_samples`` samples, taken in free space, are averaged into a bias that is
    subtracted from every later one; ``x_f`` holds meanwhile.

    ``gain_bounds``: ``((name, low, high), ...)`` for adaptive gains of the compensator's
    state (``beta``, ``alpha``, ``g``, ``k_p``, ``k_d``, ``k_v``). Projection: a sample whose
    adaptation would carry a gain out of its bounds does not integrate (the compensator's
    integrals are held), so a gain is never driven further out than one sample's step.
    """

    x_f_max: float = math.inf
    rate_max: float = math.inf
    accel_max: float = math.inf
    F_stop: float = math.inf
    stop: Literal["hold", "retract"] = "hold"
    retract_speed: float = 0.5
    max_dropped: int = 19
    F_stop_lead: float = 0.0
    contact_force: float = 0.0
    approach_speed: float = math.inf
    tare_samples: int = 0
    gain_bounds: tuple[tuple[str, float, float], ...] = ()

    def __post_init__(self) -> None:
        check_params(
            self,
            positive=(
                "x_f_max",
                "rate_max",
                "accel_max",
                "F_stop",
                "retract_speed",
                "approach_speed",
            ),
            nonnegative=("contact_force", "F_stop_lead"),
            allow_inf=("x_f_max", "rate_max", "accel_max", "F_stop", "approach_speed"),
        )
        if self.stop not in ("hold", "retract"):
            raise ValueError(
                f"SupervisorParams.stop must be 'hold' or 'retract', got {self.stop!r}"
            )
        for i, bound in enumerate(self.gain_bounds):
            if len(bound) != 3 or not isinstance(bound[0], str) or not bound[1] < bound[2]:
                raise ValueError(
                    f"SupervisorParams.gain_bounds[{i}] must be (name, low < high), got {bound!r}"
                )
        for name in ("max_dropped", "tare_samples"):
            value = getattr(self, name)
            if not isinstance(value, int) or isinstance(value, bool) or value < 0:
                raise ValueError(f"SupervisorParams.{name} must be an integer >= 0, got {value!r}")


@dataclass(frozen=True, slots=True)
class Fault:
    """A fault the supervisor raised: at which sample, of which kind, with what value."""

    sample: int
    kind: str  # "non-finite", "dropout", "stale", "force"
    detail: str


@dataclass(slots=True)
class SupervisorState:
    steps: int = 0  # samples seen
    x_f: float = 0.0  # the command last output
    rate: float = 0.0  # its rate over the last sample
    command: float = math.nan  # the compensator's last command (NaN: not stepped last sample)
    last_F: float | None = None  # last good measurement
    last_counter: int | None = None
    dropped: int = 0  # dropped or stale samples in a row
    faulted: bool = False
    faults: list[Fault] = field(default_factory=list)
    bias: float = 0.0  # tared from the first samples
    blend: float = 0.0  # output offset left by a retune, fading out
    blend_step: float = 0.0
    approached: Any = 0.0  # how far approaches moved x_f: added to the compensator's command
    kind: Any = 0  # arrays of loops: the latched fault's kind (KINDS), 0 for none
    since: Any = -1  # arrays of loops: the sample it was raised at
    began: Any = False  # arrays of loops: the compensator has been stepped

    @classmethod
    def of_loops(cls, n: int) -> SupervisorState:
        """The state of ``n`` independent loops before their first sample (arrays): no
        good measurement yet (``last_F`` NaN, ``last_counter`` -1), nothing latched."""
        return cls(
            x_f=np.zeros(n),  # type: ignore[arg-type]
            rate=np.zeros(n),  # type: ignore[arg-type]
            command=np.full(n, np.nan),  # type: ignore[arg-type]
            last_F=np.full(n, np.nan),  # type: ignore[arg-type]
            last_counter=np.full(n, -1),  # type: ignore[arg-type]
            dropped=np.zeros(n, dtype=np.int64),  # type: ignore[arg-type]
            faulted=np.zeros(n, dtype=bool),  # type: ignore[arg-type]
            kind=np.zeros(n, dtype=np.int64),
            since=np.full(n, -1),
            bias=np.zeros(n),  # type: ignore[arg-type]
            began=np.zeros(n, dtype=bool),
            approached=np.zeros(n),
        )


#: The fields of :meth:`SupervisorState.of_loops` that change from sample to sample.
LOOP_STATE = (
    *("x_f", "rate", "command", "last_F", "last_counter", "dropped"),
    *("faulted", "kind", "since", "bias", "began", "approached"),
)


def limit_command(
    target: Any,
    x: Any,
    v: Any,
    dt: float,
    x_max: float,
    v_max: float,
    a_max: float,
    target_rate: Any,
) -> tuple[Any, Any]:
    """The next ``(x, v)`` toward ``target`` within ``|x| <= x_max``, ``|v| <= v_max`` and
    ``|dv| <= a_max dt`` per sample, braking so that the magnitude bound is reached at rest
    and the target is met without overshoot.

    A ``target`` reachable this sample within every limit, at a speed from which the
    target's own (``target_rate``) is one sample's acceleration away, is returned exactly:
    a command that moves within the limits comes out bit-identical. One that is not is
    chased: the speed is the target's own (``target_rate``, what the target is
    doing: the law's rate, 0 for a command that holds, the speed of a retract) plus the
    closing speed from which the sampled deceleration ``a`` still meets it, clipped to the
    limits (a target faster than the rate limit is met at that limit). The closing speed
    ``w`` at the gap ``d`` (to where the target was a sample
    ago, ``target - target_rate dt``: the same instant as ``x``) solves
    ``d = w dt + w^2/(2 a) + w dt``: this sample's travel plus a bound on the distance
    braking still needs, so that it stays feasible at every later sample (the magnitude
    bound is braked for by the same rule). Near the target, ``w`` is about
    ``d / (2 dt)``: the gap halves in a sample, and the next sample lands on the target
    within the limits. A limiter that
    jumped at the target at full speed instead overshot it and hunted at full
    acceleration around a moving one (bang-bang, chattering, and a command whose value
    depended on the CPU's rounding).

    Where the bounds conflict (a command already too fast when the limits were set), the
    acceleration limit wins. Floats, or arrays of loops (``target``, ``x``, ``v``,
    ``target_rate``) under the same limits.
    """
    if isinstance(target, float) and isinstance(x, float) and isinstance(v, float):
        minimum, maximum, sqrt = min, max, math.sqrt  # one loop: Python's own, the fastest
        sign = math.copysign
    else:
        xp = namespace(target, x, v)
        minimum, maximum, sqrt, sign = xp.minimum, xp.maximum, xp.sqrt, xp.copysign
    v_raw = (target - x) / dt
    lo, hi = maximum(-v_max, v - a_max * dt), minimum(v_max, v + a_max * dt)
    braking = math.isfinite(a_max)
    if braking:
        ad = 2.0 * a_max * dt
        if math.isfinite(x_max):
            hi = minimum(hi, sqrt(ad * ad + 2.0 * a_max * maximum(0.0, x_max - x)) - ad)
            lo = maximum(lo, ad - sqrt(ad * ad + 2.0 * a_max * maximum(0.0, x_max + x)))
    inside = (abs(target) <= x_max) & (lo <= v_raw) & (v_raw <= hi)
    inside = inside & (abs(v_raw - target_rate) <= a_max * dt)  # and it can stay on it
    if inside is True:
        return target, v_raw
    if braking:  # chase: the target's own rate plus the speed that closes on it at rest
        gap = target - target_rate * dt - x  # to where the target was a sample ago
        closing = sqrt(ad * ad + 2.0 * a_max * abs(gap)) - ad
        v_aim = minimum(maximum(target_rate, -v_max), v_max) + sign(closing, gap)
    else:
        v_aim = v_raw
    v_new = minimum(maximum(v_aim, lo), hi)
    v_new = minimum(maximum(v_new, v - a_max * dt), v + a_max * dt)  # a conflict: acceleration wins
    x_new = minimum(maximum(x + v_new * dt, -x_max), x_max)
    return select(inside, target, x_new), select(inside, v_raw, (x_new - x) / dt)


#: The samples of travel at the limits a command may lag its target by and still integrate.
WINDUP_SAMPLES = 20


def integration(x_f: Any, target: Any, lag: float) -> Any:
    """How much of a sample's integration to keep (anti-windup), from 1 to 0 as the
    limited command ``x_f`` falls behind ``target`` by 0 to ``lag``: graded, so that a
    command at the edge of a limit is not switched between integrating and holding from
    one sample to the next (which made the law's command jump by its integral's step,
    and the limiter hunt it at full acceleration)."""
    kept = 1.0 - abs(target - x_f) / lag
    return max(0.0, kept) if isinstance(kept, float) else namespace(kept).maximum(0.0, kept)


def windup_lag(params: SupervisorParams, dt: float) -> float:
    """The lag behind its target at which a limited command stops integrating: what the
    rate limit travels in ``WINDUP_SAMPLES`` samples (``rate_max`` times their time), else
    what the acceleration limit travels in them from rest, else rounding at the
    magnitude limit (``1e-9 x_f_max``).

    Why so many samples: where the share falls from 1 to 0 over a lag ``d``, a sample's
    integration that moves the law's command by ``s`` feeds back on the next sample's lag
    with the gain ``s / d``: held at the rate limit the lag then changes as
    ``d' = d (1 - s/d)``, chased as ``d' = d (1/2 - s/d)``, and the command hunts at full
    acceleration unless ``s < 1.5 d``. Over 20 samples that leaves the law's integration a
    rate of 30 times the rate limit; the windup it tolerates is 20 samples of travel
    (20 ms at 1 kHz)."""
    window = WINDUP_SAMPLES * dt
    for scale in (
        params.rate_max * window,
        0.5 * params.accel_max * window * window,
        1e-9 * params.x_f_max,
    ):
        if math.isfinite(scale):
            return scale
    return math.inf  # nothing limits: the command is its target


class Supervisor(Wrapper):
    """Supervises ``compensator`` (module docstring); ``step(*inputs, counter=None)``.

    >>> from compliant.control import AdaptivePI, AdaptivePIParams
    >>> pi = AdaptivePI(AdaptivePIParams(dt=0.001, k_p0=0.004, k_i=0.1, alpha=1e-4))
    >>> sup = Supervisor(pi, SupervisorParams(rate_max=1.0, F_stop=50.0))
    >>> sup.step(10.0, 0.0)     # x_f of the PI would be 0.014; 1 in/s allows 0.001 a sample
    0.001
    >>> sup.step(10.0, float("nan")), sup.faulted, sup.faults[0].kind
    (0.001, True, 'non-finite')
    """

    def __init__(self, compensator: Compensator, params: SupervisorParams) -> None:
        super().__init__(compensator)
        self.inputs = compensator.inputs  # type: ignore[misc]
        self.sup = params
        self.dt = compensator.params.dt  # the period: the compensator's
        self._retract = -1.0 if compensator.mode == "admittance" else 1.0  # away from the surface
        self._F_index = compensator.inputs.index("F")
        self._others = tuple(i for i in range(len(compensator.inputs)) if i != self._F_index)
        for name, _, _ in params.gain_bounds:
            if name not in compensator.integrals and not hasattr(compensator.state, name):
                raise ValueError(
                    f"Supervisor: {type(compensator).__name__} has no gain {name!r} to bound"
                )
            if not compensator.integrals:
                raise ValueError(
                    f"Supervisor: {type(compensator).__name__} adapts nothing by integration"
                )
        self._held = (*compensator.integrals, *(b[0] for b in params.gain_bounds))
        self._lag = windup_lag(params, self.dt)
        self.supervision = SupervisorState()
        self._old: Compensator | None = None  # the compensator before a retune, for one sample
        self._blend_samples = 1
        self._poisoned = False  # the compensator's output went non-finite: reset on clear

    @property
    def faulted(self) -> bool:
        return self.supervision.faulted

    @property
    def faults(self) -> list[Fault]:
        return self.supervision.faults

    def reset(self, state: Any = None) -> None:
        """Reset the compensator and the supervision (faults cleared)."""
        self.inner.reset(state)
        self.supervision = SupervisorState()
        self._poisoned = False

    def clear(self) -> None:
        """Acknowledge the faults and resume stepping the compensator from where it stopped
        (from its initial state if it had given a non-finite output)."""
        s = self.supervision
        s.faulted, s.dropped = False, 0
        if self._poisoned:
            self.inner.reset()
            self._poisoned = False

    def _fault(self, kind: str, detail: str) -> None:
        s = self.supervision
        s.faulted = True
        s.faults.append(Fault(s.steps, kind, detail))

    def _measurement(self, F: Any, counter: int | None) -> float | None:
        """The force to use this sample, or None when the loop must not step (a fault)."""
        s, p = self.supervision, self.sup
        stale = (
            counter is not None
            and s.last_counter is not None
            and 0 <= s.last_counter - counter <= COUNTER_WINDOW
        )
        if F is None or stale:
            s.dropped += 1
            if s.dropped > p.max_dropped or s.last_F is None:
                self._fault(
                    "stale" if stale else "dropout",
                    f"{s.dropped} samples without a new measurement",
                )
                return None
            return s.last_F
        F = _finite_float(F)
        if F is None:
            self._fault("non-finite", f"F = {F!r:.60}")
            return None
        rate = 0.0 if s.last_F is None else (F - s.last_F) / self.dt
        s.dropped, s.last_F = 0, F
        if counter is not None:
            s.last_counter = counter
        if abs(F) > p.F_stop:
            self._fault("force", f"|F| = {abs(F):.6g} > F_stop = {p.F_stop:.6g}")
            return None
        predicted = abs(F + p.F_stop_lead * rate)
        if predicted > p.F_stop:
            self._fault(
                "force",
                f"|F + F_stop_lead dF/dt| = {predicted:.6g} > F_stop = {p.F_stop:.6g} "
                f"(|F| = {abs(F):.6g} rising at {rate:.6g}/s)",
            )
            return None
        return F

    def retune(self, params: Any, blend_time: float = 0.5) -> None:
        """Change the compensator's parameters while running, bumplessly.

        The compensator is rebuilt with ``params`` on a copy of its state; at the next
        sample the difference between what the old and the new compensator command is
        kept as an offset that fades out linearly over ``blend_time``: no jump in ``x_f``.
        """
        if not (math.isfinite(blend_time) and blend_time > 0):
            raise ValueError(f"retune: blend_time must be finite and > 0, got {blend_time!r}")
        if not math.isclose(params.dt, self.dt, rel_tol=1e-12):
            raise ValueError(f"retune: dt {params.dt} differs from the loop's {self.dt}")
        self._old, self.inner = self.inner, self.inner.retuned(params)
        self._blend_samples = max(1, round(blend_time / self.dt))

    def _compensate(self, args: list[Any]) -> float | None:
        """The compensator's command, with a retune's offset fading out; ``None`` (and a
        fault) if the compensator's output is not finite."""
        s = self.supervision
        try:
            x = float(self.inner.step(*args))
            old = self._old
            if old is not None:  # first sample after a retune: measure the offset to fade
                s.blend = float(old.step(*args)) - x
                s.blend_step = s.blend / self._blend_samples
                self._old = None
        except NonFiniteError as exc:
            self._fault("non-finite", f"compensator output: {exc}")
            self._poisoned = True
            return None
        if s.blend:
            x += s.blend
            s.blend = s.blend - s.blend_step if abs(s.blend) > abs(s.blend_step) else 0.0
        return x

    def step(self, *inputs: Any, counter: int | None = None) -> Any:
        """One supervised sample; the inputs are the compensator's (``F`` may be None).
        Arrays of loops: :meth:`_step_loops`."""
        F = inputs[self._F_index]
        if not isinstance(F, float) and (isinstance(F, np.ndarray) or traced(F)):
            return self._step_loops(inputs, counter)
        s, p = self.supervision, self.sup
        target, frozen, target_rate = s.x_f, None, 0.0
        command: float | None = None
        approaching = False
        if not s.faulted:
            F = self._measurement(inputs[self._F_index], counter)
            if F is not None and any(_finite_float(inputs[i]) is None for i in self._others):
                self._fault("non-finite", f"inputs {inputs!r:.80}")
                F = None
            if F is not None and s.steps < p.tare_samples:  # taring: free-space samples, x_f held
                s.bias += (F - s.bias) / (s.steps + 1)
            elif F is not None:
                F -= s.bias
                if self.mode == "admittance" and p.contact_force > 0 and abs(F) <= p.contact_force:
                    if math.isfinite(p.approach_speed):  # out of contact: a defined approach
                        target = s.x_f + p.approach_speed * self.dt
                        target_rate = p.approach_speed
                        approaching = True
                else:
                    frozen = self.inner.snapshot(self._held)
                    args = list(inputs)
                    args[self._F_index] = F
                    command = self._compensate(args)
                    if command is None:  # the state it left is restored; the command holds
                        self.inner.restore(frozen)
                        frozen = None
                    else:
                        target = command + s.approached  # bumpless after an approach
                        if s.command == s.command:  # stepped last sample too: its rate
                            target_rate = (command - s.command) / self.dt
        s.command = math.nan if command is None else command
        if s.faulted and p.stop == "retract":
            target_rate = self._retract * p.retract_speed
            target = s.x_f + target_rate * self.dt
        x_f = s.x_f
        s.x_f, s.rate = limit_command(
            target, s.x_f, s.rate, self.dt, p.x_f_max, p.rate_max, p.accel_max, target_rate
        )
        if approaching:
            s.approached += s.x_f - x_f
        outward = (
            frozen is not None
            and bool(p.gain_bounds)
            and any(
                (value > hi and value > frozen[name]) or (value < lo and value < frozen[name])
                for name, lo, hi in p.gain_bounds
                for value in (getattr(self.inner.state, name),)
            )
        )
        if frozen:  # anti-windup (graded with the lag), projection on the bounds (whole)
            kept = 0.0 if outward else integration(s.x_f, target, self._lag)
            if kept < 1.0:
                self.inner.restore(_integrated(frozen, self.inner.snapshot(self._held), kept))
        s.steps += 1
        return s.x_f

    def _step_loops(self, inputs: tuple[Any, ...], counter: Any = None) -> Any:
        """:meth:`step` for arrays of independent loops (the compiled engine's), from the
        state :meth:`SupervisorState.of_loops`; no retune. ``counter``: each loop's sample
        counter, below 0 where no measurement came (``F = None`` of one loop), or None.
        The same rules, loop by loop:
        the compensator is stepped for every loop and put back, whole, where a loop must
        not step (faulted, a fault this sample, taring, out of contact), its integrals
        where its command is not finite or is limited (anti-windup) or a gain leaves its
        bounds (projection). Where loops may start at different samples (taring, an
        approach), the compensator is stepped twice, as at its first sample and as at a
        later one, and each loop takes its own. The fault is latched as ``kind``
        (:data:`KINDS`, 1-based) and ``since`` (its sample), for each loop.
        ``tests/supervisor_test.py`` holds it to :meth:`step` bit for bit on the same
        inputs, ``tests/compiled_test.py`` in the compiled engine's closed loops."""
        s, p, law = self.supervision, self.sup, self.inner
        F = inputs[self._F_index]
        xp = namespace(*inputs)
        fresh = ~s.faulted
        finite_F = xp.isfinite(F)
        others = xp.ones_like(finite_F)
        for i, value in enumerate(inputs):
            if i != self._F_index:
                others = others & xp.isfinite(value)
        if counter is None:
            missing = stale = xp.zeros_like(fresh)
        else:  # a counter below 0: no measurement this sample (F is not read)
            last: Any = s.last_counter  # an array of loops' counters, -1 for none yet
            behind = last - counter
            stale = (counter >= 0) & (last >= 0) & (behind >= 0)
            stale = stale & (behind <= COUNTER_WINDOW)
            missing = (counter < 0) | stale
        s.dropped = xp.where(fresh & missing, s.dropped + 1, s.dropped)
        lost = fresh & missing & ((s.dropped > p.max_dropped) | xp.isnan(s.last_F))  # a fault
        bridged = fresh & missing & ~lost  # the last good force stands in, unchecked
        known = fresh & ~missing & finite_F  # a measurement taken: the last good one
        rate = xp.where(xp.isnan(s.last_F), 0.0, (F - s.last_F) / self.dt)
        s.dropped = xp.where(known, 0, s.dropped)
        s.last_F = xp.where(known, F, s.last_F)
        if counter is not None:
            s.last_counter = xp.where(known, counter, s.last_counter)
        force = known & ((xp.abs(F) > p.F_stop) | (xp.abs(F + p.F_stop_lead * rate) > p.F_stop))
        F = xp.where(bridged, s.last_F, F)
        usable = ((known & ~force) | bridged) & others
        taring = usable & (s.steps < p.tare_samples)  # free-space samples: the bias
        s.bias = xp.where(taring, s.bias + (F - s.bias) / (s.steps + 1), s.bias)
        F = F - s.bias
        approach = self.mode == "admittance" and p.contact_force > 0
        away = usable & ~taring & (xp.abs(F) <= p.contact_force)  # out of contact
        if not approach:
            away = xp.zeros_like(usable)
        stepped = usable & ~taring & ~away
        names = tuple(f.name for f in fields(law.state) if f.name != "steps")  # "started"
        before = _copies(
            xp, law.snapshot(names), xp.shape(F)
        )  # numpy's arrays are updated in place
        args = list(inputs)
        args[self._F_index] = F
        args = [xp.where(stepped, value, 0.0) for value in args]  # a loop's own inputs only
        if approach or p.tare_samples:  # a loop's first step may be any sample
            law.state.steps = 0
            first, first_state = law.step(*args), law.snapshot(names)
            law.restore(_copies(xp, before, xp.shape(F)))
            law.state.steps = 1
            command = xp.where(s.began, law.step(*args), first)
            law.restore(
                {n: xp.where(s.began, v, first_state[n]) for n, v in law.snapshot(names).items()}
            )
            s.began = s.began | stepped
        else:
            command = law.step(*args)
        diverged = stepped & ~xp.isfinite(command)
        kept = stepped & ~diverged
        after = law.snapshot(names)
        law.restore({n: xp.where(stepped, after[n], before[n]) for n in names})
        law.restore({n: xp.where(diverged, before[n], getattr(law.state, n)) for n in self._held})
        kind = xp.where(
            lost, xp.where(stale, _KIND["stale"], _KIND["dropout"]), _KIND["non-finite"]
        )
        kind = xp.where(force, _KIND["force"], kind)
        now = fresh & ~(kept | taring | away)
        s.kind = xp.where(now, kind, s.kind)
        s.since = xp.where(now, s.steps, s.since)
        s.faulted = s.faulted | now
        target = xp.where(kept, command + s.approached, s.x_f)  # bumpless after an approach
        followed = kept & ~xp.isnan(s.command)  # stepped last sample too: the law's rate
        target_rate = xp.where(followed, (command - s.command) / self.dt, 0.0)
        s.command = xp.where(kept, command, xp.nan)
        if approach and math.isfinite(p.approach_speed):  # out of contact: toward the surface
            target = xp.where(away, s.x_f + p.approach_speed * self.dt, target)
            target_rate = xp.where(away, p.approach_speed, target_rate)
        if p.stop == "retract":
            retract = self._retract * p.retract_speed
            target = xp.where(s.faulted, s.x_f + retract * self.dt, target)
            target_rate = xp.where(s.faulted, retract, target_rate)
        x_f = s.x_f
        s.x_f, s.rate = limit_command(
            target, s.x_f, s.rate, self.dt, p.x_f_max, p.rate_max, p.accel_max, target_rate
        )
        if approach and math.isfinite(p.approach_speed):
            approaching = away & ~s.faulted
            s.approached = xp.where(approaching, s.approached + (s.x_f - x_f), s.approached)
        outward = xp.zeros_like(kept)  # projection on the gains' bounds: hold whole
        for name, lo, hi in p.gain_bounds:
            value, old = after[name], before[name]
            outward = outward | ((value > hi) & (value > old)) | ((value < lo) & (value < old))
        share = xp.where(outward, 0.0, integration(s.x_f, target, self._lag))  # anti-windup
        share = xp.where(kept, share, 1.0)
        law.restore(_integrated(before, law.snapshot(self._held), share))
        s.steps += 1
        return s.x_f


def _integrated(before: dict[str, Any], after: dict[str, Any], share: Any) -> dict[str, Any]:
    """The state fields integrated by ``share`` (0 to 1) of a sample's step from ``before``
    to ``after``: ``before`` at 0, ``after`` itself at 1."""
    if isinstance(share, float):
        if share <= 0.0:
            return before
        return {n: before[n] + share * (after[n] - before[n]) for n in after}
    xp = namespace(share)
    return {
        n: xp.where(
            share >= 1.0,
            after[n],
            xp.where(share <= 0.0, before[n], before[n] + share * (after[n] - before[n])),
        )
        for n in after
    }


def _copies(xp: Any, values: dict[str, Any], shape: tuple[int, ...]) -> dict[str, Any]:
    """Arrays of ``shape`` of ``values``, not views: a numpy step updates in place."""
    return {k: xp.array(xp.broadcast_to(v, shape), copy=True) for k, v in values.items()}
