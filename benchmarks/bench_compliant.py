"""Benchmark: one compensator step, one paper-6.2 run against scipy's dlsim, and the
real-time factor of paper-6.2-arm (MuJoCo, one core). The campaign engine has its own,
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
from compliant.scenarios import build_compensator, load, run, signals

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
    simulated = arm.duration
    print(
        f"\npaper-6.2-arm ({simulated:g} s simulated, MuJoCo at {arm.arm.physics_dt * 1e3:g} ms): "
        f"{t_arm:.3f} s wall, real-time factor {simulated / t_arm:.1f}"
    )


if __name__ == "__main__":
    main()
