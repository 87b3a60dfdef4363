"""How far a run's force moves when its surface moves by far less than a measurement can
tell: the conditioning check (``compliant run --check-conditioning``).

Machines differ in their last digits (BLAS kernels, SIMD widths, fused multiply-add): a
run whose force depends on them gives another trace on every machine, and its numbers
are noise. A well-conditioned loop carries a relative change ``rel`` of its inputs into
its force as a change of about ``rel`` times the force: here every stiffness of the
surface (``k_en``, its changes, strips and series sensor) and the force setpoint (for
proximity control, the distance kept and the force threshold) are multiplied by
``1 + rel`` and the run repeated. A loop that limit-cycles on a discontinuity (a limiter working its
limits back and forth, a fault raised at one sample or the next) amplifies it by many
orders.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from ..models import SurfaceParams
from .runner import run
from .schema import Scenario

__all__ = ["AMPLIFICATION_LIMIT", "conditioning", "perturbed"]

#: A run whose force moves by more than this times the relative change of its stiffness
#: (relative to the run's largest force) is ill-conditioned: at 1e-16, the rounding of
#: one operation, it would still differ in the 12th digit.
AMPLIFICATION_LIMIT = 1e4


def perturbed(scenario: Scenario, rel: float) -> Scenario:
    """``scenario`` with every stiffness of its surface, its force setpoint and, for
    proximity control, its distance and force threshold multiplied by ``1 + rel``."""
    s: SurfaceParams = scenario.surface
    f = 1.0 + rel
    surface = dataclasses.replace(
        s,
        k_en=s.k_en * f,
        k_sn=s.k_sn * f,
        changes=tuple((t, k * f) for t, k in s.changes),
        strips=tuple((a, b, k * f) for a, b, k in s.strips),
    )
    changes: dict[str, Any] = {"surface": surface}
    if scenario.setpoint is not None:
        changes["setpoint"] = dataclasses.replace(scenario.setpoint, F_r=scenario.setpoint.F_r * f)
    if scenario.proximity is not None:
        p = scenario.proximity
        changes["proximity"] = dataclasses.replace(
            p, distance_target=p.distance_target * f, F_T=p.F_T * f
        )
    return dataclasses.replace(scenario, **changes)


def conditioning(scenario: Scenario, rel: float = 1e-12, base: Any = None) -> dict[str, Any]:
    """The run of ``scenario`` (or ``base``, its result already computed) against the run
    with its stiffness changed by ``rel`` relative: ``max_dF`` (the largest difference of
    the force, in the scenario's units), ``max_dx_f`` (of the command ``x_f``), ``t`` (when
    the force's is largest), ``amplification`` (``max_dF`` over
    ``rel`` times the largest force) and ``well_conditioned`` (at most
    ``AMPLIFICATION_LIMIT``)."""
    if not (math.isfinite(rel) and 0.0 < abs(rel) < 1e-3):
        raise ValueError(f"conditioning: the perturbation must be in (0, 1e-3), got {rel!r}")
    a = run(scenario) if base is None else base
    b = run(perturbed(scenario, rel))
    dF = np.abs(np.asarray(a["F"]) - np.asarray(b["F"]))
    i = int(np.argmax(dF))
    scale = max(float(np.max(np.abs(a["F"]))), 1e-300)
    amplification = float(dF[i]) / (abs(rel) * scale)
    return {
        "perturbation": rel,
        "max_dF": float(dF[i]),
        "max_dx_f": float(np.max(np.abs(np.asarray(a["x_f"]) - np.asarray(b["x_f"])))),
        "t": float(a["t"][i]),
        "amplification": amplification,
        "well_conditioned": amplification <= AMPLIFICATION_LIMIT,
    }
