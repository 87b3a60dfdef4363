"""Many independent one-axis loops stepped together as numpy arrays (the campaign engine).

Each loop has its own servo ``(J_m, B_m, K_m)``, surface (``x_e``, stiffness schedule,
damper ``c_e``) and compensator gains; all share the control period. The compensators are
the library's own, run elementwise (their parameters may be arrays). The axis is
propagated as :class:`compliant.models.ServoAxis` does, loop by loop: exactly within a
contact regime (one matrix exponential per loop and regime, batched), and by the same RK4
sub-steps for the loops whose regime changes within a period. ``tests/batch_test.py``
checks it against the scalar loop to 1e-9.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg

from ..control.base import Compensator
from ..models.axis import ServoAxis

__all__ = ["BatchPlant", "BatchSensor", "simulate_batch"]


@dataclass
class BatchSensor:
    """The force sensors of ``n`` loops, as :class:`compliant.models.ForceSensor`: noise
    from each loop's ``seed``, ``bias``, the low-pass at ``omega_c``, ``delay`` samples."""

    noise_std: np.ndarray
    bias: np.ndarray
    omega_c: np.ndarray
    seed: np.ndarray
    delay: np.ndarray

    def noise(self, samples: int) -> np.ndarray:
        """``(samples, n)``: each loop's noise sequence, the scalar sensor's own."""
        return np.stack(
            [
                np.random.default_rng(int(s)).standard_normal(samples) * std
                if std
                else np.zeros(samples)
                for s, std in zip(self.seed, self.noise_std, strict=True)
            ],
            axis=1,
        )


@dataclass
class BatchPlant:
    """The axes and surfaces of ``n`` loops; every field an array of shape ``(n,)``.

    ``k_e`` is the effective stiffness per sample and loop, shape ``(samples, n)``.
    """

    J_m: np.ndarray
    B_m: np.ndarray
    K_m: np.ndarray
    x_e: np.ndarray
    c_e: np.ndarray
    k_e: np.ndarray

    def coefficients(self, k_e: np.ndarray, dt: float) -> np.ndarray:
        """``(3, n, 6)``: the exact one-period coefficients of the three regimes
        (free, in contact moving in, moving out), as ``ServoAxis._exact``."""
        n = len(self.J_m)
        zero = np.zeros(n)
        out = np.empty((3, n, 6))
        for r, (k, c) in enumerate(((zero, zero), (k_e, self.c_e), (k_e, zero))):
            M = np.zeros((n, 3, 3))
            M[:, 0, 1] = 1.0
            M[:, 1, 0] = -(self.K_m + k) / self.J_m
            M[:, 1, 1] = -(self.B_m + c) / self.J_m
            M[:, 1, 2] = 1.0
            E = scipy.linalg.expm(M * dt)
            out[r] = np.stack(
                [E[:, 0, 0], E[:, 0, 1], E[:, 1, 0], E[:, 1, 1], E[:, 0, 2], E[:, 1, 2]], 1
            )
        return out

    def regime(self, x: np.ndarray, v: np.ndarray, k_e: np.ndarray) -> np.ndarray:
        """0 free (or no surface), 1 in contact moving in, 2 in contact moving out."""
        return np.where((x <= self.x_e) | (k_e == 0.0), 0, np.where(v > 0.0, 1, 2))

    def force(self, x: np.ndarray, v: np.ndarray, k_e: np.ndarray) -> np.ndarray:
        """The contact force of SPEC §6, loop by loop."""
        r = self.regime(x, v, k_e)
        k = np.where(r == 0, 0.0, k_e)
        c = np.where(r == 1, self.c_e, 0.0)
        return k * (x - self.x_e) + c * v


def _rk4(
    plant: BatchPlant,
    idx: np.ndarray,
    x: np.ndarray,
    v: np.ndarray,
    x_c: np.ndarray,
    k_e: np.ndarray,
    dt: float,
) -> tuple[np.ndarray, np.ndarray]:
    """The RK4 sub-steps of :meth:`ServoAxis._rk4` for the loops ``idx``."""
    J, B, K = plant.J_m[idx], plant.B_m[idx], plant.K_m[idx]
    sub = BatchPlant(J, B, K, plant.x_e[idx], plant.c_e[idx], plant.k_e[:1, idx])
    h = dt / ServoAxis.RK4_SUBSTEPS

    def acc(x: np.ndarray, v: np.ndarray) -> np.ndarray:
        return (-B * v - K * (x - x_c) - sub.force(x, v, k_e)) / J

    for _ in range(ServoAxis.RK4_SUBSTEPS):
        a1 = acc(x, v)
        a2 = acc(x + 0.5 * h * v, v + 0.5 * h * a1)
        v2 = v + 0.5 * h * a1
        a3 = acc(x + 0.5 * h * v2, v + 0.5 * h * a2)
        v3 = v + 0.5 * h * a2
        a4 = acc(x + h * v3, v + h * a3)
        v4 = v + h * a3
        x = x + h * (v + 2.0 * v2 + 2.0 * v3 + v4) / 6.0
        v = v + h * (a1 + 2.0 * a2 + 2.0 * a3 + a4) / 6.0
    return x, v


