"""Adaptive compliance: stability-based beta (53) and MRAC alpha/beta (62)-(70)."""

import numpy as np
import pytest

from compliant.control import (
    LagFeedforward,
    LagFeedforwardParams,
    MRACompliance,
    MRACParams,
    StabilityBeta,
    StabilityBetaParams,
)
from compliant.control.adaptive_compliance import TargetModel
from compliant.control.registry import COMPENSATORS

DT = 1e-3
MRAC = {"dt": DT, **COMPENSATORS["mrac"].example}  # Section 6.2


def test_target_model_matches_the_continuous_step_response_of_63():
    tau_m, k_m, k_d, k_s, x_r = 0.2, 50.0, 0.05, 1.0, 0.2
    F_m = TargetModel(tau_m, k_m, k_d, k_s, DT).response(np.full(3001, x_r))
    t = np.arange(3001) * DT
    exact = k_m * x_r * (k_s + (k_d / tau_m - k_s) * np.exp(-t / tau_m))
    assert F_m[0] == pytest.approx(2.5)  # F_m(0+) = k_m k_d y_r / tau_m (docs/equations.md §6)
    assert np.max(np.abs(F_m - exact)) < 1e-4 * k_m * x_r


def smooth_force(n=3000, dt=DT):
    """A force with a smooth start (F(0) = F'(0) = 0), so every rate estimate agrees there."""
    t = np.arange(n) * dt
    return 12 * (1 - np.exp(-((t / 0.1) ** 2))) + 1.5 * np.sin(7 * t) * (
        1 - np.exp(-((t / 0.05) ** 2))
    )


def test_mrac_without_adaptation_is_the_lag_plus_feedforward_compensator():
    p = MRACParams(**{**MRAC, "gamma1": 0.0, "lambda1": 0.0, "sigma1": 0.0, "sigma2": 0.0})
    mrac = MRACompliance(p)
    lff = LagFeedforward(LagFeedforwardParams(DT, p.k_d, p.k_s, p.alpha0, p.beta0))
    F = smooth_force()
    np.testing.assert_array_equal([mrac.step(f, 0.2) for f in F], [lff.step(f) for f in F])


def test_by_parts_alpha_equals_the_integral_form_while_F_is_continuous():
    """(69) is exact; the integral form lags by its rate filter and converges as 1/omega_f."""
    dt = 1e-4
    F = smooth_force(15000, dt)
    params = {**MRAC, "dt": dt}

    def int_eFdot(**options):
        c = MRACompliance(MRACParams(**params, **options))
        out = []
        for f in F:
            c.step(f, 0.2)
            out.append(c.state.int_eFdot)
        return np.array(out), c.state.alpha

    exact, alpha = int_eFdot()
    scale = np.max(np.abs(exact))
    assert scale > 10.0  # the integral is not trivially small
    errors = []
    for omega_f in (1000.0, 4000.0):
        approx, alpha_integral = int_eFdot(alpha_form="integral", omega_f=omega_f)
        errors.append(np.max(np.abs(approx - exact)))
    assert errors[1] < 0.015 * scale
    assert errors[0] / errors[1] == pytest.approx(4.0, rel=0.2)
    assert alpha_integral == pytest.approx(alpha, rel=5e-3)


def test_mrac_adaptation_signs_raise_beta_when_force_exceeds_target():
    c = MRACompliance(MRACParams(**MRAC))
    for _ in range(100):
        c.step(20.0, 0.2)  # F well above F_m
    assert c.state.beta > MRAC["beta0"] * 10


def test_stability_beta_law_and_bound_54():
    p = StabilityBetaParams(
        DT, k_d=0.05, k_s=1.0, alpha=0.002, beta0=0.0099, gamma=0.012, tau=5.0, F_m=10.0
    )
    F = np.linspace(0.0, 60.0, 600001)
    beta = p.beta0 + p.gamma * (1 - np.exp((p.F_m - F) / p.tau))
    c = StabilityBeta(p)
    for f in (0.0, 5.0, 10.0, 25.0):
        c.step(f)
        assert c.state.beta == pytest.approx(p.beta0 + p.gamma * (1 - np.exp((p.F_m - f) / p.tau)))
    slope = np.gradient(beta, F)
    total = beta + F * slope
    assert np.max(total) == pytest.approx(p.beta_m(), rel=1e-6)
    assert F[np.argmax(total)] == pytest.approx(2 * p.tau, abs=1e-3)  # maximum at F = 2 tau


@pytest.mark.parametrize(
    ("k_en", "adaptive", "fixed_force"),
    [(25.0, 5.8, 4.0), (100.0, 10.0, 10.0), (400.0, 12.1, 16.0)],
)
def test_stability_beta_static_force_spec_3_3(run_loop, servo, k_en, adaptive, fixed_force):
    beta0 = 1 / 50.0 - servo.b_prime(100.0) / (servo.b * 100.0)  # (47) for k_e = 100
    args = dict(dt=DT, k_d=0.05, k_s=1.0, alpha=0.002, beta0=beta0)
    adaptive_run = run_loop(
        StabilityBeta(StabilityBetaParams(**args, gamma=0.012, tau=5.0, F_m=10.0)),
        k_en=k_en,
        duration=4.0,
        x_r=0.2,
        F_target=10.0,
    )
    fixed = {k: v for k, v in args.items() if k != "beta0"}
    fixed_run = run_loop(
        LagFeedforward(LagFeedforwardParams(**fixed, beta=beta0)),
        k_en=k_en,
        duration=4.0,
        x_r=0.2,
        F_target=10.0,
    )
    assert adaptive_run.at("F", 4.0) == pytest.approx(adaptive, abs=0.1)
    assert fixed_run.at("F", 4.0) == pytest.approx(fixed_force, abs=0.1)
