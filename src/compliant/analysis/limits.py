"""Stiffness limits ``k_e,max`` of a constant-gain loop, continuous and sampled.

``k_e,max`` is the stiffness at which the loop first loses stability going up from
``k_lo``: a grid scan on a log scale (``k_lo`` to ``k_hi``), then bisection of the first
stable-to-unstable interval to a relative tolerance. ``None`` means stable over the whole
range (no finite limit up to ``k_hi``); ``0.0`` means unstable already at ``k_lo``.
Continuous verdicts come from Routh-Hurwitz; sampled ones from the eigenvalues in ``z``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..models import ServoAxisParams
from .loop import Linearisation, characteristic, sampled_poles
from .routh import routh

__all__ = [
    "K_E_RANGE",
    "k_e_max",
    "k_e_max_continuous",
    "k_e_max_sampled",
    "stable_continuous",
    "stable_sampled",
]

#: The default stiffness range searched (lb/in in the paper's units).
K_E_RANGE = (1e-1, 1e7)


def stable_continuous(
    axis: ServoAxisParams, K: Linearisation, k_e: float, *, rigid: bool = False
) -> bool:
    """Routh-Hurwitz verdict of the continuous loop at ``k_e``."""
    return routh(characteristic(axis, K, k_e, rigid=rigid)).stable


def stable_sampled(
    axis: ServoAxisParams,
    K: Linearisation,
    k_e: float,
    period: float,
    delay: int = 0,
    *,
    rigid: bool = False,
) -> bool:
    """All eigenvalues of the sampled loop strictly inside the unit circle."""
    return bool(np.max(np.abs(sampled_poles(axis, K, k_e, period, delay, rigid=rigid))) < 1.0)


def k_e_max(
    stable: Callable[[float], bool],
    k_range: tuple[float, float] = K_E_RANGE,
    *,
    points: int = 161,
    rtol: float = 1e-9,
) -> float | None:
    """The first stiffness in ``k_range`` where ``stable(k_e)`` turns false (module docstring)."""
    grid = np.geomspace(k_range[0], k_range[1], points)
    if not stable(float(grid[0])):
        return 0.0
    lo = float(grid[0])
    for k in grid[1:]:
        if not stable(float(k)):
            hi = float(k)
            while hi / lo - 1.0 > rtol:
                mid = float(np.sqrt(lo * hi))
                lo, hi = (mid, hi) if stable(mid) else (lo, mid)
            return float(np.sqrt(lo * hi))
        lo = float(k)
    return None


def k_e_max_continuous(
    axis: ServoAxisParams,
    K: Linearisation,
    *,
    rigid: bool = False,
    k_range: tuple[float, float] = K_E_RANGE,
) -> float | None:
    """``k_e,max`` of the continuous loop (Routh), ``None`` if stable over ``k_range``."""
    return k_e_max(lambda k: stable_continuous(axis, K, k, rigid=rigid), k_range)


def k_e_max_sampled(
    axis: ServoAxisParams,
    K: Linearisation,
    period: float,
    delay: int = 0,
    *,
    rigid: bool = False,
    k_range: tuple[float, float] = K_E_RANGE,
) -> float | None:
    """``k_e,max(T, n)`` of the sampled loop, ``None`` if stable over ``k_range``."""
    return k_e_max(lambda k: stable_sampled(axis, K, k, period, delay, rigid=rigid), k_range)
