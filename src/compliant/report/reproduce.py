"""``compliant reproduce``: the paper's Section 6 on the one-axis model and on the 7-DOF arm."""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Any

import numpy as np

from ..analysis import identify_step
from ..models import ServoAxisParams
from ..scenarios import Case, Scenario, build_compensator, load, run, run_cases
from ..sim import Result
from .claims import Claim, beta_star, claims_6_1, claims_6_2
from .figures import (
    plot_adaptive_pid,
    plot_force,
    plot_gains,
    plot_torques,
    plot_tracking,
)
from .outputs import prepare_out, write_atomic, write_cases, write_json

__all__ = ["OPEN_LOOP", "identify_open_loop", "reproduce"]

#: Section 6.1's open-loop identification: no force feedback, y_r a 0.2 in step, 3 s.
OPEN_LOOP = (
    "controller={type='pi', k_p=0.0, k_i=0.0}",
    "environment.changes=[]",
    "duration=3.0",
)


def _figure(out: Path, name: str, draw: Any, *args: Any, **kwargs: Any) -> Path:
    return write_atomic(out / name, functools.partial(draw, *args, **kwargs))


def identify_open_loop(name: str) -> tuple[dict[str, Any], ServoAxisParams]:
    """Section 6.1's identification on scenario ``name``: the fit, and the servo it implies."""
    scenario = load(name, OPEN_LOOP)
    r = run(scenario)
    k_e = scenario.surface.k_en
    fit = identify_step(r.t, r["F_meas"], float(r["x_r"][0] - r["x"][0]), k_e=k_e)
    assert fit.b is not None and fit.K_m is not None
    return fit.as_dict(), ServoAxisParams.from_ab(fit.a, fit.b, fit.K_m)


def _change_time(result: Result) -> float:
    k_e = result["k_e"]
    changes = np.flatnonzero(np.diff(k_e))
    return float(result.t[changes[0] + 1]) if len(changes) else float(result.t[-1])


def _beta_lines(axis: ServoAxisParams, params: Any, result: Result, label: str) -> list[Any]:
    k_e, t_change, t_end = result["k_e"], _change_time(result), float(result.t[-1])
    return [
        (
            0.0,
            t_change,
            beta_star(axis, params.k_m, float(k_e[0]), params.k_s),
            f"(47) for $k_e$ = {k_e[0]:g}{label}",
        ),
        (
            t_change,
            t_end,
            beta_star(axis, params.k_m, float(k_e[-1]), params.k_s),
            f"(47) for $k_e$ = {k_e[-1]:g}{label}",
        ),
    ]


def _one_axis_figures(out: Path, r61: Result, r62: Result, s61: Scenario, s62: Scenario) -> None:
    k_p0 = s61.controller.k_p0
    params = build_compensator(s62).params
    assert s62.axis is not None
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
    _figure(
        out,
        "fig17b.png",
        plot_gains,
        r62,
        names=["beta", "alpha"],
        title="Figure 17b: adaptive gains of the compliance compensator",
        expected={"beta": _beta_lines(s62.axis, params, r62, "")},
    )


def _arm_figures(
    out: Path, runs: dict[str, Result], arm_axis: ServoAxisParams, s62: Scenario
) -> str:
    """Figures 16-17 from the arm beside the one-axis curves; tracking, torques, a picture."""
    params = build_compensator(s62).params
    k_p0 = load("paper-6.1-arm").controller.k_p0
    for fig, study, law, target in (
        ("fig16a-arm.png", "paper-6.1", "adaptive PI admittance (71)", "$F_r$ (setpoint)"),
        (
            "fig17a-arm.png",
            "paper-6.2",
            "MRAC adaptive compliance (67)-(70)",
            "$F_m$ (target (72))",
        ),
    ):
        _figure(
            out,
            fig,
            plot_force,
            runs[f"{study}-arm"],
            title=f"Figure {fig[3:6]} on the 7-DOF arm: {law}",
            target_label=target,
            label="$F$, 7-DOF arm",
            others=[("$F$, one-axis model", runs[study])],
        )
    _figure(
        out,
        "fig16b-arm.png",
        plot_gains,
        runs["paper-6.1-arm"],
        names=["k_p"],
        title="Figure 16b on the 7-DOF arm: adaptive proportional gain (27)",
        expected={"k_p": [(0.0, float(runs["paper-6.1-arm"].t[-1]), k_p0, "$k_{p0}$")]},
    )
    _figure(
        out,
        "fig17b-arm.png",
        plot_gains,
        runs["paper-6.2-arm"],
        names=["beta", "alpha"],
        title="Figure 17b on the 7-DOF arm: adaptive gains",
        expected={
            "beta": _beta_lines(arm_axis, params, runs["paper-6.2-arm"], ", identified arm servo")
        },
    )
    arm_runs = {name: runs[name] for name in ("paper-6.1-arm", "paper-6.2-arm")}
    _figure(
        out,
        "arm-tracking.png",
        plot_tracking,
        arm_runs,
        title="7-DOF arm: tangent tracking and orientation while pressing the surface",
    )
    for name, r in arm_runs.items():
        _figure(
            out,
            f"{name}-torques.png",
            plot_torques,
            r,
            r.meta["torque_limits"],
            title=f"{name}: joint torques against their limits",
        )
    return _render(out, load("paper-6.2-arm"))


