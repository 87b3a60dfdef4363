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

__all__ = ["COMPENSATORS", "CompensatorEntry"]


@dataclass(frozen=True)
class CompensatorEntry:
    """A compensator class, its parameter class and any parameters the name fixes."""

    params: type
    compensator: type[Compensator]
    summary: str
    fixed: dict[str, Any] = field(default_factory=dict)

    def build(self, **values: Any) -> Compensator:
        """The compensator with parameters ``values`` (plus the fixed ones)."""
        return self.compensator(self.params(**{**values, **self.fixed}))


COMPENSATORS: dict[str, CompensatorEntry] = {
    "pi": CompensatorEntry(PIDParams, PID, "fixed PI (21)-(26)", {"k_d": 0.0}),
    "pid": CompensatorEntry(PIDParams, PID, "fixed PID with filtered derivative"),
    "adaptive-pi": CompensatorEntry(AdaptivePIParams, AdaptivePI, "adaptive PI (27), (31)"),
    "adaptive-pid": CompensatorEntry(AdaptivePIDParams, AdaptivePID, "adaptive PID (15)-(19)"),
    "adaptive-pid-velocity": CompensatorEntry(
        AdaptivePIDVelocityParams, AdaptivePIDVelocity, "adaptive PID, velocity form (20)"
    ),
    "lag": CompensatorEntry(LagParams, Lag, "conventional lag (33)"),
    "damping": CompensatorEntry(LagParams, Lag, "Whitney's damping control", {"k_s": 0.0}),
    "lag-feedforward": CompensatorEntry(
        LagFeedforwardParams, LagFeedforward, "lag-plus-feedforward (35), (49)"
    ),
    "impedance": CompensatorEntry(ImpedanceParams, Impedance, "classical impedance (74)"),
    "stability-beta": CompensatorEntry(
        StabilityBetaParams, StabilityBeta, "stability-based adaptive beta (53)"
    ),
    "mrac": CompensatorEntry(MRACParams, MRACompliance, "MRAC adaptive compliance (67)-(70)"),
}
