"""Benchmark: the compiled campaign engine against a bare numpy loop and the scalar loop,
campaigns of 10,000 and 100,000 runs of 5 s end to end (1,000,000 with --million), the
same 100,000 over two axes (stiffness and alpha), and with --arm the arm's campaign
``arm-stability`` (1,000 runs of the 7-DOF arm's closed loop) beside one arm run and its
MuJoCo model stepped bare.

Run ``python benchmarks/bench_engine.py [--million] [--arm]``. Everything is measured side by
side in one run (best of a few repeats), so the ratios are what to read on a noisy
machine. The loops measured in this process run on one core (as a campaign's worker
does, :mod:`compliant.campaign.cores`); the campaigns use every core. Prints Markdown
tables (docs/performance.md keeps one such run).
"""

from __future__ import annotations

import os

# This process measures loops on one core: its BLAS on one thread, as a campaign worker's
# (compliant.campaign.cores), set before numpy starts it.
os.environ.update({"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"})

import argparse
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from compliant.campaign.cores import cores, pin
from compliant.campaign.runner import loops_of
from compliant.scenarios import load, run, with_arrays, with_values
from compliant.sim.compiled import run_loops

LOOPS, DURATION = 4096, 5.0


def best(function, repeat: int = 3) -> float:
    """Best wall time of ``function()`` (s)."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return min(times)


def bare_numpy_pi(n: int, samples: int) -> float:
    """A PI on the servo in contact with one spring per loop, exact 2x2 map, numpy arrays:
    the least a numpy loop over runs can do per sample (s per loop-sample)."""
    scenario = load("paper-6.1")
    axis = scenario.axis
    k_e = np.geomspace(10.0, 150.0, n)
    table = _servo_map(axis, k_e, scenario.dt)
    k_p, k_i, h, F_r = 0.004, 0.1, scenario.dt / 2, 10.0

    def loop() -> None:
        x, v, e_prev, integral = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)
        for _ in range(samples):
            e = F_r - k_e * x
            integral += h * (e + e_prev)
            e_prev = e
            u = axis.K_m * (0.2 + k_p * e + k_i * integral) / axis.J_m
            x, v = (
                table[0] * x + table[1] * v + table[4] * u,
                table[2] * x + table[3] * v + table[5] * u,
            )

    return best(loop) / (n * samples)


def _servo_map(axis, k_e, dt):
    from compliant.models.axis import transition

    return np.moveaxis(transition(axis.J_m, axis.B_m, axis.K_m, k_e, 0.0 * k_e, dt), -1, 0)


def engine(name: str, n: int) -> float:
    """The compiled engine on ``n`` loops of a built-in scenario (s per loop-sample)."""
    scenario = with_values(load(name), {"duration": DURATION})
    chunk = with_arrays(scenario, {"environment.k_en": np.geomspace(10.0, 150.0, n)})
    loops = loops_of(chunk, n)
    run_loops(loops)  # compiled once, as a campaign's first chunk would be
    return best(lambda: run_loops(loops_of(chunk, n))) / (n * scenario.samples)


def scalar(name: str) -> float:
    """The scalar loop, ``compliant run`` without its files (s per sample)."""
    scenario = with_values(load(name), {"duration": DURATION})
    return best(lambda: run(scenario)) / scenario.samples


CAMPAIGN = """
name = "bench-{runs}"
duration = 5.0
chunk_size = {chunk}
[axes."environment.k_en"]
log = [1.0, 150.0, {stiffnesses}]
{second}
[[controllers]]
name = "adaptive PI"
scenario = "paper-6.1"
set = ["environment.changes=[]"]
"""

#: The two-axis campaign's second axis: (72)'s alpha, 100 values.
ALPHA = '[axes."controller.alpha"]\nlog = [1.0e-5, 1.0e-3, 100]'


def campaign(runs: int, chunk: int, two_axes: bool = False) -> tuple[float, float]:
    """``compliant campaign ... --workers 2`` of ``runs`` runs of 5 s (over stiffness, or
    over stiffness and ``alpha``): wall time (s) and the largest resident memory of a
    worker or the command (MB)."""
    stiffnesses = runs // 100 if two_axes else runs
    text = CAMPAIGN.format(
        runs=runs, chunk=chunk, stiffnesses=stiffnesses, second=ALPHA if two_axes else ""
    )
    return _campaign_command(text)


def _campaign_command(spec_text: str) -> tuple[float, float]:
    """Time ``compliant campaign SPEC --workers 2`` end to end (s, largest process MB):
    ``spec_text`` a campaign file's text or a built-in campaign's name."""
    with tempfile.TemporaryDirectory() as tmp:
        spec = spec_text
        if "\n" in spec_text:
            spec = str(Path(tmp) / "bench.toml")
            Path(spec).write_text(spec_text)
        command = [sys.executable, "-m", "compliant.cli", "campaign", spec]
        command += ["--out", str(Path(tmp) / "out"), "--workers", "2"]
        start = time.perf_counter()
        subprocess.run(command, check=True, capture_output=True)
        wall = time.perf_counter() - start
    peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    return wall, peak


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--million", action="store_true", help="also 1,000,000 runs")
    parser.add_argument(
        "--arm", action="store_true", help="also arm-stability (1,000 arm runs, ~10 min)"
    )
    args = parser.parse_args()
    samples = load("paper-6.1").samples
    every = cores()
    if every:
        pin(every[0])  # before the compiled engine starts its threads
    rows = [
        ("bare numpy PI loop (fixed spring, exact map), one core", bare_numpy_pi(LOOPS, samples)),
        ("compiled engine, adaptive PI (paper-6.1), one core", engine("paper-6.1", LOOPS)),
        ("compiled engine, MRAC (paper-6.2), one core", engine("paper-6.2", LOOPS)),
        (
            "compiled engine, uniform (estimator, noisy late sensor), one core",
            engine("uniform", LOOPS),
        ),
        (
            "compiled engine, supervised (fault-stiffness-jump), one core",
            engine("fault-stiffness-jump", LOOPS),
        ),
        ("scalar loop (compliant run), adaptive PI, per sample", scalar("paper-6.1")),
        ("scalar loop, uniform, per sample", scalar("uniform")),
        (
            "scalar loop, supervised (fault-stiffness-jump), per sample",
            scalar("fault-stiffness-jump"),
        ),
    ]
    reference = rows[0][1]
    if every:
        pin(*every)  # the campaigns' processes, started from here, may use every core
    print(f"\n| per loop-sample, {LOOPS} loops x {samples} samples | ns | ratio to bare |")
    print("|---|---|---|")
    for label, cost in rows:
        print(f"| {label} | {cost * 1e9:.1f} | {cost / reference:.2f} |")
    sizes = [(10_000, 5_000), (100_000, 10_000)] + ([(1_000_000, 50_000)] if args.million else [])
    print(
        "\n| campaign, runs of 5 s, --workers 2 | wall s | ns per loop-sample "
        "| loop-samples/s | ratio to bare |"
    )
    print("|---|---|---|---|---|")
    for runs, chunk, two_axes in [(r, c, False) for r, c in sizes] + [(100_000, 10_000, True)]:
        wall, peak = campaign(runs, chunk, two_axes)
        per = wall / (runs * samples)
        axes = "stiffness x alpha" if two_axes else "stiffness"
        print(
            f"| {runs:,} runs over {axes} (chunks of {chunk:,}; largest process {peak:.0f} MB)"
            f" | {wall:.1f} | {per * 1e9:.1f} | {1 / per:.2e} | {per / reference:.2f} |"
        )
    if args.arm:
        arm_campaign()


def arm_campaign() -> None:
    """The built-in ``arm-stability`` (1,000 runs of paper-6.2-arm, 5 s each) end to end,
    beside one run of it and its model stepped bare (``mj_step``), in this process."""
    from bench_compliant import bare_mj_step

    arm = load("paper-6.2-arm")
    one = best(lambda: run(arm))
    bare, steps = bare_mj_step(arm)
    wall, peak = _campaign_command("arm-stability")
    print("\n| paper-6.2-arm, 5 s simulated | s wall | ratio to bare mj_step |\n|---|---|---|")
    print(f"| bare mj_step of its model, {steps:,} steps, one core | {bare:.3f} | 1.00 |")
    print(f"| one run (compliant run), one core | {one:.3f} | {one / bare:.1f} |")
    print(
        f"| arm-stability: 1,000 runs, --workers 2 (largest process {peak:.0f} MB), "
        f"per run | {wall / 1000:.3f} | {wall / 1000 / bare:.1f} |"
    )
    print(f"\narm-stability, 1,000 runs end to end: {wall:.0f} s ({wall / 60:.1f} min)")


if __name__ == "__main__":
    main()
