"""Figures of merit of one run: stability, rise, settling, overshoot, steady error, IAE."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["STABILITY_CRITERION", "metrics"]

STABILITY_CRITERION = (
    "unstable if a signal is non-finite, if |F| exceeds 10 times the largest target, if the "
    "force is 0 (contact lost) at any sample of the last 20% of the run while the target is "
    "positive, or if the peak-to-peak of F - F_target over the last 20% is above 5% of the "
    "final target and more than 0.95 times that over the 20% before it (an oscillation that "
    "grows or persists; a steady offset is not one)"
)


def metrics(t: np.ndarray, F: np.ndarray, F_target: np.ndarray) -> dict[str, Any]:
    """The metrics of one run (``STABILITY_CRITERION`` states the stability test).

    Rise time: 10% to 90% of the final target; settling: the last time ``F`` leaves the
    2% band of the final target (``inf`` if it is outside at the end); overshoot: the
    largest excess over the final target, in % of it; steady error: mean ``F - F_target``
    over the last 10%; IAE: the integral of ``|F - F_target|``.
    """
    n = len(t)
    target = float(F_target[-1])
    out: dict[str, Any] = {}
    finite = bool(np.all(np.isfinite(F)))
    tail, before = slice(int(0.8 * n), n), slice(int(0.6 * n), int(0.8 * n))
    error = F - F_target
    if not finite or np.max(np.abs(F)) > 10 * max(np.max(np.abs(F_target)), 1e-12):
        stable = False
    else:
        lost = target > 0 and bool(np.any(F[tail] <= 0.0))
        late = np.ptp(error[tail])  # the oscillation's size, not a steady offset
        growth = late > 0.05 * abs(target) and late > 0.95 * np.ptp(error[before])
        stable = not lost and not growth
    out["stable"] = stable
    if not finite:
        return {
            **out,
            "rise_time": math.nan,
            "settling_time": math.nan,
            "overshoot": math.nan,
            "steady_state_error": math.nan,
            "peak_force": math.nan,
            "iae": math.nan,
        }
    above10 = np.flatnonzero(0.1 * target <= F)
    above90 = np.flatnonzero(0.9 * target <= F)
    out["rise_time"] = (
        float(t[above90[0]] - t[above10[0]]) if len(above10) and len(above90) else math.inf
    )
    outside = np.flatnonzero(np.abs(F - target) > 0.02 * abs(target))
    if not len(outside):
        out["settling_time"] = 0.0
    elif outside[-1] == n - 1:
        out["settling_time"] = math.inf
    else:
        out["settling_time"] = float(t[outside[-1] + 1])
    out["overshoot"] = (
        float(max(0.0, (np.max(F) - target) / abs(target) * 100.0)) if target else 0.0
    )
    out["steady_state_error"] = float(np.mean(error[int(0.9 * n) :]))
    out["peak_force"] = float(np.max(F))
    out["iae"] = float(np.sum(np.abs(error[1:]) + np.abs(error[:-1])) * (t[1] - t[0]) / 2)
    return out