def simulate_batch(
    compensator: Compensator,
    plant: BatchPlant,
    *,
    x_r: np.ndarray,
    F_r: np.ndarray | None = None,
    x0: np.ndarray | None = None,
    sensor: BatchSensor | None = None,
) -> dict[str, Any]:
    """Run ``n`` loops for ``samples`` periods; ``x_r`` and ``F_r`` shaped ``(samples, n)``.

    The compensator takes ``(F_r, F)``, ``(F,)`` or ``(F, x_r)``; its period is the loops'.
    ``sensor``: the measurement (exact when None). Returns ``t`` and arrays of shape
    ``(samples, n)``: ``x``, ``F``, ``F_meas``, ``x_f``, and the compensator's signals.
    """
    dt = compensator.params.dt
    samples, n = plant.k_e.shape
    if compensator.inputs not in (("F_r", "F"), ("F",), ("F", "x_r")):
        raise TypeError(
            f"batch runs take compensators of (F_r, F), (F,) or (F, x_r), not {compensator.inputs}"
        )
    admittance = compensator.mode == "admittance"
    if admittance and F_r is None:
        raise ValueError("an admittance compensator needs F_r")
    sign = 1.0 if admittance else -1.0
    compensator.reset()
    x = plant.x_e.copy() if x0 is None else np.asarray(x0, dtype=float).copy()
    v = np.zeros(n)
    k_prev = plant.k_e[0]
    coeffs = plant.coefficients(k_prev, dt)
    cols = np.arange(n)
    out = {
        name: np.empty((samples, n))
        for name in ("x", "F", "F_meas", "x_f", *compensator.signal_names)
    }
    if sensor is not None:
        noise = sensor.noise(samples)
        wh = sensor.omega_c * dt / 2.0
        c_lp, g_lp = (1.0 - wh) / (1.0 + wh), wh / (1.0 + wh)
        filtered = sensor.omega_c > 0
        u_prev = y_prev = np.zeros(n)
    for k in range(samples):
        k_e = plant.k_e[k]
        if np.any(k_e != k_prev):
            coeffs, k_prev = plant.coefficients(k_e, dt), k_e
        F = plant.force(x, v, k_e)
        Fm = F
        if sensor is not None:
            u = F + sensor.bias + noise[k]
            y = u if k == 0 else c_lp * y_prev + g_lp * (u + u_prev)
            u_prev, y_prev = u, y
            out["F_meas"][k] = np.where(filtered, y, u)
            Fm = out["F_meas"][np.maximum(0, k - sensor.delay), cols]
        else:
            out["F_meas"][k] = F
        if F_r is not None and admittance:
            x_f = compensator.step(F_r[k], Fm)
        elif len(compensator.inputs) == 2:  # MRAC: the reference penetration
            x_f = compensator.step(Fm, x_r[k] - plant.x_e)
        else:
            x_f = compensator.step(Fm)
        x_c = x_r[k] + sign * x_f
        out["x"][k], out["F"][k], out["x_f"][k] = x, F, x_f
        for name in compensator.signal_names:
            out[name][k] = getattr(compensator.state, name)
        r = plant.regime(x, v, k_e)
        f00, f01, f10, f11, g0, g1 = coeffs[r, cols].T
        k_reg = np.where(r == 0, 0.0, k_e)
        u = (plant.K_m * x_c + k_reg * plant.x_e) / plant.J_m
        x1 = f00 * x + f01 * v + g0 * u
        v1 = f10 * x + f11 * v + g1 * u
        r1 = plant.regime(x1, v1, k_e)  # a new regime matters only if its (k, c) differ
        damped = plant.c_e != 0.0
        changed = np.flatnonzero(((r1 == 0) != (r == 0)) | (damped & ((r1 == 1) != (r == 1))))
        if len(changed):
            x1[changed], v1[changed] = _rk4(
                plant, changed, x[changed], v[changed], x_c[changed], k_e[changed], dt
            )
        x, v = x1, v1
    out["t"] = np.arange(samples) * dt
    return out
