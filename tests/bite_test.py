"""Tests that fail when a law, a count or a limit is wrong (each names the mutation it
kills; docs/testing.md lists them with the mutation score)."""

import itertools
import math

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from compliant.analysis import linearise, routh, sampled_poles
from compliant.control import (
    AdaptivePID,
    AdaptivePIDParams,
    LagFeedforwardParams,
    MRACompliance,
    MRACParams,
    PIDParams,
    Supervisor,
    SupervisorParams,
)
from compliant.control.registry import COMPENSATORS
from compliant.scenarios import load, run

DT = 1e-3


# -- the direction of every adaptation law, by hand -------------------------------------


def mrac(**rates):
    base = dict(tau_m=0.2, k_m=50.0, k_d=0.05, k_s=1.0, alpha0=1e-5, beta0=1e-5)
    return MRACompliance(MRACParams(dt=DT, **base, **{"gamma1": 0.0, "lambda1": 0.0, **rates}))


@pytest.mark.parametrize("form", ["by-parts", "integral"])
def test_mrac_alpha_adapts_with_e_times_the_force_rate(form):
    """(67): alpha' = gamma1 e F'. With x_r = 0 the target F_m is 0, so e = F: a rising
    force raises alpha, a falling one lowers it. By parts (69), exactly
    alpha = alpha0 + gamma1 (F^2 - F(0)^2)/2 (kills a flipped sign of the gamma1 term)."""
    law = mrac(gamma1=1e-3, alpha_form=form)
    forces = np.linspace(2.0, 3.0, 201)
    for F in forces:
        law.step(float(F), 0.0)
    expected = 1e-5 + 1e-3 * (3.0**2 - 2.0**2) / 2.0
    if form == "by-parts":
        assert law.state.alpha == pytest.approx(expected, rel=1e-12)
    else:  # the filtered rate lags: less, but the same direction
        assert 1e-5 < law.state.alpha < expected
    top = law.state.alpha
    for F in forces[::-1]:
        law.step(float(F), 0.0)
    assert law.state.alpha < top - 0.5 * (top - 1e-5)  # a falling force lowers it
    if form == "by-parts":  # back where it started: (69) is exact
        assert law.state.alpha == pytest.approx(1e-5, abs=1e-15)


def test_mrac_beta_adapts_with_e_times_the_force():
    """(68): beta' = lambda1 e F, trapezoidal: F above its target raises beta."""
    law = mrac(lambda1=1e-3)
    law.step(4.0, 0.0), law.step(4.0, 0.0)  # e = F = 4 for one period
    assert law.state.beta == pytest.approx(1e-5 + 1e-3 * DT / 2 * (16.0 + 16.0), rel=1e-12)


def test_adaptive_pid_gains_adapt_with_q_times_their_signals():
    """(18) with the plain error and a constant e: q = w_p e, so one period raises
    k_p by beta1 dt w_p e^2 and g by alpha1 dt w_p e (a flipped beta1 or alpha1 term
    lowers them), and k_d stays (e' = 0)."""
    w_p, w_d, e = 0.5, 0.1, 4.0
    p = AdaptivePIDParams(
        dt=DT,
        alpha1=2.0,
        alpha2=0.0,
        beta1=3.0,
        beta2=0.0,
        gamma1=5.0,
        gamma2=0.0,
        k_p0=0.01,
        k_d0=0.02,
        w_p=w_p,
        w_d=w_d,
        error="plain",
    )
    law = AdaptivePID(p)
    law.step(10.0, 10.0 - e), law.step(10.0, 10.0 - e)
    assert law.state.k_p == pytest.approx(0.01 + 3.0 * DT * w_p * e * e, rel=1e-9)
    assert law.state.g == pytest.approx(2.0 * DT * w_p * e, rel=1e-9)
    assert law.state.k_d == pytest.approx(0.02, abs=1e-12)


def test_the_adaptive_pid_keeps_positive_gains_where_the_force_lags():
    """The run-level effect of the beta1 sign: on 10 lb/in the force lags its setpoint, and
    k_p must rise, not fall through zero (-0.0147 with the sign flipped)."""
    r = run(load("adaptive-pid", ["environment.k_en=10.0"]))  # run() takes no sweep
    assert r["k_p"][-1] > COMPENSATORS["adaptive-pid"].example["k_p0"]


