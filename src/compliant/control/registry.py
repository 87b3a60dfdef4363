"""Compensators by the names that scenario files use (``[controller] type = ...``)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from .adaptive_compliance import MRACompliance, MRACParams, StabilityBeta, StabilityBetaParams
from .adaptive_pid import (
    AdaptivePID,
    AdaptivePIDParams,
    AdaptivePIDVelocity,
    AdaptivePIDVelocityParams,
)
from .admittance import PID, AdaptivePI, AdaptivePIParams, PIDParams
from .base import Compensator
from .compliance import (
    Impedance,
    ImpedanceParams,
    Lag,
    LagFeedforward,
    LagFeedforwardParams,
    LagParams,
)
from .uniform import Uniform, UniformParams

__all__ = ["COMPENSATORS", "CompensatorEntry"]


@dataclass(frozen=True)
class CompensatorEntry:
    """A compensator class, its parameter class and any parameters the name fixes.

    ``example``: a working parameter set (without ``dt``) on the paper's servo, in inch,
    second, pound-force: the paper's own gains where it gives them (Section 6,
    docs/equations.md §2.1, §3.3), otherwise values consistent with them.
    """

    params: type
    compensator: type[Compensator]
    summary: str
    example: dict[str, Any]
    fixed: dict[str, Any] = field(default_factory=dict)

    def build(self, **values: Any) -> Compensator:
        """The compensator with parameters ``values`` (plus the fixed ones)."""
        return self.compensator(self.params(**{**values, **self.fixed}))


_MRAC = dict(
    tau_m=0.2,
    k_m=50.0,
    k_d=0.05,
    k_s=1.0,
    alpha0=1e-5,
    beta0=1e-5,
    gamma1=1e-7,
    lambda1=1e-3,
    sigma1=1e-4,
    sigma2=1e-4,
)  # (72)-(73)
_ADAPTIVE_PID = dict(
    alpha1=50.0,
    alpha2=0.1,
    beta1=0.05,
    beta2=1e-3,
    gamma1=0.01,
    gamma2=1e-4,
    k_p0=0.005,
    k_d0=0.005,
)  # docs/equations.md §2.1
_VELOCITY = dict(
    w_p=0.5,
    w_v=1.0,
    alpha1=50.0,
    alpha2=0.1,
    beta1=0.05,
    beta2=1e-3,
    lambda1=100.0,
    lambda2=1.0,
    sigma1=0.01,
    sigma2=0.01,
    sigma3=0.01,
    k_p0=0.005,
    k_v0=0.5,
)
_STABILITY_BETA = dict(
    k_d=0.05, k_s=1.0, alpha=0.002, beta0=0.0099, gamma=0.012, tau=5.0, F_m=10.0
)  # docs/equations.md §3.3

COMPENSATORS: dict[str, CompensatorEntry] = {
    "pi": CompensatorEntry(
        PIDParams, PID, "fixed PI (21)-(26)", dict(k_p=0.004, k_i=0.1), {"k_d": 0.0}
    ),
    "pid": CompensatorEntry(
        PIDParams, PID, "fixed PID with filtered derivative", dict(k_p=0.004, k_i=0.1, k_d=0.001)
    ),
    "adaptive-pi": CompensatorEntry(
        AdaptivePIParams,
        AdaptivePI,
        "adaptive PI (27), (31)",
        dict(k_p0=0.004, k_i=0.1, alpha=1e-4),
    ),  # (71)
    "adaptive-pid": CompensatorEntry(
        AdaptivePIDParams, AdaptivePID, "adaptive PID (15)-(19)", _ADAPTIVE_PID
    ),
    "adaptive-pid-velocity": CompensatorEntry(
        AdaptivePIDVelocityParams,
        AdaptivePIDVelocity,
        "adaptive PID, velocity form (20)",
        _VELOCITY,
    ),
    "lag": CompensatorEntry(LagParams, Lag, "conventional lag (33)", dict(k_d=0.05, k_s=1.0)),
    "damping": CompensatorEntry(
        LagParams, Lag, "Whitney's damping control", dict(k_d=0.5), {"k_s": 0.0}
    ),
    "lag-feedforward": CompensatorEntry(
        LagFeedforwardParams,
        LagFeedforward,
        "lag-plus-feedforward (35), (49)",
        dict(k_d=0.05, k_s=1.0, alpha=0.0025, beta=0.0099),
    ),
    "impedance": CompensatorEntry(
        ImpedanceParams, Impedance, "classical impedance (74)", dict(m=0.01, d=0.5, k=20.0)
    ),
    "stability-beta": CompensatorEntry(
        StabilityBetaParams, StabilityBeta, "stability-based adaptive beta (53)", _STABILITY_BETA
    ),
    "mrac": CompensatorEntry(
        MRACParams, MRACompliance, "MRAC adaptive compliance (67)-(70)", _MRAC
    ),
    "uniform": CompensatorEntry(
        UniformParams,
        Uniform,
        "uniform: PI scheduled on the estimated stiffness (U1)-(U2)",
        dict(K_m=1e4, b=25.0, a=10.0, k_min=1.0, k_max=1e5, tau=0.4, kappa=0.8),
    ),
}
