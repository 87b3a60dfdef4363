"""Root loci over the environment stiffness ``k_e`` (data only; plots in compliant.report).

``Delta(s) = A(s) + k_e B(s)`` (:func:`compliant.analysis.loop.contact_polynomials`) is an
ordinary root locus of ``B/A`` with ``k_e`` as the gain, computed by python-control.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from ..models import ServoAxisParams
from .loop import Linearisation, contact_polynomials

__all__ = ["RootLocus", "asymptotes", "root_locus_map"]


@dataclass(frozen=True)
class RootLocus:
    """Closed-loop poles ``loci[i, :]`` at stiffness ``k_e[i]``, with the locus's ends."""

    k_e: np.ndarray
    loci: np.ndarray
    open_loop_poles: np.ndarray  # roots of A: the poles at k_e -> 0
    zeros: np.ndarray  # roots of B: where poles go as k_e -> infinity
    centre: float | None  # asymptote centre (None when no asymptotes)
    angles: tuple[float, ...]  # asymptote angles in degrees, in (-180, 180]


def asymptotes(A: np.ndarray, B: np.ndarray) -> tuple[float | None, tuple[float, ...]]:
    """Centre and angles of the asymptotes of the locus of ``A + k B`` (rules of root locus).

    ``n - m`` asymptotes at ``(2q + 1) 180 / (n - m)`` degrees through
    ``(sum of poles - sum of zeros) / (n - m)``.

    >>> centre, angles = asymptotes(np.array([1.0, 10.0, 100.0, 0.0]), np.array([100.0]))
    >>> round(centre, 6), angles   # s (s^2 + 10 s + 100) + k
    (-3.333333, (60.0, 180.0, -60.0))
    """
    A, B = np.trim_zeros(np.asarray(A, float), "f"), np.trim_zeros(np.asarray(B, float), "f")
    excess = len(A) - len(B)
    if excess <= 0:
        return None, ()
    centre = float(np.real(np.sum(np.roots(A)) - np.sum(np.roots(B))) / excess)
    angles = []
    for q in range(excess):
        angle = (2 * q + 1) * 180.0 / excess
        angles.append(angle - 360.0 if angle > 180.0 else angle)
    return centre, tuple(angles)


def root_locus_map(
    axis: ServoAxisParams, K: Linearisation, k_e: np.ndarray | None = None, *, rigid: bool = False
) -> RootLocus:
    """The closed-loop poles over ``k_e`` (default: 400 points from 1e-1 to 1e7)."""
    k_e = np.geomspace(1e-1, 1e7, 400) if k_e is None else np.asarray(k_e, dtype=float)
    A, B = contact_polynomials(axis, K, rigid=rigid)
    data = control.root_locus_map(control.tf(B, A), gains=k_e)
    centre, angles = asymptotes(A, B)
    return RootLocus(
        k_e, np.asarray(data.loci), np.roots(A), np.roots(np.trim_zeros(B, "f")), centre, angles
    )