# -- Routh on the special cases, against roots known by construction --------------------

FACTORS = {  # a factor and how many of its roots lie in the open right half-plane
    "s+2": ([1, 2], 0),
    "s-1": ([1, -1], 1),
    "s^2+1": ([1, 0, 1], 0),  # on the axis: a row of zeros
    "s^2+4": ([1, 0, 4], 0),
    "s^2-1": ([1, 0, -1], 1),  # symmetric real pair
    "s^2+2s+2": ([1, 2, 2], 0),
    "s^2-2s+2": ([1, -2, 2], 2),
    "s^4+4": ([1, 0, 0, 0, 4], 2),  # roots +-1 +-j: a quadruple, zero row and epsilon
}


@pytest.mark.parametrize(
    "names", [c for n in (2, 3) for c in itertools.combinations_with_replacement(FACTORS, n)]
)
def test_routh_counts_right_half_plane_roots_of_known_products(names):
    """Products of factors whose roots are known exactly: the count is their sum, special
    cases included (kills a wrong auxiliary-polynomial derivative)."""
    poly = np.array([1], dtype=object)
    for name in names:
        poly = np.polymul(poly, np.array(FACTORS[name][0], dtype=object))
    expected = sum(FACTORS[n][1] for n in names)
    assert routh([int(c) for c in poly]).rhp == expected, names


def test_routh_counts_the_reported_case():
    """3 s^4 + 3 s^2 + 1: s^2 = (-3 +- j sqrt 3)/6, a root quadruple, two to the right."""
    assert routh([3, 0, 3, 0, 1]).rhp == 2
    assert int(np.sum(np.real(np.roots([3, 0, 3, 0, 1])) > 0)) == 2


# -- the supervisor's own limits, over many samples, in the fast suite -------------------


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 2**31))
def test_the_supervisors_commands_keep_every_limit(seed):
    """A law driven hard (random forces, jumps, NaN, drops) inside the Supervisor: x_f, its
    rate and its acceleration stay within their limits at every sample (kills a limit
    passed as infinite, or a braking term dropped)."""
    x_max, v_max, a_max = 0.5, 2.0, 100.0
    pi = COMPENSATORS["adaptive-pi"].build(dt=DT, k_p0=0.01, k_i=2.0, alpha=1e-3)
    sup = Supervisor(pi, SupervisorParams(x_f_max=x_max, rate_max=v_max, accel_max=a_max))
    rng = np.random.default_rng(seed)
    forces = rng.normal(0, 30, 5000) + np.repeat(rng.normal(0, 40, 50), 100)
    forces[rng.random(5000) < 0.01] = np.nan
    out = []
    for F in forces.tolist():
        out.append(sup.step(10.0, None if rng.random() < 0.01 else F))
        if sup.faulted:
            sup.clear()
    x = np.array(out)
    v = np.diff(x) / DT
    a = np.diff(v) / DT
    assert np.max(np.abs(x)) <= x_max * (1 + 1e-12)
    assert np.max(np.abs(v)) <= v_max * (1 + 1e-9)
    assert np.max(np.abs(a)) <= a_max * (1 + 1e-6)
    assert np.max(np.abs(x)) > 0.9 * x_max and np.max(np.abs(a)) > 0.5 * a_max  # they bind


# -- the sampled loop's poles against python-control -----------------------------------


@pytest.mark.parametrize("k_e", [10.0, 100.0, 1000.0])
@pytest.mark.parametrize(
    "params",
    [LagFeedforwardParams(DT, 0.05, 1.0, 0.002, 0.01), PIDParams(DT, 0.004, 0.1)],
    ids=["lag-feedforward", "pi"],
)
def test_sampled_poles_are_those_of_the_zoh_plant_under_the_tustin_law(servo, params, k_e):
    """An independent closed loop: python-control's ZOH discretisation of
    F/x_c = b k_e/(s^2 + a s + b') and Tustin of K(s), fed back (x_c = -/+ K F)."""
    K = linearise(params, servo, k_e)
    plant = control.tf([servo.b * k_e], [1.0, servo.a, servo.b_prime(k_e)])
    law = control.tf(K.num, K.den)
    loop = control.c2d(plant, DT, "zoh") * control.c2d(law, DT, "tustin")
    expected = control.poles(control.feedback(loop, 1))
    got = sampled_poles(servo, K, k_e, DT)
    nonzero = got[np.abs(got) > 1e-9]  # the state form may hold an extra pole at 0
    np.testing.assert_allclose(np.sort_complex(nonzero), np.sort_complex(expected), atol=1e-7)


