"""The compiled engine: ``n`` one-axis loops stepped together by JAX, the campaigns' engine.

One control period of every loop is the loop of :func:`compliant.sim.simulate` run on
arrays: the surface's schedule and force, the sensor, the control stage
(:class:`compliant.control.ControlStage`, its supervisor included) and the servo axis,
the same objects, written against an array namespace
(:func:`compliant._numeric.namespace`), traced once and compiled by XLA (``jax.jit`` of
``lax.scan`` over time, arrays over loops). What this module adds is only what a
compiled loop needs around them:

- the models' changing attributes (the law's state, the supervisor's, the sensor's
  filter and delay line, the surface's rest position, the axis's state) are carried
  from one period to the next as arrays, and bound to the objects while they are traced;
- the schedules (stiffness, reference, setpoint) are evaluated each period
  (:class:`compliant.sim.schedule.Schedule`), not stored;
- the axis's regime maps are recomputed only in a period where some stiffness changed
  (never, for a surface whose stiffness does not vary: :func:`_steady`), and the few
  loops whose contact regime changes inside a period are integrated by the axis's own
  RK4 sub-steps, gathered ``GATHER`` at a time;
- the metrics are kept as the loops run (:class:`compliant.sim.metrics.Streaming`),
  folded in ``ROWS`` periods at a time (the forces of a block kept, each figure then one
  operation a block), so memory grows with the loops, not with loops x samples: about
  ``BYTES_PER_LOOP`` per loop (plus, for a noisy sensor, ``8 NOISE / n`` bytes per loop
  for its noise drawn ahead).

The first sample is traced apart (a law's first sample differs: nothing to integrate
yet); every later one shares one compiled body. ``tests/compiled_test.py`` checks the
engine against the scalar loop to 1e-9 on every built-in one-axis scenario it takes.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, fields, is_dataclass, replace
from functools import cache
from typing import Any

import numpy as np

from ..control.adaptive_compliance import TargetModel
from ..control.stage import ControlStage
from ..control.supervisor import LOOP_STATE, SupervisorState
from ..models import ForceSensor, ServoAxis, Surface, force_jump
from ..models.faults import FaultPlan
from .metrics import Streaming
from .schedule import Schedule

__all__ = ["BYTES_PER_LOOP", "Loops", "run_loops", "stack_params"]

#: Loops integrated by RK4 together when their regime changes inside a period: a gather
#: costs about as much for 4 loops as for 64 (small XLA operations); in most such periods
#: a few loops change, and 16 ran 4-8% faster than 64 on a damped surface (measured).
GATHER = 16
#: Loops stepped together (more run batch after batch): small enough for the cache.
BATCH = 4096
#: Periods whose metrics are folded in together (:meth:`Streaming.fold`): one operation
#: per figure a block, not one a period (22% less a loop-sample than per period, adaptive
#: PI; 4 the same, 16 and 32 slower and longer to compile: measured).
ROWS = 8
#: A batch's size is a multiple of this (so that similar chunks share a compiled loop).
ALIGN = 64
#: Noise samples of a noisy sensor drawn ahead at once (loops x periods; 16 MB).
NOISE = 2**21
#: Memory per loop of a chunk (its parameters, schedule and metrics; the carried state
#: of a batch of ``BATCH``): a generous bound, 700 B measured on a 100,000-loop chunk.
BYTES_PER_LOOP = 4096


@dataclass
class Loops:
    """The ``n`` loops of a chunk: models whose parameters hold one value per loop
    (:func:`stack_params`) and what each run is asked to do.

    ``faults``: the faults injected between the sensor and the stage (a supervised
    stage's), known before the run. ``target``: where the judged target force comes
    from: ``"setpoint"`` (admittance), ``"law"`` (the law's own target ``F_m``), or a
    :class:`compliant.control.adaptive_compliance.TargetModel` of the reference
    penetration (a compliance law judged against target dynamics).
    """

    stage: ControlStage
    axis: ServoAxis
    sensor: ForceSensor
    schedule: Schedule
    samples: int
    x0: np.ndarray
    target: Any = "setpoint"
    faults: FaultPlan | None = None  # the same for every loop

    def subset(self, loops: np.ndarray) -> Loops:
        """The loops of indices ``loops`` (repeats allowed), with models of their own."""
        n, axis, sensor = len(self.x0), self.axis, self.sensor
        law = type(self.stage.law)(_sliced(self.stage.law.params, loops, n))
        supervisor = self.stage.supervisor
        return Loops(
            ControlStage(law, None if supervisor is None else supervisor.sup),
            ServoAxis(
                _sliced(axis.params, loops, n),
                Surface(_sliced(axis.surface.params, loops, n)),
                axis.dt,
            ),
            ForceSensor(_sliced(sensor.params, loops, n), sensor.dt),
            _sliced(self.schedule, loops, n),
            self.samples,
            self.x0[loops],
            self.target if isinstance(self.target, str) else _sliced(self.target, loops, n),
            self.faults,
        )


def _sliced(obj: Any, loops: np.ndarray, n: int) -> Any:
    """``obj`` with each attribute that holds one value per loop (an array of ``n``) cut
    to ``loops``: a dataclass rebuilt (and validated), another object copied."""

    def cut(value: Any) -> Any:
        return value[loops] if isinstance(value, np.ndarray) and value.shape == (n,) else value

    if is_dataclass(obj) and not isinstance(obj, type):
        return replace(obj, **{f.name: cut(getattr(obj, f.name)) for f in fields(obj)})
    out = copy.copy(obj)
    for name, value in vars(obj).items():
        setattr(out, name, cut(value))
    return out


def stack_params(items: Sequence[Any], names: Sequence[str] | None = None) -> Any:
    """One parameter object for ``n`` loops from ``n`` objects of one class.

    A field equal in every object keeps its value; the others become arrays of shape
    ``(n,)``. ``names``: the fields to take (the others keep their defaults).
    """
    cls = type(items[0])
    values = {}
    for f in fields(cls):
        if names is not None and f.name not in names:
            continue
        column = [getattr(p, f.name) for p in items]
        same = all(v == column[0] for v in column)
        values[f.name] = column[0] if same else np.array(column)
    return cls(**values)


def _jax() -> Any:
    import jax

    jax.config.update("jax_enable_x64", True)  # the models' arithmetic is float64
    return jax


class _Bound:
    """The models' changing attributes, as a dict of arrays (a JAX pytree) to carry."""

    def __init__(self, loops: Loops, n: int) -> None:
        self.loops, self.n = loops, n
        law = loops.stage.law
        self.state_names = tuple(f.name for f in fields(law.state) if f.name != "steps")
        sensor = loops.sensor
        self.sensor_names = tuple(
            name for name, on in (("_u", sensor._filtered), ("_y", sensor._filtered)) if on
        )

    @property
    def supervision(self) -> Any:
        """The supervisor's state (a reset makes a new one), or None: unsupervised."""
        supervisor = self.loops.stage.supervisor
        return None if supervisor is None else supervisor.supervision

    def read(self) -> dict[str, Any]:
        loops, n = self.loops, self.n
        law, sensor = loops.stage.law, loops.sensor

        def full(value: Any) -> np.ndarray:
            return np.broadcast_to(np.asarray(value, dtype=float), (n,)).copy()

        return {
            "law": {name: full(getattr(law.state, name)) for name in self.state_names},
            "x_f": full(loops.stage.x_f),
            "sensor": {name: full(getattr(sensor, name)) for name in self.sensor_names},
            "past": tuple(full(p) for p in sensor._past),
            "x_e": full(loops.axis.surface.x_e),
            "supervision": {} if self.supervision is None else _supervision(n),
        }

    def bind(self, carry: dict[str, Any], started: bool) -> None:
        loops = self.loops
        law, sensor = loops.stage.law, loops.sensor
        for name, value in carry["law"].items():
            setattr(law.state, name, value)
        law.state.steps = int(started)
        loops.stage.x_f = carry["x_f"]
        for name, value in carry["sensor"].items():
            setattr(sensor, name, value)
        sensor._started = started
        sensor._past = tuple(carry["past"])
        loops.axis.surface.x_e = carry["x_e"]
        for name, value in carry["supervision"].items():
            setattr(self.supervision, name, value)

    def saved(self) -> Any:
        """A context that puts back every attribute :meth:`bind` sets (after tracing)."""
        loops = self.loops
        law, sensor, surface = loops.stage.law, loops.sensor, loops.axis.surface
        owners = [
            (law.state, (*self.state_names, "steps")),
            (loops.stage, ("x_f",)),
            (sensor, (*self.sensor_names, "_started", "_past")),
            (surface, ("x_e",)),
        ]
        if self.supervision is not None:
            owners.append((self.supervision, (*LOOP_STATE, "steps")))
        return _attributes([(o, n) for o, names in owners for n in names])

    def take(self) -> dict[str, Any]:
        """The attributes after a traced period (the same structure as :meth:`read`)."""
        loops = self.loops
        law, sensor = loops.stage.law, loops.sensor
        return {
            "law": {name: getattr(law.state, name) for name in self.state_names},
            "x_f": loops.stage.x_f,
            "sensor": {name: getattr(sensor, name) for name in self.sensor_names},
            "past": tuple(sensor._past),
            "x_e": loops.axis.surface.x_e,
            "supervision": {name: getattr(self.supervision, name) for name in LOOP_STATE}
            if self.supervision is not None
            else {},
        }


def _supervision(n: int) -> dict[str, np.ndarray]:
    """A supervisor's changing state for ``n`` loops, before the first sample."""
    state = SupervisorState.of_loops(n)
    return {name: getattr(state, name) for name in LOOP_STATE}


def _final_target(loops: Loops, x_e: np.ndarray) -> np.ndarray:
    """Each run's target at its last sample (the metrics' band is about it)."""
    stage, schedule, samples = loops.stage, loops.schedule, loops.samples
    n = len(x_e)
    if loops.target == "setpoint":
        t_end = (samples - 1) * stage.dt
        return np.broadcast_to(schedule.at(t_end)[2], (n,)).astype(float)
    model = stage.law.target if loops.target == "law" else loops.target  # type: ignore[attr-defined]
    x_r = np.broadcast_to(schedule.x_r, (n,)).astype(float) - x_e  # the penetration (62)
    full = [np.broadcast_to(v, (n,)).astype(float) for v in (model._c, model._g, model.d0)]
    return np.asarray(_target_response(samples)(*full, x_r))


@cache
def _target_response(samples: int) -> Any:
    """``F_m`` at the last of ``samples`` samples of a constant reference, by the target
    model's own recursion (:class:`TargetModel`), compiled once per length."""
    jax = _jax()

    def final(c: Any, g: Any, d0: Any, x_r: Any) -> Any:
        model = object.__new__(TargetModel)
        model._c, model._g, model.d0 = c, g, d0

        def advance(z: Any, _: Any) -> tuple[Any, None]:
            return model.advance(z, x_r, x_r), None

        z = jax.lax.scan(advance, jax.numpy.zeros_like(x_r), None, length=samples - 1)[0]
        return d0 * x_r + z

    return jax.jit(final)


class _Parameters:
    """Every number of the models that a compiled loop reads (parameters, derived
    constants, schedules), found by walking the models, so that one compiled loop serves
    every chunk of the same structure: the finite numbers are its arguments, and what is
    not one (a flag, a form, an integer delay, a limit switched off by ``inf``) is part of
    its cache key."""

    def __init__(self, loops: Loops) -> None:
        law, axis, sensor = loops.stage.law, loops.axis, loops.sensor
        owners: list[tuple[Any, tuple[str, ...]]] = [
            (law, tuple(k for k in vars(law) if k not in ("params", "state", "target"))),
            (law.params, _field_names(law.params)),
            (axis.params, _field_names(axis.params)),
            (axis.surface.params, _field_names(axis.surface.params)),
            (sensor, ("_c", "_g")),
            (sensor.params, _field_names(sensor.params)),
            (loops.schedule, _field_names(loops.schedule)),
        ]
        for model in (getattr(law, "target", None), loops.target):
            if model is not None and not isinstance(model, str):
                owners.append((model, tuple(vars(model))))
        if loops.faults is not None:
            owners.append((loops.faults, _field_names(loops.faults)))
        self.slots: list[tuple[Any, str]] = []
        self.values: list[Any] = []
        key: list[Any] = [type(law).__name__, loops.samples, len(loops.x0), str(loops.target)]
        for owner, names in owners:
            for name in names:
                value = getattr(owner, name)
                if isinstance(value, np.ndarray) or (
                    isinstance(value, float) and math.isfinite(value)
                ):
                    self.slots.append((owner, name))
                    self.values.append(value)
                    key.append((name, np.shape(value), np.asarray(value).dtype.str))
                else:
                    key.append((name, repr(value)))
        key += [sensor._noisy, sensor._filtered, sensor._partly, sensor._length, axis.dt]
        supervisor = loops.stage.supervisor
        key.append(None if supervisor is None else repr(supervisor.sup))  # its limits: constants
        self.key = tuple(key)

    def substituted(self, values: list[Any]) -> Any:
        """A context in which the models read ``values`` (tracers) instead of theirs."""
        return _attributes(self.slots, values)


@contextmanager
def _attributes(slots: list[tuple[Any, str]], values: list[Any] | None = None) -> Iterator[None]:
    """Set the attributes ``slots`` (``(owner, name)``) to ``values`` for the context,
    and put back what they were after it (frozen dataclasses included)."""
    saved = [getattr(owner, name) for owner, name in slots]
    try:
        for (owner, name), value in zip(slots, values or (), strict=values is not None):
            object.__setattr__(owner, name, value)
        yield
    finally:
        for (owner, name), value in zip(slots, saved, strict=True):
            object.__setattr__(owner, name, value)


def _steady(surface: Any) -> bool:
    """Whether a surface's stiffness is the same at every time and place (no changes,
    strips or absences, no jump; known when the loop is traced): then the first period's
    stiffness and regime maps serve every later one."""
    jump = surface.jump_time
    no_jump = isinstance(jump, float) and math.isinf(jump)
    return no_jump and not (surface.changes or surface.strips or surface.absent)


def _field_names(obj: Any) -> tuple[str, ...]:
    return tuple(f.name for f in fields(obj))


#: Compiled loops by structure (:class:`_Parameters`), kept for the process's life.
_COMPILED: dict[Any, Any] = {}


def run_loops(loops: Loops, record: tuple[str, ...] = ()) -> dict[str, Any]:
    """Run the loops; returns the metrics of every run (arrays of ``n``, as
    :func:`compliant.sim.metrics.metrics` names them), ``final`` (the law's state at the
    end, per field), ``faults`` (1 where the supervisor latched a fault; with a
    supervisor, its ``fault_kind``, 1-based in :data:`compliant.control.supervisor.KINDS`,
    and ``fault_sample``), ``rk4_periods`` and, for each name in ``record`` (``x``, ``v``,
    ``F``, ``F_meas``, ``x_c``, ``x_f`` or a law's signal), its trace ``(samples, n)``:
    for tests; a campaign records nothing.

    More than ``BATCH`` loops run in batches of equal size, at most ``BATCH`` and a
    multiple of ``ALIGN`` (the last batch padded with copies of the last loop: fewer than
    ``ALIGN`` per batch), so that chunks of one size share a compiled loop (a chunk of
    another size, a campaign's last, compiles its own) and a batch's state stays in the
    cache.
    """
    n = len(loops.x0)
    if n <= BATCH:
        return _run(loops, record)
    batches = -(-n // BATCH)
    size = -(-n // (batches * ALIGN)) * ALIGN
    parts = [
        _run(loops.subset(np.minimum(np.arange(lo, lo + size), n - 1)), record)
        for lo in range(0, n, size)
    ]
    out: dict[str, Any] = {"rk4_periods": sum(p["rk4_periods"] for p in parts)}
    out["final"] = {
        k: np.concatenate([p["final"][k] for p in parts])[:n] for k in parts[0]["final"]
    }
    for name, value in parts[0].items():
        if name not in out:
            out[name] = np.concatenate([p[name] for p in parts], axis=value.ndim - 1)[..., :n]
    return out


def _run(loops: Loops, record: tuple[str, ...]) -> dict[str, Any]:
    stage, axis, sensor = loops.stage, loops.axis, loops.sensor
    samples, n = loops.samples, len(loops.x0)
    stage.reset()
    axis.surface.reset()
    sensor.reset()
    x_e = np.broadcast_to(np.asarray(axis.surface.params.x_e, dtype=float), (n,))
    jump = np.broadcast_to(force_jump(axis.surface.params), (n,))
    streaming = Streaming(samples, stage.dt, _final_target(loops, x_e), jump=jump)
    noisy = sensor._noisy
    block = samples - 1 if not noisy else max(1, min(samples - 1, NOISE // max(n, 1)))
    parameters = _Parameters(loops)
    key = (parameters.key, tuple(record), block)
    if key not in _COMPILED:
        _COMPILED[key] = _compile(loops, parameters, streaming, record)
    first, rest = _COMPILED[key]
    carry = {
        **_Bound(loops, n).read(),
        "x": np.asarray(loops.x0, dtype=float),
        "v": np.zeros(n),
        "k_e": np.zeros(n),
        "table": np.zeros((3, 6, n)),
        "z": np.zeros(n),
        "metrics": streaming.start(),
        "rk4": np.zeros((), dtype=np.int64),
    }

    def noise(count: int) -> Any:
        return sensor.noise_block(count) if noisy else np.zeros(count)

    values = parameters.values
    carry, rec0 = first(carry, noise(1)[0], values)
    records = [{k: np.asarray(v)[None] for k, v in rec0.items()}]
    done = 1
    while done < samples:
        count = min(block, samples - done)
        carry, rec = rest(carry, np.arange(done, done + count), noise(count), values)
        records.append({k: np.asarray(v) for k, v in rec.items()})
        done += count
    sensor.reset()  # its noise sequence was drawn ahead
    out: dict[str, Any] = streaming.finish(carry["metrics"])
    out["final"] = {name: np.asarray(v) for name, v in carry["law"].items()}
    out["rk4_periods"] = int(carry["rk4"])
    out["faults"] = np.zeros(n, dtype=int)
    if carry["supervision"]:
        out["fault_kind"] = np.asarray(carry["supervision"]["kind"])
        out["fault_sample"] = np.asarray(carry["supervision"]["since"])
        out["faults"] = (out["fault_kind"] > 0).astype(int)
    for name in record:
        out[name] = np.concatenate([r[name] for r in records])
    return out


def _compile(
    loops: Loops, parameters: _Parameters, streaming: Streaming, record: tuple[str, ...]
) -> tuple[Any, Any]:
    """The first period and a block of later ones, compiled for loops of this structure
    (traced with ``loops``' objects, which read the parameters given as arguments)."""
    jax = _jax()
    jnp, lax = jax.numpy, jax.lax
    stage, axis, sensor = loops.stage, loops.axis, loops.sensor
    surface, dt, n = axis.surface, stage.dt, len(loops.x0)
    bound = _Bound(loops, n)
    target_kind = loops.target if isinstance(loops.target, str) else "model"
    steady = _steady(surface.params)

    def rk4(x: Any, v: Any, x_c: Any, k_e: Any, x1: Any, v1: Any, changed: Any) -> Any:
        """Replace ``(x1, v1)`` of the ``changed`` loops by the axis's RK4 sub-steps."""

        def gather(state: Any) -> Any:
            x1, v1, left = state
            idx = jnp.nonzero(left, size=GATHER, fill_value=n)[0]
            safe = jnp.where(idx < n, idx, 0)
            xr, vr = axis._rk4(x[safe], v[safe], x_c[safe], k_e[safe], safe, n)
            x1 = x1.at[idx].set(xr, mode="drop")
            v1 = v1.at[idx].set(vr, mode="drop")
            return x1, v1, left.at[idx].set(False, mode="drop")

        return lax.while_loop(lambda s: jnp.any(s[2]), gather, (x1, v1, changed))[:2]

    def period(carry: dict[str, Any], i: Any, noise: Any, started: bool) -> Any:
        bound.bind(carry, started)
        if bound.supervision is not None:
            bound.supervision.steps = i  # the samples seen: a fault's sample
        t = i * dt
        x, v = carry["x"], carry["v"]
        x_e = surface.params.x_e + 0.0 * x  # the nominal surface, as the loop knows it
        x_r, s, F_r = loops.schedule.at(t)
        if started and steady:  # the stiffness of the first period, and its regimes
            k_e, table = carry["k_e"], carry["table"]
        elif started:
            k_e = surface.stiffness(t, s) + 0.0 * x
            surface.change(x, carry["k_e"], k_e)
            table = lax.cond(
                jnp.any(k_e != carry["k_e"]), axis.regimes, lambda _: carry["table"], k_e
            )
        else:
            k_e = surface.stiffness(t, s) + 0.0 * x
            table = axis.regimes(k_e)
        F = surface.force(x, v, k_e)
        F_meas = sensor.measure(F, noise)
        counter = None
        if loops.faults is not None:  # FaultInjector.apply's, planned; -1: dropped
            plan = loops.faults
            F_meas = jnp.where(plan.nonfinite[i], jnp.nan, F_meas + plan.drift * t)
            counter = jnp.where(plan.dropped[i], -1, i) + jnp.zeros(n, dtype=int)
        x_c = stage.step(F_meas, F_r=F_r, x_r=x_r, v=v, x_e=x_e, x=x, counter=counter)
        z = carry["z"]
        if target_kind == "setpoint":
            target = F_r
        elif target_kind == "law":
            target = stage.state.F_m
        else:
            model = loops.target
            z = model.advance(z, x_r - x_e, x_r - x_e) if started else z
            target = model.d0 * (x_r - x_e) + z
        x1, v1, changed = axis.propagate(x, v, x_c, k_e, table)
        x1, v1 = rk4(x, v, x_c, k_e, x1, v1, changed)
        out = {
            **bound.take(),
            "x": x1,
            "v": v1,
            "k_e": k_e,
            "table": table,
            "z": z,
            "metrics": carry["metrics"],  # folded in a block at a time (block())
            "rk4": carry["rk4"] + jnp.sum(changed),
        }
        traces = {"x": x, "v": v, "F": F, "F_meas": F_meas, "x_c": x_c, "x_f": stage.x_f}
        state = stage.state
        rec = {name: traces[name] if name in traces else getattr(state, name) for name in record}
        return out, {"record": rec, "F": F, "target": target}

    def traced(function: Any) -> Any:
        def run(*args: Any) -> Any:  # the objects hold tracers only while traced
            with bound.saved(), parameters.substituted(args[-1]):
                return function(*args[:-1])

        return jax.jit(run)

    def block(carry: Any, xs: Any) -> Any:
        """Periods ``xs = (i, noise)`` (a block of ``ROWS`` or fewer), then their metrics."""
        carry, out = lax.scan(lambda c, x: period(c, x[0], x[1], True), carry, xs)
        metrics = streaming.fold(carry["metrics"], xs[0][0], out["F"], out["target"])
        return {**carry, "metrics": metrics}, out["record"]

    def first(carry: Any, noise: Any) -> Any:
        carry, out = period(carry, jnp.asarray(0), noise, False)
        metrics = streaming.update(carry["metrics"], 0, out["F"], out["target"])
        return {**carry, "metrics": metrics}, out["record"]

    def rest(carry: Any, i: Any, noise: Any) -> Any:
        whole = len(i) // ROWS * ROWS
        blocks = [a[:whole].reshape(-1, ROWS, *a.shape[1:]) for a in (i, noise)]
        # a new function for each trace: lax.scan caches what it traced by function, and
        # the models read this trace's parameters, not the last one's
        carry, rec = lax.scan(lambda c, xs: block(c, xs), carry, tuple(blocks))
        rec = {k: v.reshape(whole, *v.shape[2:]) for k, v in rec.items()}
        if whole < len(i):
            carry, left = block(carry, (i[whole:], noise[whole:]))
            rec = {k: jnp.concatenate([rec[k], left[k]]) for k in rec}
        return carry, rec

    return traced(first), traced(rest)
