"""Closed-loop polynomials, stiffness limits, root loci and conditions, against closed forms
and against simulation."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from compliant.analysis import (
    AnalysisError,
    beta_max,
    characteristic,
    contact_polynomials,
    k_e_max_continuous,
    k_e_max_sampled,
    linearise,
    paper_conditions,
    root_locus_map,
    routh,
    sampled_poles,
    stable_continuous,
)
from compliant.analysis.conditions import condition_25, condition_40, condition_static
from compliant.control import (
    PID,
    AdaptivePIDVelocityParams,
    ImpedanceParams,
    LagFeedforward,
    LagFeedforwardParams,
    LagParams,
    PIDParams,
    StabilityBetaParams,
)
from compliant.control.registry import COMPENSATORS
from compliant.models import ForceSensor, ForceSensorParams, ServoAxis, Surface, SurfaceParams
from compliant.sim import simulate

K_P, K_I = 0.004, 0.1  # Section 6.1


def pi_closed_form(servo, k_p, k_i):
    """Routh on s^3 + a s^2 + (b' + b k_e k_p) s + b k_e k_i with b' = b + k_e/J_m."""
    a = servo.a
    return a / (k_i - a * (k_p + 1.0 / servo.K_m))


def test_pi_polynomial_is_24(servo):
    K = linearise(PIDParams(1e-3, K_P, K_I), servo, 100.0)
    expected = [1.0, servo.a, servo.b_prime(100.0) + servo.b * 100.0 * K_P, servo.b * 100.0 * K_I]
    np.testing.assert_allclose(characteristic(servo, K, 100.0), expected, rtol=1e-12)


def test_lag_feedforward_polynomial_is_38(servo):
    k_d, k_s, alpha, beta, k_e = 0.05, 1.0, 0.002, 0.01, 250.0
    K = linearise(LagFeedforwardParams(1e-3, k_d, k_s, alpha, beta), servo, k_e)
    a, b, bp = servo.a, servo.b, servo.b_prime(k_e)
    expected = [k_d, k_s + a * k_d, a * k_s + bp * k_d + alpha * b * k_e, bp * k_s + beta * b * k_e]
    np.testing.assert_allclose(characteristic(servo, K, k_e), expected, rtol=1e-12)


def test_pi_limit_equals_the_closed_form(servo):
    K = linearise(PIDParams(1e-3, K_P, K_I), servo, 100.0)
    expected = pi_closed_form(servo, K_P, K_I)
    assert expected == pytest.approx(169.49, abs=0.01)
    assert k_e_max_continuous(servo, K) == pytest.approx(expected, rel=1e-8)
    assert k_e_max_continuous(servo, K, rigid=True) == pytest.approx(
        servo.a / (K_I - servo.a * K_P), rel=1e-8
    )


def test_sampled_limit_tends_to_the_continuous_one(servo):
    K = linearise(PIDParams(1e-3, K_P, K_I), servo, 100.0)
    continuous = k_e_max_continuous(servo, K)
    limits = [k_e_max_sampled(servo, K, T) for T in (1e-2, 1e-3, 1e-4, 1e-5)]
    assert limits == sorted(limits) and limits[-1] < continuous
    assert continuous - limits[-1] < 1e-3 * continuous
    assert continuous - limits[0] > 0.05 * continuous  # at 10 ms the loss is large


def envelope_growth(result, t_early, t_late):
    """Peak |F - F_r| in a late window over that in an early one."""
    e = np.abs(result["F"] - result["F_r"])
    early = np.max(e[(result.t >= t_early) & (result.t < t_early + 5.0)])
    late = np.max(e[(result.t >= t_late) & (result.t < t_late + 5.0)])
    return late / early


def run_pi(servo, k_e, T, duration=45.0):
    n = round(duration / T) + 1
    t = np.arange(n) * T
    axis = ServoAxis(servo, Surface(SurfaceParams(k_en=k_e)), T)
    F_r = np.where(t < 1.0, 5 * (1 - np.cos(np.pi * t)), 10.0)
    pi = PID(PIDParams(T, K_P, K_I))
    return simulate(pi, axis, ForceSensor(ForceSensorParams(), T), x_r=np.zeros(n), F_r=F_r)


@pytest.mark.parametrize("factor", [0.95, 1.05])
def test_simulation_decays_below_and_grows_above_the_continuous_limit(servo, factor):
    limit = pi_closed_form(servo, K_P, K_I)
    growth = envelope_growth(run_pi(servo, factor * limit, 1e-4, duration=40.0), 5.0, 35.0)
    assert (growth < 0.5) if factor < 1 else (growth > 2.0)


@pytest.mark.parametrize("T", [1e-3, 1e-2])
@pytest.mark.parametrize("factor", [0.95, 1.05])
def test_simulation_agrees_with_the_sampled_limit(servo, T, factor):
    K = linearise(PIDParams(T, K_P, K_I), servo, 100.0)
    limit = k_e_max_sampled(servo, K, T)
    growth = envelope_growth(run_pi(servo, factor * limit, T), 5.0, 40.0)
    assert (growth < 0.5) if factor < 1 else (growth > 2.0)
    if T == 1e-2 and factor > 1:  # the continuous analysis calls this loop stable
        assert stable_continuous(servo, K, factor * limit)


def test_lag_has_a_finite_limit_and_lag_feedforward_none(servo):
    lag = linearise(LagParams(1e-3, 0.05, 1.0), servo, 100.0)
    for rigid in (False, True):
        assert k_e_max_continuous(servo, lag, rigid=rigid) == pytest.approx(12.5, rel=1e-3)
    lff = linearise(LagFeedforwardParams(1e-3, 0.05, 1.0, 0.002, 0.01), servo, 100.0)
    assert 0.01 / 0.002 < 1.0 / 0.05  # (42) holds
    for rigid in (False, True):
        assert k_e_max_continuous(servo, lff, rigid=rigid, k_range=(0.1, 1e6)) is None
        sampled = k_e_max_sampled(servo, lff, 1e-3, rigid=rigid, k_range=(0.1, 1e6))
        assert sampled is not None and 1e4 < sampled < 1e6


@pytest.mark.parametrize(
    ("params", "angles"),
    [
        (LagParams(1e-3, 0.05, 1.0), {60.0, 180.0, -60.0}),
        (ImpedanceParams(1e-3, 0.01, 0.5, 20.0), {45.0, 135.0, -45.0, -135.0}),
        (LagFeedforwardParams(1e-3, 0.05, 1.0, 0.002, 0.01), {90.0, -90.0}),
    ],
)
def test_asymptote_angles_of_figures_10_and_13(servo, params, angles):
    locus = root_locus_map(servo, linearise(params, servo, 100.0), rigid=True)
    assert set(locus.angles) == angles


def test_lag_feedforward_asymptote_centre(servo):
    alpha, beta, k_d, k_s = 0.002, 0.01, 0.05, 1.0
    locus = root_locus_map(
        servo, linearise(LagFeedforwardParams(1e-3, k_d, k_s, alpha, beta), servo, 1.0), rigid=True
    )
    assert locus.centre == pytest.approx((-servo.a - k_s / k_d + beta / alpha) / 2)
    exact = root_locus_map(
        servo, linearise(LagFeedforwardParams(1e-3, k_d, k_s, alpha, beta), servo, 1.0)
    )
    K_m = servo.K_m  # docs/equations.md §3.2: with b' = b + k_e/J_m the centre moves
    expected = (-servo.a - k_s / k_d + (beta + k_s / K_m) / (alpha + k_d / K_m)) / 2
    assert exact.centre == pytest.approx(expected, rel=1e-9)


def test_pi_locus_ends_at_the_zero_and_on_the_asymptotes(servo):
    locus = root_locus_map(
        servo,
        linearise(PIDParams(1e-3, K_P, K_I), servo, 1.0),
        np.geomspace(1e-1, 1e9, 300),
        rigid=True,
    )
    assert locus.centre == pytest.approx((-servo.a + K_I / K_P) / 2)  # Fig. 8
    last = locus.loci[-1]
    assert np.min(np.abs(last + K_I / K_P)) < 1e-3  # one pole at the zero -k_i/k_p
    complex_pair = last[np.abs(last.imag) > 1.0]
    np.testing.assert_allclose(complex_pair.real, locus.centre, rtol=1e-2)


@settings(max_examples=300, deadline=None)
@given(k_e=st.floats(1.0, 1e5), k_p=st.floats(1e-4, 0.05), k_i=st.floats(1e-3, 2.0))
def test_condition_25_is_routh_on_the_pi_cubic(servo, k_e, k_p, k_i):
    K = linearise(PIDParams(1e-3, k_p, k_i), servo, k_e)
    margin = condition_25(servo, k_e, k_p, k_i).margin
    if abs(margin) > 1e-9 * k_i:
        assert (margin > 0) == stable_continuous(servo, K, k_e)


@settings(max_examples=300, deadline=None)
@given(k_e=st.floats(1.0, 1e5), alpha=st.floats(1e-5, 0.01), beta=st.floats(-0.05, 0.1))
def test_condition_40_is_routh_on_38(servo, k_e, alpha, beta):
    k_d, k_s = 0.05, 1.0
    K = linearise(LagFeedforwardParams(1e-3, k_d, k_s, alpha, beta), servo, k_e)
    c40 = condition_40(servo, k_e, k_d, k_s, alpha, beta)
    static = condition_static(servo, k_e, k_s, beta)
    if min(abs(c40.margin), abs(static.margin)) > 1e-9:
        assert (c40.holds and static.holds) == stable_continuous(servo, K, k_e)


def test_paper_6_1_conditions(servo):
    conditions = {
        c.equation: c
        for c in paper_conditions(
            COMPENSATORS["adaptive-pi"].params(dt=1e-3, **COMPENSATORS["adaptive-pi"].example),
            servo,
            100.0,
        )
    }
    assert conditions["(29)"].holds and conditions["(29)"].margin == pytest.approx(
        0.141 - 0.1, abs=1e-3
    )
    assert not conditions["(26)"].holds  # docs/equations.md §6.1: they do not satisfy (26)


def test_stability_beta_conditions_use_beta_m(servo):
    p = StabilityBetaParams(
        1e-3, 0.05, 1.0, alpha=0.002, beta0=0.0099, gamma=0.012, tau=5.0, F_m=10.0
    )
    conditions = {c.equation: c for c in paper_conditions(p, servo, 100.0)}
    bm = p.beta_m()
    assert conditions["(51)"].margin == pytest.approx(beta_max(servo, 100.0, 0.05, 1.0, 0.002) - bm)
    assert conditions["(55)"].margin == pytest.approx(0.002 * (servo.a + 20.0) - bm)
    assert conditions["(56)"].margin == pytest.approx(0.002 * 20.0 - bm)


def test_lag_feedforward_sampled_poles_match_the_simulated_filter(servo):
    """The z-plane poles come from the same Tustin form that the compensator runs."""
    T, p = 1e-3, LagFeedforwardParams(1e-3, 0.05, 1.0, 0.002, 0.01)
    c = LagFeedforward(p)
    impulse = [c.step(f) for f in [0.0, 1.0] + [0.0] * 50]
    ratio = impulse[-1] / impulse[-2]  # the filter's pole, from its own recursion
    assert ratio == pytest.approx((2 * p.k_d - p.k_s * T) / (2 * p.k_d + p.k_s * T), rel=1e-9)
    assert len(sampled_poles(servo, linearise(p, servo, 100.0), 100.0, T)) == 3


def test_analysis_refuses_what_does_not_apply(servo):
    velocity = AdaptivePIDVelocityParams(dt=1e-3, **COMPENSATORS["adaptive-pid-velocity"].example)
    with pytest.raises(AnalysisError, match="no constant-gain analysis"):
        linearise(velocity, servo, 100.0)
    K = linearise(PIDParams(1e-3, K_P, K_I), servo, 100.0)
    with pytest.raises(AnalysisError, match="period must be finite and > 0"):
        sampled_poles(servo, K, 100.0, -1e-3)
    with pytest.raises(AnalysisError, match="delay must be an integer"):
        sampled_poles(servo, K, 100.0, 1e-3, delay=-1)
    with pytest.raises(AnalysisError, match="k_e must be finite"):
        characteristic(servo, K, float("nan"))


def test_delay_lowers_the_sampled_limit(servo):
    K = linearise(PIDParams(1e-3, K_P, K_I), servo, 100.0)
    limits = [k_e_max_sampled(servo, K, 1e-2, delay=n) for n in (0, 1, 2)]
    assert limits[0] > limits[1] > limits[2]


def test_contact_polynomials_are_linear_in_k_e(servo):
    K = linearise(LagParams(1e-3, 0.05, 1.0), servo, 1.0)
    A, B = contact_polynomials(servo, K)
    for k_e in (1.0, 37.0, 1e4):
        np.testing.assert_allclose(np.polyadd(A, k_e * B), characteristic(servo, K, k_e))
    assert routh(np.polyadd(A, 10.0 * B)).stable and not routh(np.polyadd(A, 20.0 * B)).stable


@pytest.mark.parametrize("name", sorted(COMPENSATORS))
def test_every_law_declares_its_analysis_beside_itself(name, servo):
    """Each law's parameters carry its constant-gain form and its conditions: the
    analysis has no list of laws to keep up to date."""
    entry = COMPENSATORS[name]
    params = entry.params(dt=1e-3, **entry.example, **entry.fixed)
    if name == "adaptive-pid-velocity":  # its gains absorb k_e: no constant-gain form
        with pytest.raises(AnalysisError, match="no constant-gain analysis"):
            linearise(params, servo, 100.0)
        return
    K = linearise(params, servo, 100.0)
    assert K.mode == entry.compensator.mode and K.note
    assert paper_conditions(params, servo, 100.0) == params.conditions(servo, 100.0)