# -- gaps that mutation testing found (docs/testing.md) ---------------------------------


def _settled(law, F, samples=20000):
    for _ in range(samples):
        x_f = law.step(F)
    return x_f


@pytest.mark.parametrize("name", ["stability-beta", "lag", "lag-feedforward", "impedance"])
def test_the_linearisation_has_the_laws_own_small_signal_gains(servo, name):
    """K(0) and K(inf) of linearise() against the law itself, stepped by a small force
    change about its rest at F_m: this found the stability-beta's constant term, which
    must be beta0 + F_m dbeta/dF, not beta0."""
    entry = COMPENSATORS[name]
    params = entry.params(dt=DT, **entry.example, **entry.fixed)
    K = linearise(params, servo, 100.0)
    F0, d = 10.0, 1e-4
    dc = _settled(entry.compensator(params), F0 + d) - _settled(entry.compensator(params), F0 - d)
    assert dc / (2 * d) == pytest.approx(K.num[-1] / K.den[-1], rel=1e-4)
    if len(K.num) == len(K.den):  # a proper gain at high frequency: one Tustin sample
        law = entry.compensator(params)
        x0 = _settled(law, F0)
        x1 = law.step(F0 + d)
        half = DT / 2  # Tustin: K(inf) seen in one sample is K at s = 2/T, near K(inf)
        s = 1 / half
        expected = np.polyval(K.num, s) / np.polyval(K.den, s)
        assert (x1 - x0) / d == pytest.approx(expected, rel=2e-2)


def test_mracs_matched_gains_make_the_reduced_model_equal_the_target(servo):
    """(58)-(61) with alpha*, beta* has the coefficients of the target (62): the F' term
    tau_m/k_m and the F term k_s/k_m (kills a sign or an operator in either formula)."""
    p = MRACParams(dt=DT, **COMPENSATORS["mrac"].example)
    for k_e in (25.0, 100.0, 1000.0):
        alpha, beta = p.matched_gains(servo, k_e)
        b, bp, a = servo.b, servo.b_prime(k_e), servo.a
        assert (a * p.k_s + bp * p.k_d) / (b * k_e) + alpha == pytest.approx(p.tau_m / p.k_m)
        assert bp * p.k_s / (b * k_e) + beta == pytest.approx(p.k_s / p.k_m)


def test_the_velocity_form_adapts_by_its_signs_and_integrates_from_zero():
    """(20) by hand over two samples with e and v constant: q = w_p e - w_v v; the first
    sample integrates nothing (the integral from 0 to 0), the second a trapezoid."""
    from compliant.control import AdaptivePIDVelocity, AdaptivePIDVelocityParams

    e, v, w_p, w_v = 4.0, 0.5, 0.5, 2.0
    p = AdaptivePIDVelocityParams(
        dt=DT,
        w_p=w_p,
        w_v=w_v,
        alpha1=2.0,
        alpha2=0.3,
        beta1=3.0,
        beta2=0.7,
        lambda1=5.0,
        lambda2=1.1,
        k_p0=0.01,
        k_v0=0.2,
    )
    law = AdaptivePIDVelocity(p)
    q = w_p * e - w_v * v
    law.step(10.0, 10.0 - e, v)
    assert law.state.g == pytest.approx(0.3 * q)  # alpha2 q, no integral yet
    assert law.state.k_p == pytest.approx(0.01 + 0.7 * q * e)
    assert law.state.k_v == pytest.approx(0.2 - 1.1 * q * v)
    law.step(10.0, 10.0 - e, v)
    assert law.state.g == pytest.approx(2.0 * DT * q + 0.3 * q)
    assert law.state.k_p == pytest.approx(0.01 + 3.0 * DT * q * e + 0.7 * q * e)
    assert law.state.k_v == pytest.approx(0.2 - 5.0 * DT * q * v - 1.1 * q * v)
    assert law.state.x_f == pytest.approx(law.state.g + law.state.k_p * e - law.state.k_v * v)


