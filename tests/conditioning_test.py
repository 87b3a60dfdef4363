"""Runs whose numbers do not depend on the machine: conditioning and chatter.

A loop that limit-cycles on a discontinuity (a limiter working its acceleration limit
back and forth, an integrator switched on and off each sample) carries the last digit
of a machine's rounding into its force within milliseconds: the same scenario gave
another trace on every CPU. These tests hold every built-in to being well-conditioned
and its command to working no limit back and forth.
"""

import math

import numpy as np
import pytest
from click.testing import CliRunner

from compliant.cli import cli
from compliant.control.supervisor import limit_command
from compliant.scenarios import load, run, simulated_builtins
from compliant.scenarios.conditioning import conditioning, perturbed
from compliant.sim.metrics import chatter

ONE_AXIS = [name for name in simulated_builtins() if load(name).arm is None]


@pytest.mark.parametrize("name", ONE_AXIS)
def test_a_one_axis_builtin_moves_by_no_more_than_1e_6_under_a_1e_12_change(name):
    """The issue's bound: a 1e-12 relative change of the stiffness (and setpoint) moves
    the force by at most 1e-6 lbf (fault-dropout moved by 0.64 lbf under the limiter that
    hunted its target, 5.5e10 times the change)."""
    checked = conditioning(load(name))
    assert checked["max_dF"] <= 1e-6 and checked["well_conditioned"], checked


def test_the_perturbation_reaches_every_stiffness_and_the_setpoint():
    scenario = load("fault-stiffness-jump")
    moved = perturbed(scenario, 1e-6)
    assert moved.surface.k_en == pytest.approx(scenario.surface.k_en * (1 + 1e-6), rel=1e-15)
    for (_, k), (_, k0) in zip(moved.surface.changes, scenario.surface.changes, strict=True):
        assert k == pytest.approx(k0 * (1 + 1e-6), rel=1e-15)
    assert moved.setpoint.F_r == pytest.approx(scenario.setpoint.F_r * (1 + 1e-6), rel=1e-15)


def test_a_loop_that_lives_on_its_limits_is_found_ill_conditioned(tmp_path):
    """fault-dropout with 100 times its integral gain: one sample's integration moves the
    law's command by more than 30 times the rate limit's travel, beyond what the graded
    anti-windup keeps from hunting (``supervisor.windup_lag``), and the loop cycles on
    its limits: its force depends on rounding (3.5e10 times the change). The check says
    so, and the run exits 1."""
    out = tmp_path / "r"
    args = ["run", "fault-dropout", "--out", str(out), "--no-plot", "--check-conditioning"]
    result = CliRunner().invoke(cli, [*args, "--set", "controller.k_i=10.0"])
    assert result.exit_code == 1, result.output
    assert "ILL-CONDITIONED" in result.output
    result = CliRunner().invoke(cli, args)
    assert result.exit_code == 0 and "well-conditioned" in result.output, result.output
    assert (out / "summary.json").read_text().count('"well_conditioned": true') == 1


@pytest.mark.parametrize("name", simulated_builtins())
def test_no_builtin_works_its_acceleration_limit_back_and_forth(name):
    """In every 100 ms window at most 5 % of the samples have the command's acceleration
    at its limit and of the other sign than the sample before (fault-dropout: 20 % with
    the limiter that hunted, here 4 %)."""
    summary = run(load(name)).summary()
    assert summary.get("chatter", 0.0) <= 0.05


def test_chatter_counts_bang_bang_and_not_a_time_optimal_move():
    dt, a = 1e-3, 200.0
    bang = np.cumsum(np.cumsum(a * dt * dt * (-1.0) ** np.arange(1000)))
    assert chatter(bang, dt, a) > 0.95
    x = v = 0.0
    move = []
    for _ in range(1000):  # a rest-to-rest move to 0.05: full on, full off, once
        x, v = limit_command(0.05, x, v, dt, math.inf, 2.0, a, 0.0)
        move.append(x)
    assert chatter(np.array(move), dt, a) <= 0.02
    assert chatter(bang, dt, math.inf) == 0.0


@pytest.mark.parametrize(("distance", "v_max"), [(0.05, 2.0), (0.5, 2.0), (0.001, 0.5)])
def test_a_step_is_met_in_the_minimum_time_without_overshoot(distance, v_max):
    """Rest to rest over ``distance`` with |v| <= v_max, |a| <= a_max: the minimum time is
    ``d/v + v/a`` (a cruise at v_max) or ``2 sqrt(d/a)`` (none); the limiter lands on the
    target within a few samples of it and never passes it."""
    dt, a = 1e-3, 200.0
    t_min = distance / v_max + v_max / a if distance > v_max**2 / a else 2 * math.sqrt(distance / a)
    x = v = 0.0
    path = []
    for _ in range(round(2 * t_min / dt) + 50):
        x, v = limit_command(distance, x, v, dt, math.inf, v_max, a, 0.0)
        path.append(x)
    path = np.array(path)
    assert path.max() <= distance
    landed = np.flatnonzero(path == distance)
    assert landed.size and landed[0] * dt <= t_min + 4 * dt
    assert np.all(path[landed[0] :] == distance)


def test_a_ramp_is_followed_at_its_own_rate_after_the_catch_up():
    """A target that ramps at 1 in/s from a standstill: the limiter catches up within the
    limits and then follows it exactly (no lag, no hunting), so a moving target is not
    treated as a still one."""
    dt, a, v_max = 1e-3, 200.0, 2.0
    x = v = 0.0
    path, targets = [], 0.001 * np.arange(400)
    for k, target in enumerate(targets.tolist()):
        x, v = limit_command(target, x, v, dt, math.inf, v_max, a, 1.0 if k else 0.0)
        path.append(x)
    path = np.array(path)
    assert np.all(path[100:] == targets[100:])
    assert np.max(np.abs(np.diff(path, 2))) <= a * dt * dt * (1 + 1e-9)
    assert np.all(path <= targets)  # it catches up from behind, never past


@pytest.mark.parametrize(
    "overrides",
    [
        ["controller.k_i=1.0"],  # an integral whose own rate is 2.5 times the rate limit
        ["supervisor.rate_max=0.2"],
        ["supervisor.accel_max=50.0"],
        ["environment.changes=[[2.5, 400.0]]"],  # 100 -> 400 lb/in, not force-continuous
    ],
)
def test_the_supervised_loop_lands_on_its_limits_without_hunting(overrides):
    """fault-dropout with limits that act for long stretches: the command chases the law
    and lands without working its acceleration back and forth, and the integration is
    shared out gradually, not switched each sample (with the share graded over one
    sample's travel, k_i = 1.0 chattered on 80 % of a window's samples and its force
    moved 1.8 lbf under a 1e-12 change)."""
    scenario = load("fault-dropout", overrides)
    result = run(scenario)
    assert result.summary()["chatter"] <= 0.07
    assert conditioning(scenario, base=result)["well_conditioned"]
