"""Force measurement: seeded white noise, a constant bias, a first-order low-pass, a delay."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .._numeric import check_params, lowpass_coefficients, namespace

__all__ = ["ForceSensor", "ForceSensorParams"]


def _is_count(value: Any) -> bool:
    """An integer >= 0, or an integer array of them (one per loop)."""
    if isinstance(value, np.ndarray):
        return value.dtype.kind in "iu" and bool(np.all(value >= 0))
    return isinstance(value, int) and not isinstance(value, bool) and value >= 0


@dataclass(frozen=True, slots=True)
class ForceSensorParams:
    """``F_meas = LP(F + bias + noise)``, ``delay`` samples late.

    ``noise_std``: standard deviation of the white noise added each sample (force units:
    lb or N), seeded by ``seed`` so that a run is reproducible; ``bias``: constant offset
    (force units); ``omega_c``: cut-off of the first-order low-pass in rad/s (0: no
    filter); ``delay``: samples between the force and its measurement (the first
    measurement stands in for the ones before it). Every field may be an array of ``n``
    loops' values (integer arrays for ``seed`` and ``delay``).
    """

    noise_std: float = 0.0
    bias: float = 0.0
    omega_c: float = 0.0
    seed: int = 0
    delay: int = 0

    def __post_init__(self) -> None:
        check_params(self, nonnegative=("noise_std", "omega_c"))
        for name in ("seed", "delay"):
            value = getattr(self, name)
            if not _is_count(value):
                raise ValueError(f"ForceSensorParams.{name} must be an integer >= 0, got {value!r}")


class ForceSensor:
    """A force sensor sampled at the control period ``dt`` (s).

    With array parameters it measures ``n`` loops at once, each with the noise sequence
    its own seed gives a single sensor: the batch engine's sensors are this one.

    >>> s = ForceSensor(ForceSensorParams(bias=0.5), dt=0.001)
    >>> s.measure(10.0)
    10.5
    """

    CHUNK = 4096  # noise samples drawn at a time (fewer per loop for large batches)

    def __init__(self, params: ForceSensorParams, dt: float) -> None:
        self.params = params
        self.dt = dt
        self._c, self._g = lowpass_coefficients(params.omega_c, dt)
        shape = np.broadcast(*(np.asarray(getattr(params, f)) for f in params.__slots__)).shape
        self._n = shape[0] if shape else 0  # loops (0: one scalar sensor)
        self._noisy = bool(np.any(np.asarray(params.noise_std) > 0))
        self._filtered = bool(np.any(np.asarray(params.omega_c) > 0))
        self._partly = self._filtered and not bool(np.all(np.asarray(params.omega_c) > 0))
        self._length = int(np.max(params.delay)) + 1  # the history a delay needs
        self.reset()

    def reset(self) -> None:
        """Restart the noise sequence from the seed and empty the filter."""
        p = self.params
        seeds = np.broadcast_to(p.seed, (self._n,)) if self._n else [p.seed]
        self._rngs = [np.random.default_rng(int(s)) for s in seeds]
        self._noise: Any = []
        self._next = 0
        self._started = False
        self._u: Any = 0.0
        self._y: Any = 0.0
        self._past: tuple[Any, ...] = ()  # the samples a delay needs, newest first

    def _noise_sample(self) -> Any:
        """The next noise sample (force units): a float, or one per loop."""
        if self._n:
            if self._next == len(self._noise):
                chunk = max(16, min(self.CHUNK, 2**20 // self._n))
                draws = [rng.standard_normal(chunk) for rng in self._rngs]
                self._noise = np.stack(draws, axis=1) * self.params.noise_std
                self._next = 0
            self._next += 1
            return self._noise[self._next - 1]
        if not self._noise:
            std = self.params.noise_std
            self._noise = (self._rngs[0].standard_normal(self.CHUNK) * std).tolist()[::-1]
        return self._noise.pop()

    def measure(self, F: Any, noise: Any = None) -> Any:
        """One sample of the measured force for the true force ``F`` (float or array).

        ``noise``: this sample's noise (force units), drawn from the seeded sequence when
        None; a compiled engine draws it ahead (:meth:`noise_block`) and passes it in.
        """
        p = self.params
        u = F + p.bias
        if self._noisy:
            u = u + (self._noise_sample() if noise is None else noise)
        if self._filtered:
            y = self._c * self._y + self._g * (u + self._u) if self._started else u
            self._u, self._y, self._started = u, y, True
            if self._partly:
                xp = namespace(u)
                u = xp.where(xp.asarray(p.omega_c) > 0, y, u)
            else:
                u = y
        if self._length == 1:
            return u
        past = (u, *self._past[:-1]) if self._past else (u,) * self._length
        self._past = past  # the last ``_length`` samples, newest first
        if not self._n:
            return past[p.delay]
        xp = namespace(u)
        return xp.stack(past)[xp.asarray(p.delay), xp.arange(self._n)]

    def noise_block(self, samples: int) -> np.ndarray:
        """The next ``samples`` noise samples, ``(samples, n)``: the sequence
        :meth:`measure` would draw (zeros for a noiseless sensor)."""
        if not self._noisy:
            return np.zeros((samples, max(self._n, 1)))
        return np.array([self._noise_sample() for _ in range(samples)]).reshape(samples, -1)
