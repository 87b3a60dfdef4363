"""Every stability figure of one compensator on one axis, as a JSON-ready dict."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..models import ServoAxisParams
from .conditions import paper_conditions
from .limits import k_e_max_continuous, k_e_max_sampled
from .loop import characteristic, contact_polynomials, linearise, poles, sampled_poles
from .rlocus import asymptotes
from .routh import routh

__all__ = ["stability_summary"]


def _complex_list(values: np.ndarray) -> list[list[float]]:
    order = np.lexsort((np.imag(values), np.real(values)))
    return [[float(np.real(v)), float(np.imag(v))] for v in values[order]]


def stability_summary(
    params: object,
    axis: ServoAxisParams,
    k_e: float,
    *,
    period: float,
    delay: int = 0,
    rigid: bool = False,
) -> dict[str, Any]:
    """Limits, poles, Routh verdict, asymptotes and the paper's conditions at ``k_e``.

    The loop is the axis against a spring ``k_e`` (no damper), with the compensator
    linearised as :func:`compliant.analysis.loop.linearise` says (``linearisation``).
    """
    K = linearise(params, axis, k_e)
    verdict = routh(characteristic(axis, K, k_e, rigid=rigid))
    z = sampled_poles(axis, K, k_e, period, delay, rigid=rigid)
    centre, angles = asymptotes(*contact_polynomials(axis, K, rigid=rigid))
    return {
        "compensator": type(params).__name__,
        "linearisation": K.note,
        "servo_model": "rigid (b' = b)" if rigid else "exact (b' = b + k_e/J_m)",
        "environment": "spring k_e, no damper",
        "k_e": float(k_e),
        "period": float(period),
        "delay": int(delay),
        "k_e_max_continuous": k_e_max_continuous(axis, K, rigid=rigid),
        "k_e_max_sampled": k_e_max_sampled(axis, K, period, delay, rigid=rigid),
        "stable_continuous": verdict.stable,
        "routh": {
            "rhp": verdict.rhp,
            "special": list(verdict.special),
            "first_column": list(verdict.first_column),
        },
        "poles_continuous": _complex_list(poles(axis, K, k_e, rigid=rigid)),
        "stable_sampled": bool(np.max(np.abs(z)) < 1.0),
        "spectral_radius": float(np.max(np.abs(z))),
        "poles_sampled": _complex_list(z),
        "asymptotes": {"centre": centre, "angles_deg": list(angles)},
        "conditions": [c.as_dict() for c in paper_conditions(params, axis, k_e)],
    }
