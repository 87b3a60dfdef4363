"""The paper's stability conditions, each a function returning its margin and verdict.

A margin is "allowed minus actual", in the units of the gain the condition bounds:
positive means the condition holds. ``b'/(b k_e) = 1/k_e + 1/K_m`` is kept exact.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

from ..control import (
    AdaptivePIParams,
    LagFeedforwardParams,
    MRACParams,
    PIDParams,
    StabilityBetaParams,
)
from ..models import ServoAxisParams
from .loop import matched_gains

__all__ = [
    "Condition",
    "beta_max",
    "condition_25",
    "condition_26",
    "condition_29",
    "condition_40",
    "condition_41",
    "condition_42",
    "condition_51",
    "condition_55",
    "condition_56",
    "condition_static",
    "paper_conditions",
]


@dataclass(frozen=True)
class Condition:
    """One inequality of the paper: its equation number, statement, margin and verdict."""

    equation: str
    statement: str
    margin: float
    holds: bool

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def _make(equation: str, statement: str, margin: float) -> Condition:
    return Condition(equation, statement, float(margin), bool(margin > 0))


def condition_25(axis: ServoAxisParams, k_e: float, k_p: float, k_i: float) -> Condition:
    """(25), Barbashin / Routh for the PI loop: ``0 < k_i < a (k_p + b'/(b k_e))``."""
    bound = axis.a * (k_p + axis.b_prime(k_e) / (axis.b * k_e))
    return _make("(25)", "0 < k_i < a (k_p + b'/(b k_e))", min(bound - k_i, k_i))


def condition_26(axis: ServoAxisParams, k_p: float, k_i: float) -> Condition:
    """(26), for every ``k_e`` (the root-locus asymptotes stay left): ``0 < k_i < a k_p``."""
    return _make("(26)", "0 < k_i < a k_p (every k_e)", min(axis.a * k_p - k_i, k_i))


def condition_29(axis: ServoAxisParams, k_e: float, k_p0: float, k_i: float) -> Condition:
    """(29), the adaptive PI for every gain history: ``0 < k_i < a (k_p0 + b'/(b k_e))``."""
    c = condition_25(axis, k_e, k_p0, k_i)
    return Condition("(29)", "0 < k_i < a (k_p0 + b'/(b k_e))", c.margin, c.holds)


def beta_max(axis: ServoAxisParams, k_e: float, k_d: float, k_s: float, alpha: float) -> float:
    """(40): ``a k_s^2/(b k_e k_d) + a^2 k_s/(b k_e) + a b' k_d/(b k_e) + alpha (a + k_s/k_d)``."""
    a, b, bp = axis.a, axis.b, axis.b_prime(k_e)
    return (
        a * k_s**2 / (b * k_e * k_d)
        + a**2 * k_s / (b * k_e)
        + a * bp * k_d / (b * k_e)
        + alpha * (a + k_s / k_d)
    )


def condition_40(
    axis: ServoAxisParams, k_e: float, k_d: float, k_s: float, alpha: float, beta: float
) -> Condition:
    """(39)-(40), Routh on (38): ``beta < beta_max``."""
    return _make(
        "(40)", "beta < beta_max (Routh on (38))", beta_max(axis, k_e, k_d, k_s, alpha) - beta
    )


def condition_static(axis: ServoAxisParams, k_e: float, k_s: float, beta: float) -> Condition:
    """Constant term of (38) positive, needed by a negative ``beta``: ``beta > -b' k_s/(b k_e)``."""
    return _make(
        "(38) s^0", "beta > -b' k_s/(b k_e)", beta + axis.b_prime(k_e) * k_s / (axis.b * k_e)
    )


def condition_41(
    axis: ServoAxisParams, k_d: float, k_s: float, alpha: float, beta: float
) -> Condition:
    """(37), (41), sufficient for stiff environments: ``beta < alpha (a + k_s/k_d)``."""
    return _make("(41)", "beta < alpha (a + k_s/k_d)", alpha * (axis.a + k_s / k_d) - beta)


def condition_42(k_d: float, k_s: float, alpha: float, beta: float) -> Condition:
    """(42), conservative, needs no robot or environment data: ``beta/alpha < k_s/k_d``."""
    margin = float(alpha * k_s / k_d - beta)
    return Condition(
        "(42)", "beta/alpha < k_s/k_d (alpha > 0)", margin, bool(alpha > 0 and margin > 0)
    )


def condition_51(axis: ServoAxisParams, k_e: float, p: StabilityBetaParams) -> Condition:
    """(51) with the bound (54): ``beta_m < beta_max`` of (40)."""
    return _make(
        "(51)",
        "beta + F dbeta/dF <= beta_m < beta_max",
        beta_max(axis, k_e, p.k_d, p.k_s, p.alpha) - float(p.beta_m()),
    )


def condition_55(axis: ServoAxisParams, p: StabilityBetaParams) -> Condition:
    """(55), sufficient: ``beta_m < alpha (a + k_s/k_d)``."""
    return _make(
        "(55)",
        "beta_m < alpha (a + k_s/k_d)",
        p.alpha * (axis.a + p.k_s / p.k_d) - float(p.beta_m()),
    )


def condition_56(p: StabilityBetaParams) -> Condition:
    """(56), conservative, robot- and environment-free: ``beta_m/alpha < k_s/k_d``."""
    return _make("(56)", "beta_m/alpha < k_s/k_d", p.alpha * p.k_s / p.k_d - float(p.beta_m()))


def paper_conditions(params: object, axis: ServoAxisParams, k_e: float) -> list[Condition]:
    """Every condition of the paper that applies to the compensator of ``params`` at ``k_e``.

    For MRAC the lag-plus-feedforward conditions are evaluated at ``alpha0`` and the
    ``beta`` matched to the target on ``k_e``, as :func:`compliant.analysis.loop.linearise`.
    """
    p = params
    if isinstance(p, PIDParams) and p.k_d == 0.0:
        return [condition_25(axis, k_e, p.k_p, p.k_i), condition_26(axis, p.k_p, p.k_i)]
    if isinstance(p, AdaptivePIParams):
        return [condition_29(axis, k_e, p.k_p0, p.k_i), condition_26(axis, p.k_p0, p.k_i)]
    if isinstance(p, LagFeedforwardParams | MRACParams):
        if isinstance(p, LagFeedforwardParams):
            alpha, beta = p.alpha, p.beta
        else:
            alpha, beta = p.alpha0, matched_gains(axis, p, k_e)[1]
        return [
            condition_40(axis, k_e, p.k_d, p.k_s, alpha, beta),
            condition_static(axis, k_e, p.k_s, beta),
            condition_41(axis, p.k_d, p.k_s, alpha, beta),
            condition_42(p.k_d, p.k_s, alpha, beta),
        ]
    if isinstance(p, StabilityBetaParams):
        return [condition_51(axis, k_e, p), condition_55(axis, p), condition_56(p)]
    return []
