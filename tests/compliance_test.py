"""Fixed compliance compensators against scipy's simulation of their transfer functions."""

import numpy as np
import pytest
import scipy.signal

from compliant.control import (
    Impedance,
    ImpedanceParams,
    Lag,
    LagFeedforward,
    LagFeedforwardParams,
    LagParams,
    damping_control,
)

DT = 1e-3


def force_signal(n=4000, seed=1):
    """A smooth random force starting from rest (F(0) = 0), as a surface contact makes."""
    t = np.arange(n) * DT
    rng = np.random.default_rng(seed)
    F = 10 * (1 - np.exp(-t / 0.1)) + sum(
        a * np.sin(w * t + p) for a, w, p in rng.uniform([0, 1, 0], [2, 40, 6], (5, 3))
    )
    return F - F[0]


def run(compensator, F):
    return np.array([compensator.step(f) for f in F])


def tustin_response(num, den, F):
    b, a, _ = scipy.signal.cont2discrete((num, den), DT, method="bilinear")
    return scipy.signal.lfilter(np.ravel(b), a, F)


def test_lag_feedforward_equals_scipy_bilinear_of_its_transfer_function():
    alpha, beta, k_d, k_s = 0.002, 0.01, 0.05, 1.0
    F = force_signal()
    ours = run(LagFeedforward(LagFeedforwardParams(DT, k_d, k_s, alpha, beta)), F)
    np.testing.assert_allclose(
        ours, tustin_response([alpha, beta], [k_d, k_s], F), rtol=0, atol=1e-13
    )


def test_lag_feedforward_tracks_the_continuous_system():
    alpha, beta, k_d, k_s = 0.002, -0.02, 0.05, 1.0
    F = force_signal()
    t = np.arange(len(F)) * DT
    _, y, _ = scipy.signal.lsim(([alpha, beta], [k_d, k_s]), F, t)
    ours = run(LagFeedforward(LagFeedforwardParams(DT, k_d, k_s, alpha, beta)), F)
    assert np.max(np.abs(ours - y)) < 1e-3 * np.max(np.abs(y))


def test_from_feedforward_form_35():
    p = LagFeedforwardParams.from_feedforward(DT, k_d=0.05, k_s=1.0, k_f=0.04, k=0.006)
    assert (p.alpha, p.beta) == pytest.approx((0.002, 0.046))


def test_lag_is_the_lag_plus_feedforward_with_alpha_0_beta_1():
    F = force_signal()
    lag = run(Lag(LagParams(DT, 0.05, 2.0)), F)
    lff = run(LagFeedforward(LagFeedforwardParams(DT, 0.05, 2.0, 0.0, 1.0)), F)
    np.testing.assert_allclose(lag, lff, rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(lag, tustin_response([1.0], [0.05, 2.0], F), atol=1e-13)


def test_pure_spring_and_damping_control():
    F = force_signal()
    np.testing.assert_allclose(run(Lag(LagParams(DT, 0.0, 4.0)), F), F / 4.0, rtol=1e-15)
    integral = np.concatenate([[0.0], np.cumsum((F[1:] + F[:-1]) / 2 * DT)]) / 0.5
    np.testing.assert_allclose(
        run(damping_control(DT, k_d=0.5), F), integral, rtol=1e-12, atol=1e-14
    )


def test_lag_seeds_at_its_static_value_when_started_in_contact():
    lag = Lag(LagParams(DT, 0.05, 2.0))
    assert [lag.step(10.0) for _ in range(3)] == pytest.approx([5.0] * 3)


def test_impedance_equals_scipy_bilinear():
    m, d, k = 0.01, 0.5, 20.0
    F = force_signal()
    ours = run(Impedance(ImpedanceParams(DT, m, d, k)), F)
    np.testing.assert_allclose(ours, tustin_response([1.0], [m, d, k], F), rtol=1e-9, atol=1e-12)


def test_impedance_seeds_at_its_static_value():
    imp = Impedance(ImpedanceParams(DT, 0.01, 0.5, 20.0))
    assert [imp.step(10.0) for _ in range(4)] == pytest.approx([0.5] * 4)
