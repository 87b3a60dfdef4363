"""From a :class:`Scenario` to components, reference signals and recorded runs."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import Any

import numpy as np

from .._memory import require_memory
from ..control.adaptive_compliance import TargetModel
from ..control.base import Compensator
from ..control.registry import COMPENSATORS
from ..control.shaping import CollisionAvoidance
from ..control.stage import ControlStage
from ..models import (
    FaultInjector,
    ForceSensor,
    FreeSpace,
    ProfileProbe,
    ProximitySensor,
    ServoAxis,
    ServoAxisParams,
    Surface,
    VirtualSurface,
    WorldModelProbe,
)
from ..sim import Result, SimulationDivergedError, simulate
from ..sim.schedule import approach_at, setpoint_at, tangent_at
from .schema import Scenario, ScenarioError, load, with_values
from .source import builtin_names

__all__ = [
    "Case",
    "analysis_subject",
    "build_compensator",
    "run",
    "run_cases",
    "signals",
    "simulated_builtins",
    "summarize",
]


@dataclass(frozen=True)
class Case:
    """One run of a scenario: the swept value (``None`` without a sweep), the scenario as
    run and its result."""

    value: Any
    scenario: Scenario
    result: Result


def build_compensator(scenario: Scenario) -> Compensator:
    """The scenario's compensator, at the scenario's control period."""
    return COMPENSATORS[scenario.controller_type].compensator(scenario.controller)


def analysis_subject(scenario: Scenario) -> tuple[Any, ServoAxisParams, float]:
    """``(params, axis, k_e)``: the compensator's parameters, the one-axis servo and the
    surface's stiffness at the start, for the constant-gain analysis of the scenario."""
    if scenario.axis is None:
        raise ScenarioError(
            f"{scenario.name}: analyze needs a one-axis scenario (an [axis]); for the "
            "arm, identify its normal axis from a step first (compliant identify)"
        )
    if scenario.proximity is not None:
        raise ScenarioError(
            f"{scenario.name}: a proximity scenario has no contact surface to analyse"
        )
    k_e = float(Surface(scenario.surface).stiffness(0.0, scenario.reference.s0))
    return scenario.controller, scenario.axis, k_e


def signals(scenario: Scenario) -> dict[str, np.ndarray]:
    """Sample times ``t``, normal reference ``x_r``, tangent position ``s`` and ``F_r``."""
    t = np.arange(scenario.samples) * scenario.dt
    ref = scenario.reference
    out = {
        "t": t,
        "x_r": approach_at(
            t, scenario.surface.x_e if ref.x0 is None else ref.x0, ref.x_r, ref.approach_speed
        ),
        "s": tangent_at(t, ref.s0, ref.s_travel, ref.s_duration),
    }
    if scenario.setpoint is not None:
        sp = scenario.setpoint
        out["F_r"] = setpoint_at(t, sp.F_r, sp.rise_time)
    return out


def _probe(scenario: Scenario) -> Any:
    """The virtual-force source of a proximity scenario (Section 3)."""
    prox = scenario.proximity
    assert prox is not None
    if prox.mode == "follow":
        return ProfileProbe(prox.profile, ProximitySensor(prox.sensor), prox.distance_target)
    return WorldModelProbe(VirtualSurface(prox.object), prox.F_T)


#: What one recorded sample costs while a run is recorded and written (bytes, generous).
BYTES_PER_SAMPLE = {"axis": 2048, "arm": 4096}


def simulated_builtins() -> list[str]:
    """The built-in scenarios that run in simulation (not the robot scenarios)."""
    return [name for name in builtin_names() if load(name).robot is None]