# -- the supervisor's edges and its retune, exactly ------------------------------------


def supervised_pi(**limits):
    pi = COMPENSATORS["adaptive-pi"].build(dt=DT, **COMPENSATORS["adaptive-pi"].example)
    return Supervisor(pi, SupervisorParams(**limits))


@pytest.mark.parametrize("blend_time", [None, 0.05])
def test_a_retunes_offset_fades_out_linearly_over_the_blend_time(blend_time):
    """After retune(), x_f = the new law's command + an offset that starts at old - new and
    falls by offset/n per sample, n = blend_time/dt (0.5 s by default), then is 0."""
    entry = COMPENSATORS["adaptive-pi"]
    sup = supervised_pi()
    for _ in range(200):
        sup.step(10.0, 6.0)
    new = entry.params(dt=DT, k_p0=0.01, k_i=0.3, alpha=0.0)
    old, twin = entry.compensator(sup.inner.params), entry.compensator(new)
    old.reset(sup.inner.state)
    twin.reset(sup.inner.state)
    if blend_time is None:
        sup.retune(new)
    else:
        sup.retune(new, blend_time)
    n = round((blend_time or 0.5) / DT)
    offset = 0.0
    for k in range(n + 5):
        got = sup.step(10.0, 6.0)
        x_new = twin.step(10.0, 6.0)
        if k == 0:
            offset = old.step(10.0, 6.0) - x_new
        assert got == pytest.approx(x_new + offset * max(0.0, 1.0 - k / n), abs=1e-12), k
    assert abs(offset) > 1e-3  # there was a bump to fade


def test_retune_refuses_a_bad_blend_time_or_period():
    sup = supervised_pi()
    new = COMPENSATORS["adaptive-pi"].params(dt=DT, k_p0=0.01, k_i=0.3, alpha=0.0)
    for blend in (0.0, -1.0, math.inf, math.nan):
        with pytest.raises(ValueError, match="blend_time"):
            sup.retune(new, blend)
    with pytest.raises(ValueError, match="differs"):
        sup.retune(COMPENSATORS["adaptive-pi"].params(dt=2 * DT, k_p0=0.01, k_i=0.3, alpha=0.0))


def test_the_force_stop_fires_beyond_the_threshold_and_not_at_it():
    at = supervised_pi(F_stop=20.0)
    at.step(10.0, 20.0)
    assert not at.faulted  # |F| = F_stop is not beyond it
    at.step(10.0, 20.0 + 1e-9)
    assert at.faulted
    lead = supervised_pi(F_stop=20.0, F_stop_lead=0.5)
    lead.step(10.0, 19.9)  # the first sample has no rate yet: 19.9 predicted
    assert not lead.faulted
    lead.step(10.0, 19.901)  # rising 1 lb/s: 19.901 + 0.5 = 20.401 predicted
    assert lead.faulted and "F_stop_lead" in lead.faults[0].detail


def test_clear_restarts_the_drop_count_and_a_poisoned_law():
    sup = supervised_pi(max_dropped=1)
    sup.step(10.0, 5.0)
    sup.step(10.0, None), sup.step(10.0, None)  # two in a row: one bridged, then a fault
    assert sup.faulted
    sup.clear()
    sup.step(10.0, None)  # one after the clear: bridged again
    assert not sup.faulted
    sup.step(10.0, 5.0)
    sup.step(1e308, 5.0)  # the law's output is not finite: a fault, the law is poisoned
    assert sup.faulted
    sup.clear()
    assert sup.inner.state.steps == 0 and sup.inner.state.integral == 0.0  # restarted


def test_a_counter_exactly_a_window_behind_is_stale():
    from compliant.control.supervisor import COUNTER_WINDOW

    sup = supervised_pi()
    sup.step(10.0, 5.0, counter=5000)
    sup.step(10.0, 5.0, counter=5000 - COUNTER_WINDOW)
    assert sup.supervision.dropped == 1
    sup.step(10.0, 5.0, counter=5000 - COUNTER_WINDOW - 1)  # further back: wrapped, new
    assert sup.supervision.dropped == 0
