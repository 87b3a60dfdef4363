"""Identification from the open-loop step of Section 6.1, and the gains designed from it."""

import numpy as np
import pytest

from compliant.analysis import (
    AnalysisError,
    design_adaptive_pi,
    design_beta,
    identify_step,
    k_e_max_continuous,
    linearise,
)
from compliant.control import AdaptivePI, AdaptivePIParams
from compliant.scenarios import load, run

OPEN_LOOP = [
    "controller={type='pi', k_p=0.0, k_i=0.0}",
    "environment.changes=[]",
    "sensor.noise_std=0.1",
    "sensor.seed=11",
    "duration=3.0",
]


@pytest.fixture(scope="module")
def step_response():
    scenario = load("paper-6.1", OPEN_LOOP)
    return scenario, run(scenario)


def test_identification_recovers_a_and_the_forward_gain(step_response):
    scenario, r = step_response
    x_r = scenario.reference.x_r - scenario.reference.x0
    fit = identify_step(r.t, r["F_meas"], x_r)
    axis, k_e = scenario.axis, scenario.surface.k_en
    assert np.std(r["F_meas"] - r["F"]) == pytest.approx(0.1, rel=0.05)  # the noise is there
    assert fit.a == pytest.approx(axis.a, rel=0.02)
    assert fit.forward_gain == pytest.approx(axis.forward_gain(k_e), rel=0.02)
    assert fit.b_prime == pytest.approx(axis.b_prime(k_e), rel=0.02)
    assert fit.rms_residual == pytest.approx(0.1, rel=0.1)  # the fit leaves only the noise
    assert fit.tau_z == pytest.approx(scenario.surface.c_e / k_e, rel=0.05)  # the damper's zero
    known = identify_step(r.t, r["F_meas"], x_r, k_e=k_e)
    assert known.b == pytest.approx(axis.b, rel=0.03)


def test_identification_of_a_plain_spring_finds_no_zero():
    scenario = load("paper-6.1", [*OPEN_LOOP, "environment.c_e=0.0"])
    r = run(scenario)
    fit = identify_step(r.t, r["F_meas"], scenario.reference.x_r - scenario.reference.x0)
    assert fit.a == pytest.approx(scenario.axis.a, rel=0.02)
    assert fit.tau_z < 2e-3


def test_designed_adaptive_pi_is_stable_over_the_declared_range(step_response, run_loop, servo):
    scenario, r = step_response
    fit = identify_step(r.t, r["F_meas"], scenario.reference.x_r - scenario.reference.x0)
    design = design_adaptive_pi(fit, (25.0, 400.0), margin=0.3)
    params = AdaptivePIParams(dt=1e-3, k_p0=design.k_p0, k_i=design.k_i, alpha=design.alpha)
    limit = k_e_max_continuous(servo, linearise(params, servo, 400.0))
    assert limit is None or limit > 400.0
    for k_e in (25.0, 100.0, 400.0):
        run_ = run_loop(AdaptivePI(params), k_en=k_e, duration=8.0, F_r=10.0)
        late = run_.window("F", 6.0, 8.0)
        assert np.max(np.abs(late - 10.0)) < 0.2, k_e


def test_design_beta_gives_the_target_apparent_stiffness(step_response):
    scenario, r = step_response
    fit = identify_step(r.t, r["F_meas"], scenario.reference.x_r - scenario.reference.x0)
    beta = design_beta(fit, k_m=50.0)
    axis, k_e = scenario.axis, scenario.surface.k_en
    assert beta == pytest.approx(1 / 50.0 - axis.b_prime(k_e) / (axis.b * k_e), abs=2e-4)


@pytest.mark.parametrize(
    ("t", "F", "x_r", "message"),
    [
        (np.arange(5.0), np.ones(5), 0.2, "at least 10 samples"),
        (np.arange(20.0), np.full(20, np.nan), 0.2, "finite"),
        (np.arange(20.0), np.ones(20), 0.0, "non-zero"),
        (np.arange(20.0)[::-1], np.ones(20), 0.2, "increase"),
        (np.arange(20.0), -np.ones(20), 0.2, "not that of a stable second-order step"),
    ],
)
def test_bad_identification_input(t, F, x_r, message):
    with pytest.raises(AnalysisError, match=message):
        identify_step(t, F, x_r)
