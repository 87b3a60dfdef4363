"""Fault injection on the measured force, declared in a scenario's ``[faults]`` table.

Each sample the injector takes the sensor's output and returns what the controller gets:
a value with the counter of the sample it came from, or ``None`` for a dropped sample.
Faults: random drops (``drop_rate``) and drop windows, a transport ``delay`` with random
``jitter`` (in samples: a late sample arrives with its old counter, a repeated one is
stale), a bias drift, noise bursts and non-finite samples. Seeded: a run replays exactly.
The environment's own faults (a stiffness jump, the surface removed and restored) are
the surface's ``changes`` and ``absent`` (:class:`compliant.models.SurfaceParams`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._numeric import check_params

__all__ = ["FaultInjector", "FaultParams", "FaultPlan"]


@dataclass(frozen=True, slots=True)
class FaultParams:
    """What goes wrong between the sensor and the controller (times in s, values in lb)."""

    drop_rate: float = 0.0
    drop_windows: tuple[tuple[float, float], ...] = ()
    delay: int = 0
    jitter: int = 0
    drift: float = 0.0  # bias growing at this rate, lb/s
    bursts: tuple[tuple[float, float, float], ...] = ()  # (t0, t1, noise std)
    nonfinite: tuple[float, ...] = ()  # times of NaN samples
    seed: int = 0

    def __post_init__(self) -> None:
        check_params(self, nonnegative=("drop_rate",))
        if self.drop_rate > 1:
            raise ValueError(f"FaultParams.drop_rate must be in [0, 1], got {self.drop_rate!r}")
        for name in ("delay", "jitter", "seed"):
            value = getattr(self, name)
            if not isinstance(value, int) or isinstance(value, bool) or value < 0:
                raise ValueError(f"FaultParams.{name} must be an integer >= 0, got {value!r}")
        for i, (t0, t1) in enumerate(self.drop_windows):
            if not t0 <= t1:
                raise ValueError(f"FaultParams.drop_windows[{i}] must have t0 <= t1")
        for i, (t0, t1, std) in enumerate(self.bursts):
            if not (t0 <= t1 and std >= 0):
                raise ValueError(f"FaultParams.bursts[{i}] must be (t0 <= t1, std >= 0)")

    @property
    def active(self) -> bool:
        return self != FaultParams(seed=self.seed)

    @property
    def planned(self) -> bool:
        """Whether every fault is known before the run (:meth:`FaultInjector.plan`): no
        delay, jitter or bursts, which hold back or draw on the measurements."""
        return not (self.delay or self.jitter or self.bursts)


@dataclass(frozen=True)
class FaultPlan:
    """The faults of a run known before it (:meth:`FaultInjector.plan`): the drift (lb/s)
    and, per sample, whether it is dropped and whether it is not a number."""

    drift: float
    dropped: np.ndarray
    nonfinite: np.ndarray


class FaultInjector:
    """Applies :class:`FaultParams` to a stream of measurements, one per control sample."""

    def __init__(self, params: FaultParams, dt: float) -> None:
        self.params = params
        self.dt = dt
        self._nan = {round(t / dt) for t in params.nonfinite}
        self.reset()

    def reset(self) -> None:
        self._rng = np.random.default_rng(self.params.seed)
        self._history: list[float] = []
        self._delivered = -1

    def plan(self, samples: int) -> FaultPlan:
        """The faults of ``samples`` samples from the start, drawn as :meth:`apply` draws
        them (the same seeded sequence, one draw a sample for random drops), for an
        injector whose faults are all known before the run (:attr:`FaultParams.planned`):
        the compiled engine applies them to every loop of a chunk."""
        p = self.params
        if not p.planned:
            raise ValueError("FaultInjector.plan: a delay, jitter or bursts draw on the run")
        self.reset()
        t = np.arange(samples) * self.dt
        dropped = np.zeros(samples, dtype=bool)
        if p.drop_rate:
            dropped = self._rng.random(samples) < p.drop_rate
        for t0, t1 in p.drop_windows:
            dropped |= (t0 <= t) & (t < t1)
        nonfinite = np.isin(np.arange(samples), sorted(self._nan))
        return FaultPlan(p.drift, dropped, nonfinite)

    def apply(self, k: int, F: float) -> tuple[float | None, int]:
        """``(value, counter)`` the controller receives at sample ``k`` for a measurement ``F``."""
        p, t = self.params, k * self.dt
        F = F + p.drift * t
        for t0, t1, std in p.bursts:
            if t0 <= t < t1:
                F += std * float(self._rng.standard_normal())
        if k in self._nan:
            F = math.nan
        self._history.append(F)
        late = p.delay + (int(self._rng.integers(0, p.jitter + 1)) if p.jitter else 0)
        dropped = (p.drop_rate and float(self._rng.random()) < p.drop_rate) or any(
            t0 <= t < t1 for t0, t1 in p.drop_windows
        )
        index = len(self._history) - 1 - late
        if dropped or index < 0:
            return None, self._delivered
        self._delivered = k - late
        return self._history[index], k - late
