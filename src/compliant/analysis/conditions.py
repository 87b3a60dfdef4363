"""The paper's stability conditions, each a function returning its margin and verdict.

Each law declares the conditions that apply to it (its parameters' ``conditions``,
:mod:`compliant.control.linear`); this module gathers them for the analysis.
A margin is "allowed minus actual", in the units of the gain the condition bounds:
positive means the condition holds.
"""

from __future__ import annotations

from typing import Any

from ..control.admittance import condition_29
from ..control.linear import (
    Condition,
    beta_max,
    condition_25,
    condition_26,
    condition_40,
    condition_41,
    condition_42,
    condition_static,
)
from ..models import ServoAxisParams

__all__ = [
    "Condition",
    "beta_max",
    "condition_25",
    "condition_26",
    "condition_29",
    "condition_40",
    "condition_41",
    "condition_42",
    "condition_static",
    "paper_conditions",
]


def paper_conditions(params: Any, axis: ServoAxisParams, k_e: float) -> list[Condition]:
    """Every condition of the paper that applies to the compensator of ``params`` at ``k_e``
    (none for a law that declares none)."""
    conditions = getattr(params, "conditions", None)
    return [] if conditions is None else conditions(axis, k_e)
