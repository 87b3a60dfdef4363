"""What analysis needs from a law, declared by the law: its constant-gain form and the
paper's stability conditions on it (numbers in, numbers out; nothing is simulated).

Every parameter class that can be analysed has ``linearise(axis, k_e) -> Linearisation``
(the law as ``K(s) = num/den`` with its adaptation frozen or linearised, the ``note``
saying how) and ``conditions(axis, k_e) -> list[Condition]`` (each inequality of the
paper that applies, with its margin). The shared pieces are here: the PID and
lead-lag fractions, and the conditions of the PI loop (25), (26) and of the
lag-plus-feedforward loop (38)-(42), which several laws reuse. ``axis`` is a
:class:`compliant.models.ServoAxisParams` (``a``, ``b``, ``b'``, ``J_m``).

A margin is "allowed minus actual", in the units of the gain the condition bounds:
positive means the condition holds. ``b'/(b k_e) = 1/k_e + 1/K_m`` is kept exact.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from ..models import ServoAxisParams

__all__ = [
    "AnalysisError",
    "Condition",
    "Linearisation",
    "beta_max",
    "condition_25",
    "condition_26",
    "condition_40",
    "condition_41",
    "condition_42",
    "condition_static",
    "lead_lag_conditions",
    "lead_lag_fraction",
    "make_condition",
    "pid_fraction",
]


class AnalysisError(ValueError):
    """An analysis that does not apply, or bad numbers given to one."""


@dataclass(frozen=True)
class Linearisation:
    """A compensator as a transfer function ``K(s) = num/den`` (highest power first)."""

    num: np.ndarray
    den: np.ndarray
    mode: str  # "admittance" or "compliance"
    note: str


@dataclass(frozen=True)
class Condition:
    """One inequality of the paper: its equation number, statement, margin and verdict."""

    equation: str
    statement: str
    margin: float
    holds: bool

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def make_condition(equation: str, statement: str, margin: float) -> Condition:
    """The condition with ``margin`` (> 0: it holds)."""
    return Condition(equation, statement, float(margin), bool(margin > 0))


def pid_fraction(
    k_p: float, k_i: float, k_d: float, omega_f: float, k_f: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """``k_p + k_i/s + k_d w s/(s + w) + k_f w/(s + w)`` as one fraction (``w = omega_f``)."""
    if k_d == 0.0 and k_f == 0.0:
        return (
            (np.array([k_p, k_i]), np.array([1.0, 0.0]))
            if k_i
            else (np.array([k_p]), np.array([1.0]))
        )
    w = omega_f
    num = np.polyadd(
        np.polyadd(np.polymul([k_p], [1.0, w, 0.0]), [k_i, k_i * w]),
        np.polyadd([k_d * w, 0.0, 0.0], [k_f * w, 0.0]),
    )
    return num, np.array([1.0, w, 0.0])


def lead_lag_fraction(
    alpha: float, beta: float, k_d: float, k_s: float
) -> tuple[np.ndarray, np.ndarray]:
    """``(alpha s + beta)/(k_d s + k_s)`` (35)."""
    return np.array([alpha, beta], dtype=float), np.array([k_d, k_s], dtype=float)


def condition_25(axis: ServoAxisParams, k_e: float, k_p: float, k_i: float) -> Condition:
    """(25), Barbashin / Routh for the PI loop: ``0 < k_i < a (k_p + b'/(b k_e))``."""
    bound = axis.a * (k_p + axis.b_prime(k_e) / (axis.b * k_e))
    return make_condition("(25)", "0 < k_i < a (k_p + b'/(b k_e))", min(bound - k_i, k_i))


def condition_26(axis: ServoAxisParams, k_p: float, k_i: float) -> Condition:
    """(26), for every ``k_e`` (the root-locus asymptotes stay left): ``0 < k_i < a k_p``."""
    return make_condition("(26)", "0 < k_i < a k_p (every k_e)", min(axis.a * k_p - k_i, k_i))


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
    return make_condition(
        "(40)", "beta < beta_max (Routh on (38))", beta_max(axis, k_e, k_d, k_s, alpha) - beta
    )


def condition_static(axis: ServoAxisParams, k_e: float, k_s: float, beta: float) -> Condition:
    """Constant term of (38) positive, needed by a negative ``beta``: ``beta > -b' k_s/(b k_e)``."""
    return make_condition(
        "(38) s^0", "beta > -b' k_s/(b k_e)", beta + axis.b_prime(k_e) * k_s / (axis.b * k_e)
    )


def condition_41(
    axis: ServoAxisParams, k_d: float, k_s: float, alpha: float, beta: float
) -> Condition:
    """(37), (41), sufficient for stiff environments: ``beta < alpha (a + k_s/k_d)``."""
    return make_condition("(41)", "beta < alpha (a + k_s/k_d)", alpha * (axis.a + k_s / k_d) - beta)


def condition_42(k_d: float, k_s: float, alpha: float, beta: float) -> Condition:
    """(42), conservative, needs no robot or environment data: ``beta/alpha < k_s/k_d``."""
    margin = float(alpha * k_s / k_d - beta)
    return Condition(
        "(42)", "beta/alpha < k_s/k_d (alpha > 0)", margin, bool(alpha > 0 and margin > 0)
    )


def lead_lag_conditions(
    axis: ServoAxisParams, k_e: float, k_d: float, k_s: float, alpha: float, beta: float
) -> list[Condition]:
    """(40), the constant term of (38), (41) and (42) for ``(alpha s + beta)/(k_d s + k_s)``."""
    return [
        condition_40(axis, k_e, k_d, k_s, alpha, beta),
        condition_static(axis, k_e, k_s, beta),
        condition_41(axis, k_d, k_s, alpha, beta),
        condition_42(k_d, k_s, alpha, beta),
    ]
