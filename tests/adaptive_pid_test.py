"""Adaptive PID (15)-(19) and its velocity form with sigma-modification (20)."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from compliant.control import (
    AdaptivePID,
    AdaptivePIDParams,
    AdaptivePIDVelocity,
    AdaptivePIDVelocityParams,
    lyapunov_weights,
)
from compliant.control.adaptive_pid import leaky_integral
from compliant.control.registry import COMPENSATORS

DT = 1e-3
GAINS = {**COMPENSATORS["adaptive-pid"].example, "g0": 0.01}


@given(
    zeta=st.floats(0.1, 5.0),
    omega=st.floats(0.5, 200.0),
    q1=st.floats(0.01, 100.0),
    q2=st.floats(0.01, 100.0),
)
def test_lyapunov_weights_match_the_closed_form_of_81(zeta, omega, q1, q2):
    # P A_m + A_m^T P = -Q by hand: p2 = q1/(2 w^2), p3 = (q2 + 2 p2)/(4 zeta w)
    p2 = q1 / (2 * omega**2)
    p3 = (q2 + 2 * p2) / (4 * zeta * omega)
    assert lyapunov_weights(zeta, omega, (q1, q2)) == pytest.approx((p2, p3), rel=1e-9)


def force_signal(n=2000, seed=3):
    rng = np.random.default_rng(seed)
    t = np.arange(n) * DT
    return 8 * (1 - np.exp(-t / 0.05)) + sum(
        a * np.sin(w * t + p) for a, w, p in rng.uniform([0, 1, 0], [1, 50, 6], (4, 3))
    )


def test_plain_form_satisfies_decomposition_19_sample_by_sample():
    p = AdaptivePIDParams(dt=DT, error="plain", **GAINS)
    c = AdaptivePID(p)
    F_r, F = 10.0, force_signal()
    x_f, e, e_f, e_dot, k_p, k_d = ([] for _ in range(6))
    for f in F:
        x_f.append(c.step(F_r, f))
        s = c.state
        for out, v in zip(
            (e, e_f, e_dot, k_p, k_d), (s.e, s.e_f, s.e_dot, s.k_p, s.k_d), strict=True
        ):
            out.append(v)
    e, e_f, e_dot, k_p, k_d = map(np.array, (e, e_f, e_dot, k_p, k_d))
    w_p, w_d = c.w_p, c.w_d
    int_e = np.concatenate([[0.0], np.cumsum((e[1:] + e[:-1]) / 2 * DT)])
    a1, a2 = p.alpha1, p.alpha2
    expected = (
        p.g0
        - a1 * w_d * e[0]
        + a1 * w_d * e_f
        + (a2 * w_p + k_p) * e
        + a1 * w_p * int_e
        + (a2 * w_d + k_d) * e_dot
    )
    np.testing.assert_allclose(x_f, expected, rtol=1e-10, atol=1e-12)
    assert np.all(np.array([0.0]) == c.state.e_m)  # the plain form has no reference model


def test_model_form_reference_error_is_the_exact_solution_of_17():
    omega = 10.0
    c = AdaptivePID(AdaptivePIDParams(dt=DT, zeta=1.0, omega=omega, **GAINS))
    e_m = []
    for f in force_signal():
        c.step(10.0, f)
        e_m.append(c.state.e_m)
    t = np.arange(len(e_m)) * DT
    e0 = e_m[0]
    np.testing.assert_allclose(
        e_m, e0 * (1 + omega * t) * np.exp(-omega * t), rtol=1e-9, atol=1e-12
    )


def test_derivative_filter_makes_no_kick_on_activation():
    c = AdaptivePID(AdaptivePIDParams(dt=DT, **GAINS))
    c.step(10.0, 0.0)
    assert c.state.e_dot == 0.0 and c.state.e_f == 10.0


@given(
    base=st.floats(-10, 10),
    sigma=st.floats(0, 10),
    integral=st.floats(-10, 10),
    previous=st.floats(-10, 10),
)
def test_leaky_integral_solves_the_implicit_trapezoidal_step(base, sigma, integral, previous):
    h = DT / 2
    y, new_integral = leaky_integral(base, sigma, h, integral, previous)
    assert y == pytest.approx(base - sigma * new_integral, abs=1e-9)
    assert new_integral == pytest.approx(integral + h * (y + previous), abs=1e-12)


@pytest.mark.parametrize("k_en", [10.0, 100.0, 1000.0])
def test_velocity_form_with_sigma_reaches_the_setpoint(run_loop, k_en):
    p = AdaptivePIDVelocityParams(dt=DT, **COMPENSATORS["adaptive-pid-velocity"].example)
    r = run_loop(AdaptivePIDVelocity(p), k_en=k_en, duration=3.0, F_r=10.0)
    assert abs(r.at("F", 3.0) - 10.0) < 0.05
    assert np.max(np.abs(r.window("F", 2.0, 3.0) - 10.0)) < 0.05


@pytest.mark.parametrize("k_en", [10.0, 100.0, 1000.0])
def test_printed_plain_form_stalls_where_the_model_form_converges(run_loop, k_en):
    plain = run_loop(
        AdaptivePID(AdaptivePIDParams(dt=DT, error="plain", **GAINS)),
        k_en=k_en,
        duration=3.0,
        F_r=10.0,
    )
    model = run_loop(
        AdaptivePID(AdaptivePIDParams(dt=DT, **GAINS)), k_en=k_en, duration=3.0, F_r=10.0
    )
    assert plain.at("F", 3.0) < 6.0  # equations.md §2.1: -alpha1 w_d e(0) takes seconds to go
    assert model.at("F", 3.0) > 9.5
