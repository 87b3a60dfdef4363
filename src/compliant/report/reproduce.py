"""``compliant reproduce``: the paper's Section 6 on the one-axis model, figure by figure."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..scenarios import Case, build_compensator, load, run, run_cases
from .claims import Claim, beta_star, claims_6_1, claims_6_2
from .figures import plot_adaptive_pid, plot_force, plot_gains
from .outputs import prepare_out, write_atomic, write_cases, write_json

__all__ = ["reproduce"]


def _figure(out: Path, name: str, draw: Any, *args: Any, **kwargs: Any) -> Path:
    return write_atomic(out / name, lambda tmp: draw(*args, tmp, **kwargs))


def reproduce(out: str | Path) -> dict[str, Any]:
    """Run ``paper-6.1``, ``paper-6.2`` and ``adaptive-pid``; write figures, data and claims.

    Writes ``fig16a.png``, ``fig16b.png``, ``fig17a.png``, ``fig17b.png``,
    ``adaptive-pid.png``, one folder of ``timeseries.csv`` per scenario, and
    ``claims.json``. Returns the claims and the adaptive-PID model-following errors.
    """
    out = prepare_out(out)
    s61, s62, spid = load("paper-6.1"), load("paper-6.2"), load("adaptive-pid")
    r61, r62 = run(s61), run(s62)
    pid_cases = run_cases(spid)
    for scenario, cases in ((s61, [Case(None, r61)]), (s62, [Case(None, r62)]), (spid, pid_cases)):
        key = scenario.sweep[0] if scenario.sweep else None
        write_cases(prepare_out(out / scenario.name), cases, key)
    k_p0 = s61.controller["k_p0"]
    _figure(
        out,
        "fig16a.png",
        plot_force,
        r61,
        title="Figure 16a: contact force, adaptive PI admittance (71), one-axis model",
        target_label="$F_r$ (setpoint)",
    )
    _figure(
        out,
        "fig16b.png",
        plot_gains,
        r61,
        names=["k_p"],
        title="Figure 16b: adaptive proportional gain $k_p = k_{p0} + \\alpha e^2$ (27)",
        expected={"k_p": [(0.0, float(r61.t[-1]), k_p0, "$k_{p0}$")]},
    )
    _figure(
        out,
        "fig17a.png",
        plot_force,
        r62,
        title="Figure 17a: contact force, MRAC adaptive compliance (67)-(70), one-axis model",
        target_label="$F_m$ (target model (72))",
    )
    params = build_compensator(s62).params
    assert s62.axis is not None
    k_e = r62["k_e"]
    t_change = float(r62.t[np.flatnonzero(np.diff(k_e))[0] + 1]) if np.any(np.diff(k_e)) else 0.0
    expected = [
        (
            0.0,
            t_change,
            beta_star(s62.axis, params.k_m, float(k_e[0]), params.k_s),
            f"(47) for $k_e$ = {k_e[0]:g}",
        ),
        (
            t_change,
            float(r62.t[-1]),
            beta_star(s62.axis, params.k_m, float(k_e[-1]), params.k_s),
            f"(47) for $k_e$ = {k_e[-1]:g}",
        ),
    ]
    _figure(
        out,
        "fig17b.png",
        plot_gains,
        r62,
        names=["beta", "alpha"],
        title="Figure 17b: adaptive gains of the compliance compensator",
        expected={"beta": expected},
    )
    pid = [(float(c.value), c.result) for c in pid_cases]
    _figure(
        out,
        "adaptive-pid.png",
        plot_adaptive_pid,
        pid,
        title="Adaptive PID (15)-(18): force error against the reference model (17)",
    )
    claims: list[Claim] = claims_6_1(r61, k_p0, t_change) + claims_6_2(
        r62, s62.axis, params, t_change
    )
    rms = {f"{k:g}": float(np.sqrt(np.mean((r["e"] - r["e_m"]) ** 2))) for k, r in pid}
    report = {"claims": [c.as_dict() for c in claims], "adaptive_pid_rms_e_minus_e_m": rms}
    write_json(out / "claims.json", report)
    return {"claims": claims, "adaptive_pid_rms": rms}
