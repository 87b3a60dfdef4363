"""Benchmark: one compensator step, one paper-6.2 run against scipy's dlsim, and
paper-6.2-arm (MuJoCo, one core) against its model stepped bare, with the rest posture's
null-space task and with min-impact's. The campaign engine has its own,
``bench_engine.py``.

Run ``python benchmarks/bench_compliant.py``. Everything is measured side by side in one
process, best of several repeats, so the ratios are what to read on a noisy machine.
Prints a Markdown table (docs/performance.md keeps one such run).
"""

from __future__ import annotations

import platform
import tempfile
import timeit
from pathlib import Path

import numpy as np
import scipy.signal

from compliant.control import ControlStage
from compliant.control.registry import COMPENSATORS
from compliant.report.figures import plot_run
from compliant.scenarios import build_compensator, load, run, signals, with_values

STEPPED = ("adaptive-pi", "pid", "lag-feedforward", "stability-beta", "adaptive-pid", "mrac")


def best(stmt, number: int, repeat: int = 7) -> float:
    """Best time of one call of ``stmt`` (seconds)."""
    return min(timeit.repeat(stmt, number=number, repeat=repeat)) / number


def step_costs() -> dict[str, tuple[float, float]]:
    """Per compensator: a bare ``step`` and a step of the control stage around it (s)."""
    out = {}
    args = {"F_r": 10.0, "F": 9.5, "v": 0.01, "x_r": 0.2}
    for name in STEPPED:
        c = COMPENSATORS[name].build(dt=1e-3, **COMPENSATORS[name].example)
        a = [args[n] for n in c.inputs]
        c.step(*a)  # started: the steady-state path
        bare = best(lambda c=c, a=a: c.step(*a), number=20000)
        stage = ControlStage(COMPENSATORS[name].build(dt=1e-3, **COMPENSATORS[name].example))
        stage.step(9.5, F_r=10.0, x_r=0.2, v=0.01)
        staged = best(lambda s=stage: s.step(9.5, F_r=10.0, x_r=0.2, v=0.01), number=20000)
        out[name] = (bare, staged)
    return out


def linear_loop_dlsim(scenario) -> tuple[float, int]:
    """dlsim of the fixed-gain loop (43) of the same length: F/x_r = b k_e (k_d s + k_s)/Delta."""
    p = build_compensator(scenario).params
    axis, k_e = scenario.axis, scenario.surface.k_en
    alpha, beta = 0.0025, 0.0099  # the gains the adaptation reaches on k_e = 100
    b, bp, a = axis.b, axis.b_prime(k_e), axis.a
    num = [b * k_e * p.k_d, b * k_e * p.k_s]
    den = [
        p.k_d,
        p.k_s + a * p.k_d,
        a * p.k_s + bp * p.k_d + alpha * b * k_e,
        bp * p.k_s + beta * b * k_e,
    ]
    system = scipy.signal.cont2discrete(scipy.signal.tf2ss(num, den), scenario.dt, method="zoh")
    u = np.full(scenario.samples, 0.2)
    return best(lambda: scipy.signal.dlsim(system, u), number=3), len(u)


def main() -> None:
    scenario = load("paper-6.2")
    steps = step_costs()
    t_run = best(lambda: run(scenario), number=3)
    t_dlsim, n = linear_loop_dlsim(scenario)
    result = run(scenario)
    with tempfile.TemporaryDirectory() as tmp:
        t_fig = best(lambda: plot_run(result, Path(tmp) / "f.png", title="paper-6.2"), 1, 3)
    assert len(signals(scenario)["t"]) == n
    print(
        f"machine: {platform.processor() or platform.machine()}, Python {platform.python_version()}"
    )
    print("\n| compensator step (started) | µs per step | in a ControlStage, µs |\n|---|---|---|")
    for name, (t, staged) in steps.items():
        print(f"| {name} | {t * 1e6:.2f} | {staged * 1e6:.2f} |")
    print(f"\n| paper-6.2, {n} samples | ms | ratio to dlsim |\n|---|---|---|")
    print(f"| scipy.signal.dlsim, fixed-gain linear loop (43) | {t_dlsim * 1e3:.1f} | 1.00 |")
    label = "compliant run: nonlinear plant + MRAC, recorded"
    print(f"| {label} | {t_run * 1e3:.1f} | {t_run / t_dlsim:.2f} |")
    print(f"| its figure (plot_run, PNG) | {t_fig * 1e3:.1f} | {t_fig / t_dlsim:.2f} |")
    print(f"\nper control period in the run: {t_run / n * 1e6:.2f} µs")
    arm = load("paper-6.2-arm")
    t_arm = best(lambda: run(arm), number=1, repeat=3)
    light = with_values(arm, {"arm.null_space": "min-impact"})
    t_light = best(lambda: run(light), number=1, repeat=3)
    t_bare, steps = bare_mj_step(arm)
    simulated = arm.duration
    print(
        f"\n| paper-6.2-arm, {simulated:g} s simulated, MuJoCo at "
        f"{arm.arm.physics_dt * 1e3:g} ms | s wall | real-time factor | ratio to bare mj_step |"
        "\n|---|---|---|---|"
    )
    print(
        f"| bare mj_step of its model, {steps} steps | {t_bare:.3f} | "
        f"{simulated / t_bare:.1f} | 1.00 |"
    )
    for label, t in (("compliant run (posture)", t_arm), ("null_space = min-impact", t_light)):
        print(f"| {label} | {t:.3f} | {simulated / t:.1f} | {t / t_bare:.1f} |")


def bare_mj_step(scenario) -> tuple[float, int]:
    """The arm's anchor: its MuJoCo model stepped bare from Python, as many physics steps as
    the run takes, from the run's start (s, steps)."""
    import mujoco

    from compliant.arm import Arm

    arm = Arm(scenario.arm, scenario.dt)
    arm.start(np.array([scenario.reference.s0, scenario.surface.x_e, scenario.arm.z0]))
    m, d = arm.model, arm.data
    steps = round(scenario.duration / scenario.arm.physics_dt)

    def stepped() -> None:
        for _ in range(steps):
            mujoco.mj_step(m, d)

    return best(stepped, number=1, repeat=3), steps


if __name__ == "__main__":
    main()