def _render(out: Path, scenario: Scenario) -> str:
    """``arm.png``: the arm at its start on the surface; a message where no GL is present."""
    from ..arm import Arm
    from ..arm.render import RenderUnavailableError, render_arm

    assert scenario.arm is not None
    arm = Arm(scenario.arm, scenario.dt)
    ref, z0 = scenario.reference, scenario.arm.z0
    arm.start(np.array([ref.s0, scenario.surface.x_e, z0]))
    arm.place_surface(scenario.surface.x_e, ref.s0 + ref.s_travel / 2, z0)
    try:
        write_atomic(out / "arm.png", functools.partial(render_arm, arm))
    except RenderUnavailableError as exc:
        return f"arm.png not rendered: {exc} (set MUJOCO_GL=egl or osmesa where available)"
    return "arm.png rendered"


def reproduce(out: str | Path) -> dict[str, Any]:
    """Run Section 6 on the one-axis model and on the arm; write figures, data and claims.

    One-axis: ``fig16a.png``, ``fig16b.png``, ``fig17a.png``, ``fig17b.png``,
    ``adaptive-pid.png``. Arm: ``fig16a-arm.png`` ... ``fig17b-arm.png`` (arm beside
    one-axis), ``arm-tracking.png``, ``paper-6.x-arm-torques.png``, ``arm.png``. Also a
    ``timeseries.csv`` folder per scenario and ``claims.json`` (claims, the open-loop
    identification of both plants, the adaptive-PID model-following errors).
    """
    out = prepare_out(out)
    names = ("paper-6.1", "paper-6.2", "paper-6.1-arm", "paper-6.2-arm")
    scenarios = {name: load(name) for name in names}
    runs = {name: run(s) for name, s in scenarios.items()}
    spid = load("adaptive-pid")
    pid_cases = run_cases(spid)
    for name, r in runs.items():
        write_cases(prepare_out(out / name), [Case(None, scenarios[name], r)], None)
    write_cases(prepare_out(out / spid.name), pid_cases, spid.sweep[0] if spid.sweep else None)
    s61, s62 = scenarios["paper-6.1"], scenarios["paper-6.2"]
    _one_axis_figures(out, runs["paper-6.1"], runs["paper-6.2"], s61, s62)
    pid = [(float(c.value), c.result) for c in pid_cases]
    _figure(
        out,
        "adaptive-pid.png",
        plot_adaptive_pid,
        pid,
        title="Adaptive PID (15)-(18): force error against the reference model (17)",
    )
    axis_fit, _ = identify_open_loop("paper-6.1")
    arm_fit, arm_axis = identify_open_loop("paper-6.1-arm")
    picture = _arm_figures(out, runs, arm_axis, s62)
    k_p0 = s61.controller.k_p0
    params = build_compensator(s62).params
    assert s62.axis is not None
    t_change = _change_time(runs["paper-6.2"])
    claims: list[Claim] = [
        *claims_6_1(runs["paper-6.1"], k_p0, t_change),
        *claims_6_2(runs["paper-6.2"], s62.axis, params, t_change),
        *claims_6_1(runs["paper-6.1-arm"], k_p0, t_change, section="6.1 arm"),
        *claims_6_2(runs["paper-6.2-arm"], arm_axis, params, t_change, section="6.2 arm"),
    ]
    rms = {f"{k:g}": float(np.sqrt(np.mean((r["e"] - r["e_m"]) ** 2))) for k, r in pid}
    identification = {"one-axis": axis_fit, "arm": arm_fit}
    report = {
        "claims": [c.as_dict() for c in claims],
        "identification": identification,
        "adaptive_pid_rms_e_minus_e_m": rms,
        "picture": picture,
    }
    write_json(out / "claims.json", report)
    return {
        "claims": claims,
        "adaptive_pid_rms": rms,
        "identification": identification,
        "picture": picture,
    }
