"""Force measurement: seeded white noise, a constant bias and a first-order low-pass."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._numeric import check_params, lowpass_coefficients

__all__ = ["ForceSensor", "ForceSensorParams"]


@dataclass(frozen=True, slots=True)
class ForceSensorParams:
    """``F_meas = LP(F + bias + noise)``.

    ``noise_std``: standard deviation of the white noise added each sample (seeded by
    ``seed``, so a run is reproducible); ``bias``: constant offset; ``omega_c``: cut-off
    of the first-order low-pass in rad/s (0: no filter); ``delay``: samples between the
    force and its measurement (the first measurement stands in for the ones before it).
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
            if not isinstance(value, int) or isinstance(value, bool) or value < 0:
                raise ValueError(f"ForceSensorParams.{name} must be an integer >= 0, got {value!r}")


class ForceSensor:
    """A force sensor sampled at the control period ``dt``.

    >>> s = ForceSensor(ForceSensorParams(bias=0.5), dt=0.001)
    >>> s.measure(10.0)
    10.5
    """

    CHUNK = 4096

    def __init__(self, params: ForceSensorParams, dt: float) -> None:
        self.params = params
        self.dt = dt
        self._c, self._g = lowpass_coefficients(params.omega_c, dt)
        self.reset()

    def reset(self) -> None:
        """Restart the noise sequence from the seed and empty the filter."""
        self._rng = np.random.default_rng(self.params.seed)
        self._noise: list[float] = []
        self._started = False
        self._u = self._y = 0.0
        self._past: list[float] = []

    def measure(self, F: float) -> float:
        """One sample of the measured force for the true force ``F``."""
        p = self.params
        u = F + p.bias
        if p.noise_std:
            if not self._noise:
                self._noise = (self._rng.standard_normal(self.CHUNK) * p.noise_std).tolist()[::-1]
            u += self._noise.pop()
        if p.omega_c:
            self._y = self._c * self._y + self._g * (u + self._u) if self._started else u
            self._u, self._started = u, True
            u = self._y
        if not p.delay:
            return u
        self._past.append(u)
        return self._past[max(0, len(self._past) - 1 - p.delay)]