def run(scenario: Scenario, progress: Callable[[float], None] | None = None) -> Result:
    """Simulate the scenario once (ignoring any sweep), on the axis or on the arm;
    ``progress`` is told the simulated time (s) every few thousand samples."""
    if scenario.robot is not None:
        raise ScenarioError(
            f"{scenario.name} is a robot scenario: run it with compliant robot (on the arm "
            f"model: compliant run {scenario.name}; on a simulator: compliant robot-sim)"
        )
    plant = "axis" if scenario.arm is None else "arm"
    require_memory(
        scenario.samples * BYTES_PER_SAMPLE[plant],
        f"{scenario.name}: {scenario.samples:,} samples (duration / dt)",
    )
    compensator = build_compensator(scenario)
    sensor = ForceSensor(scenario.sensor, scenario.dt)
    sig = signals(scenario)
    F_target = None
    if scenario.target is not None and compensator.mode == "compliance":
        tg = scenario.target
        model = TargetModel(tg.tau_m, tg.k_m, tg.k_d, tg.k_s, scenario.dt)
        F_target = model.response(sig["x_r"] - scenario.surface.x_e)
    meta: dict[str, Any] = {
        "scenario": scenario.name,
        "controller_type": scenario.controller_type,
        "units": scenario.units,
    }
    probe = None
    if scenario.proximity is not None:
        probe = _probe(scenario)
        meta["proximity"] = scenario.proximity.mode
        if scenario.proximity.mode == "follow":
            sig["F_r"] = np.full_like(sig["t"], probe.F_r)
        else:
            compensator = CollisionAvoidance(compensator, scenario.proximity.F_T)
            sig["F_r"] = np.full_like(sig["t"], scenario.proximity.F_T)
    stage = ControlStage(compensator, scenario.supervisor)
    faults = FaultInjector(scenario.faults, scenario.dt) if scenario.faults.active else None
    if scenario.arm is not None:
        if faults is not None:
            raise ValueError(f"{scenario.name}: [faults] run on the one-axis model only")
        from ..arm import Arm
        from ..arm.loop import simulate_arm

        return simulate_arm(
            stage,
            Arm(scenario.arm, scenario.dt),
            Surface(scenario.surface),
            sensor,
            y_r=sig["x_r"],
            s_r=sig["s"],
            F_r=sig.get("F_r"),
            F_target=F_target,
            y0=scenario.reference.x0,
            probe=probe,
            meta=meta,
            progress=progress,
        )
    assert scenario.axis is not None
    surface = FreeSpace() if probe is not None else Surface(scenario.surface)
    return simulate(
        stage,
        ServoAxis(scenario.axis, surface, scenario.dt),
        sensor,
        x_r=sig["x_r"],
        F_r=sig.get("F_r"),
        F_target=F_target,
        s=sig["s"],
        x0=scenario.reference.x0,
        probe=probe,
        faults=faults,
        meta=meta,
        progress=progress,
    )


def run_cases(
    scenario: Scenario, progress: Callable[[int, float], None] | None = None
) -> list[Case]:
    """One :class:`Case` per value of the scenario's sweep, or a single case without one.

    Every case is validated before the first one runs; a case that diverges keeps what
    it recorded up to then. ``progress`` is told the case's index and its simulated time
    (s) every few thousand samples."""
    return [
        Case(value, case, _recorded(case, None if progress is None else partial(progress, i)))
        for i, (value, case) in enumerate(case_scenarios(scenario))
    ]


def case_scenarios(scenario: Scenario) -> list[tuple[Any, Scenario]]:
    """``(value, scenario)`` for each value of the scenario's sweep, or ``(None,
    scenario)`` without one."""
    if scenario.sweep is None:
        return [(None, scenario)]
    key, values = scenario.sweep
    return [(value, with_values(scenario, {key: value})) for value in values]


def _recorded(scenario: Scenario, progress: Callable[[float], None] | None) -> Result:
    """The run of ``scenario``, or what it recorded before it diverged (its ``meta`` says
    ``diverged``, its verdict unstable)."""
    try:
        return run(scenario, progress)
    except SimulationDivergedError as exc:
        if exc.result is None:
            raise
        return exc.result


def summarize(scenario: Scenario, cases: list[Case]) -> dict[str, Any]:
    """``summary.json`` of ``compliant run``: the run's, or one per case of a sweep."""
    if scenario.sweep is None:
        return cases[0].result.summary()
    key = scenario.sweep[0]
    return {
        "scenario": scenario.name,
        "sweep": key,
        "cases": [{key: c.value, **c.result.summary()} for c in cases],
    }
