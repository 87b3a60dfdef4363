"""The claims of the paper's Section 6, each measured on a recorded run."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from ..models import ServoAxisParams
from ..sim import Result

__all__ = ["Claim", "beta_star", "claims_6_1", "claims_6_2", "recovery_time"]


@dataclass(frozen=True)
class Claim:
    """One statement of the paper beside what the simulation shows."""

    section: str
    claim: str
    paper: str
    ours: str
    holds: bool

    def as_dict(self) -> dict[str, Any]:
        return {**asdict(self), "holds": bool(self.holds)}


def beta_star(axis: ServoAxisParams, k_m: float, k_e: float, k_s: float = 1.0) -> float:
    """The ``beta`` that makes the apparent stiffness ``k_m`` (47): ``k_s/k_m - b' k_s/(b k_e)``."""
    return k_s / k_m - axis.b_prime(k_e) * k_s / (axis.b * k_e)


def recovery_time(result: Result, t0: float, band: float, t1: float = np.inf) -> float:
    """Time after ``t0`` until ``|F - F_target|`` stays within ``band`` up to ``t1``.

    ``inf`` if it is still outside at the last sample before ``t1``.
    """
    t = result.t
    outside = (t >= t0) & (t < t1) & (np.abs(result["F"] - result["F_target"]) > band)
    if not outside.any():
        return 0.0
    last = int(np.flatnonzero(outside)[-1])
    return float(t[last + 1] - t0) if last + 1 < len(t) and t[last + 1] < t1 else float("inf")


def claims_6_1(
    result: Result, k_p0: float, t_change: float = 2.5, section: str = "6.1"
) -> list[Claim]:
    """Section 6.1 (adaptive PI admittance) against the run of ``paper-6.1``."""
    t, F, k_p = result.t, result["F"], result["k_p"]
    settle = recovery_time(result, 1.0, 0.5, t_change)
    t_end = float(t[-1])
    kp_rise = float(np.max(k_p[t > t_change]) / k_p0)
    kp_end = float(k_p[-1] / k_p0)
    dip = result.at("F", t_change)
    back = recovery_time(result, t_change, 0.5)
    return [
        Claim(
            section,
            "F reaches the 10 lb setpoint by about 1 s",
            "steady state by 1 s",
            f"within 0.5 lb from t = {1.0 + settle:.2f} s",
            settle <= 0.25,
        ),
        Claim(
            section,
            "F dips when k_e drops at 2.5 s",
            "perturbed at 2.5 s",
            f"F = {dip:.2f} lb at 2.5 s",
            dip < 9.0,
        ),
        Claim(
            section,
            "F recovers to 10 lb by integral action",
            "settles again at 10 lb",
            f"within 0.5 lb {back:.2f} s after the drop; F(5) = {F[-1]:.3f} lb",
            back <= 1.5 and abs(F[-1] - 10.0) <= 0.3,
        ),
        Claim(
            section,
            "k_p rises during the transients",
            "k_p increases while e is large",
            f"max k_p / k_p0 = {kp_rise:.2f} after the drop",
            kp_rise > 1.5,
        ),
        Claim(
            section,
            "k_p returns to k_p0 in the steady state",
            "returns to k_p0",
            f"k_p({t_end:g}) / k_p0 = {kp_end:.4f}",
            abs(kp_end - 1.0) <= 0.01,
        ),
    ]


def claims_6_2(
    result: Result,
    axis: ServoAxisParams,
    params: Any,
    t_change: float = 2.5,
    section: str = "6.2",
) -> list[Claim]:
    """Section 6.2 (MRAC adaptive compliance) against the run of ``paper-6.2``."""
    t, F, F_m = result.t, result["F"], result["F_target"]
    k_e = result["k_e"]
    k_m, k_s, tau_m = params.k_m, params.k_s, params.tau_m
    before = (t >= 5 * tau_m) & (t < t_change)
    rms = float(np.sqrt(np.mean((F[before] - F_m[before]) ** 2)))
    F_pre = result.at("F", t_change - 0.1)
    back = recovery_time(result, t_change, 0.5)
    b1, b2 = result.at("beta", t_change - 0.1), result.at("beta", float(t[-1]))
    k1, k2 = float(k_e[0]), float(k_e[-1])
    s1, s2 = beta_star(axis, k_m, k1, k_s), beta_star(axis, k_m, k2, k_s)
    alpha_dev = float(np.max(np.abs(result["alpha"] / params.alpha0 - 1.0)))

    def apparent(beta: float, k: float) -> float:  # (45)
        return 1.0 / (beta / k_s + axis.b_prime(k) / (axis.b * k))

    return [
        Claim(
            section,
            "F tracks F_m after 5 tau_m = 1 s",
            "F tracks F_m exactly for t > 1",
            f"RMS(F - F_m) = {rms:.3f} lb over [1, 2.5) s",
            rms <= 0.1,  # "exactly": a tenth of a pound, 1% of the target
        ),
        Claim(
            section,
            "F settles at k_m y_r = 10 lb",
            "F_ss = 10 lb",
            f"F({t_change - 0.1:g}) = {F_pre:.3f} lb",
            abs(F_pre - 10.0) <= 0.5,
        ),
        Claim(
            section,
            "after the drop F is restored to F_m in about 1.5 s",
            "1.5 s",
            f"within 0.5 lb of F_m {back:.2f} s after the drop; F(5) = {F[-1]:.3f} lb",
            back <= 2.0 and abs(F[-1] - 10.0) <= 0.5,
        ),
        Claim(
            section,
            f"beta settles near 0.01 on k_e = {k1:g}",
            "beta_ss = 0.01",
            f"beta = {b1:.5f}, (47) gives {s1:.5f}",
            abs(b1 / s1 - 1.0) <= 0.1,
        ),
        Claim(
            section,
            f"beta settles near -0.02 on k_e = {k2:g}",
            "beta_ss = -0.02",
            f"beta = {b2:.5f}, (47) gives {s2:.5f}",
            abs(b2 / s2 - 1.0) <= 0.1,
        ),
        Claim(
            section,
            "apparent stiffness k_ap = k_m = 50 lb/in on both surfaces",
            "50 and 50",
            f"{apparent(b1, k1):.1f} and {apparent(b2, k2):.1f} lb/in (45)",
            all(abs(apparent(b, k) / k_m - 1.0) <= 0.1 for b, k in ((b1, k1), (b2, k2))),
        ),
        Claim(
            section,
            "alpha barely moves",
            "varies very slightly",
            f"max |alpha/alpha(0) - 1| = {alpha_dev:.2f}",
            alpha_dev <= 0.1,
        ),
    ]
