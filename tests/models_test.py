"""Servo axis (1), surface (2) and docs/equations.md §6, force sensor."""

import math
from dataclasses import replace

import numpy as np
import pytest
import scipy.integrate

from compliant.models import (
    ForceSensor,
    ForceSensorParams,
    ServoAxis,
    ServoAxisParams,
    Surface,
    SurfaceParams,
    series_stiffness,
)

DT = 1e-3


def reference_solution(servo, surface, x0, x_c, k_e):
    """solve_ivp, tight tolerances, one integration per held command."""
    p = servo

    def rhs(_, y, xc):
        x, v = y
        return [v, (-p.B_m * v - p.K_m * (x - xc) - surface.force(x, v, k_e)) / p.J_m]

    y, out = np.array([x0, 0.0]), [np.array([x0, 0.0])]
    for xc in x_c:
        sol = scipy.integrate.solve_ivp(
            rhs, (0.0, DT), y, args=(xc,), rtol=1e-11, atol=1e-13, max_step=DT / 20
        )
        y = sol.y[:, -1]
        out.append(y)
    return np.array(out)


def exact_run(axis, x0, x_c, k_e):
    x, v, out = x0, 0.0, [(x0, 0.0)]
    for xc in x_c:
        x, v = axis.advance(x, v, xc, k_e)
        out.append((x, v))
    return np.array(out)


def test_from_ab_and_derived_gains(servo):
    assert (servo.a, servo.b) == pytest.approx((10.0, 25.0))
    assert servo.b_prime(100.0) == pytest.approx((1e4 + 100.0) / servo.J_m)
    assert servo.forward_gain(100.0) == pytest.approx(100.0 * 1e4 / 1.01e4)


def test_free_space_exact_discretisation_matches_ode(servo):
    surface = Surface(SurfaceParams(x_e=10.0))  # far away: free space
    x_c = 0.5 * np.sin(np.arange(800) * DT * 9.0) + 0.2
    ours = exact_run(ServoAxis(servo, surface, DT), 0.0, x_c, 100.0)
    ref = reference_solution(servo, surface, 0.0, x_c, 100.0)
    np.testing.assert_allclose(ours, ref, atol=1e-9)


def test_contact_with_damper_onset_and_separation_match_ode(servo):
    surface = Surface(SurfaceParams(x_e=0.0, k_en=100.0, c_e=10.0))
    t = np.arange(3000) * DT
    x_c = 0.3 * np.sin(2 * np.pi * 1.5 * t) + 0.05  # in and out of contact, moving both ways
    axis = ServoAxis(servo, surface, DT)
    ours = exact_run(axis, -0.05, x_c, 100.0)
    ref = reference_solution(servo, surface, -0.05, x_c, 100.0)
    assert axis.events > 4  # contact onset/separation and damper switches were crossed
    np.testing.assert_allclose(ours[:, 0], ref[:, 0], atol=2e-8)
    np.testing.assert_allclose(ours[:, 1], ref[:, 1], atol=2e-6)


@pytest.mark.parametrize(
    ("k_en", "x_e", "x_r"), [(25.0, 0.0, 0.2), (100.0, -22.125, -21.925), (1e4, 1.0, 1.01)]
)
def test_static_force_5(servo, k_en, x_e, x_r):
    axis = ServoAxis(servo, Surface(SurfaceParams(x_e=x_e, k_en=k_en)), DT)
    x, v = x_e, 0.0
    for _ in range(6000):
        x, v = axis.advance(x, v, x_r, k_en)
    F = axis.surface.force(x, v, k_en)
    assert pytest.approx(k_en * servo.b * (x_r - x_e) / servo.b_prime(k_en), rel=1e-9) == F


def test_surface_force_regimes_spec_6():
    s = Surface(SurfaceParams(x_e=-22.125, k_en=100.0, c_e=10.0))
    assert s.force(-22.2, 1.0, 100.0) == 0.0
    assert s.force(-22.025, 2.0, 100.0) == pytest.approx(100 * 0.1 + 10 * 2.0)  # moving in
    assert s.force(-22.025, -2.0, 100.0) == pytest.approx(100 * 0.1)  # moving out


def test_stiffness_changes_with_time_and_with_position():
    s = Surface(
        SurfaceParams(k_en=100.0, k_sn=1e4, changes=((2.5, 25.0),), strips=((-5.0, -2.5, 400.0),))
    )
    t = np.array([0.0, 2.499, 2.5, 4.0, 4.0])
    pos = np.array([0.0, 0.0, 0.0, 0.0, -3.0])
    k = s.stiffness(t, pos)
    expected = [series_stiffness(v, 1e4) for v in (100.0, 100.0, 25.0, 25.0, 400.0)]
    np.testing.assert_allclose(k, expected)


def test_sensor_is_seeded_biased_and_noisy_as_declared():
    p = ForceSensorParams(noise_std=0.2, bias=0.5, seed=4)
    a, b = ForceSensor(p, DT), ForceSensor(p, DT)
    xa = np.array([a.measure(10.0) for _ in range(40000)])
    xb = np.array([b.measure(10.0) for _ in range(40000)])
    np.testing.assert_array_equal(xa, xb)
    assert xa.mean() == pytest.approx(10.5, abs=0.01)
    assert xa.std() == pytest.approx(0.2, rel=0.03)
    other = ForceSensor(ForceSensorParams(noise_std=0.2, seed=5), DT)
    assert other.measure(10.0) != xa[0] - 0.5
    a.reset()
    assert a.measure(10.0) == xa[0]


def test_sensor_low_pass_step_response():
    omega = 50.0
    s = ForceSensor(ForceSensorParams(omega_c=omega), DT)
    s.measure(0.0)
    y = np.array([s.measure(1.0) for _ in range(200)])
    t = np.arange(1, 201) * DT
    # the trapezoidal rule sees the step at mid-sample: the response of a step at t = dt/2
    assert np.max(np.abs(y - (1 - np.exp(-omega * (t - DT / 2))))) < 1e-3


def test_sensor_delay_shifts_the_measurement():
    s = ForceSensor(ForceSensorParams(delay=2), DT)
    assert [s.measure(f) for f in (1.0, 2.0, 3.0, 4.0, 5.0)] == [1.0, 1.0, 1.0, 2.0, 3.0]
    with pytest.raises(ValueError, match=r"ForceSensorParams\.delay"):
        ForceSensorParams(delay=-1)


def test_a_relative_stiffness_jump():
    s = Surface(SurfaceParams(k_en=100.0, changes=((1.0, 50.0),), jump_time=2.0, jump_ratio=4.0))
    np.testing.assert_allclose(s.stiffness(np.array([0.5, 1.5, 2.5])), [100.0, 50.0, 200.0])


@pytest.mark.parametrize(
    "k_e, c_e, servo_varies",
    [
        (np.geomspace(1.0, 1e4, 7), 10.0, False),  # the free map shared
        (np.geomspace(1.0, 1e4, 7), 0.0, False),  # moving in = moving out, shared
        (np.geomspace(1.0, 1e4, 7), np.array([0.0, 5.0, 0.0, 1.0, 0.0, 0.0, 2.0]), True),
        (np.full(5, 50.0), 0.0, False),  # every map the same
        (np.full((2, 3), 50.0), 10.0, False),
        (np.array([]), 10.0, False),
        (50.0, 10.0, False),
    ],
)
def test_a_batch_of_regime_maps_is_each_loop_s_own_exactly(k_e, c_e, servo_varies):
    """``ServoAxis.regimes`` (maps shared between loops computed once): bit for bit the
    maps of each loop computed alone by ``transition``, free, moving in and moving out."""
    from compliant.models.axis import transition

    servo = ServoAxisParams.from_ab(10.0, 100.0, 1e4)
    k = np.asarray(k_e, dtype=float)
    J = servo.J_m * (1.0 + 0.1 * np.arange(k.size).reshape(k.shape)) if servo_varies else servo.J_m
    c = np.broadcast_to(c_e, k.shape)
    axis = ServoAxis(replace(servo, J_m=J), Surface(SurfaceParams(c_e=c_e)), dt=0.001)
    table = axis.regimes(k_e)
    assert table.shape == (3, 6, *k.shape)
    for index in np.ndindex(k.shape):
        Ji = np.broadcast_to(J, k.shape)[index]
        for regime, (ki, ci) in enumerate([(0.0, 0.0), (k[index], c[index]), (k[index], 0.0)]):
            alone = transition(Ji, servo.B_m, servo.K_m, ki, ci, 0.001)
            assert np.array_equal(table[(regime, slice(None), *index)], alone)


def test_expm_is_scipy_s_to_the_bit():
    """``axis.expm`` (scipy's kernels without its wrapper): every matrix of a stack equal
    to ``scipy.linalg.expm``'s, over norms from 1e-6 to 1e2 (every Pade order, with and
    without squaring), for the axis's maps from free to very stiff, other sizes, and the
    triangular and diagonal matrices it hands to scipy."""
    import scipy.linalg

    from compliant.models.axis import _expm_kernels, expm

    assert _expm_kernels() is not None  # this scipy has them: the fast path is tested
    rng = np.random.default_rng(3)
    size = 10.0 ** rng.uniform(-6, 2, 400)
    cases = [rng.normal(size=(400, 3, 3)) * size[:, None, None]]
    servo = np.zeros((50, 3, 3))
    servo[:, 0, 1], servo[:, 1, 2] = 1.0, 1.0
    servo[:, 1, 0], servo[:, 1, 1] = -np.geomspace(1.0, 1e9, 50), -10.0
    cases.append(servo * 1e-3)  # one period of the axis, free to very stiff
    cases += [rng.normal(size=(20, 2, 2)), rng.normal(size=(4, 5, 7, 4, 4)) * 30.0]
    cases += [np.triu(rng.normal(size=(10, 3, 3))) * 20.0, np.diag([1.0, -2.0, 0.5])]
    cases.append(servo[0] * 40.0)  # one matrix, squared
    for A in cases:
        assert np.array_equal(expm(A), scipy.linalg.expm(A))


def test_a_fault_plan_is_the_injector_s_own_draws():
    """``FaultInjector.plan``: the samples ``apply`` drops (random drops of the seeded
    sequence, and windows), the ones it makes NaN, and its drift; refused where the faults
    draw on the run (a delay, jitter, bursts)."""
    from compliant.models import FaultInjector, FaultParams

    params = FaultParams(
        drop_rate=0.05, drop_windows=((0.1, 0.2),), nonfinite=(0.3, 0.41), drift=2.0, seed=3
    )
    plan = FaultInjector(params, 0.001).plan(600)
    injector = FaultInjector(params, 0.001)
    delivered = [injector.apply(k, 5.0) for k in range(600)]
    assert plan.dropped.tolist() == [value is None for value, _ in delivered]
    assert plan.nonfinite.tolist() == [k in (300, 410) for k in range(600)]
    for k, (value, counter) in enumerate(delivered):
        if value is not None:
            assert counter == k
            assert math.isnan(value) if plan.nonfinite[k] else value == 5.0 + 2.0 * (k * 0.001)
    assert 20 < plan.dropped.sum() < 160 and plan.dropped[100:200].all()
    for late in ({"delay": 2}, {"jitter": 1}, {"bursts": ((0.1, 0.2, 1.0),)}):
        with pytest.raises(ValueError, match="draw on the run"):
            FaultInjector(replace(params, **late), 0.001).plan(10)


def test_force_jump_is_the_largest_change_of_force_the_surface_makes_at_once():
    """A change of stiffness in time that does not keep the force multiplies it by the rise
    (the largest from one stiffness to the next: a fall multiplies it by less than 1);
    strips side by side by the stiffest over the softest; nothing else changes it."""
    from compliant.models import force_jump

    assert force_jump(SurfaceParams(k_en=100.0)) == 1.0
    assert force_jump(SurfaceParams(k_en=100.0, jump_time=5.0, jump_ratio=100.0)) == 100.0
    assert force_jump(SurfaceParams(k_en=100.0, jump_time=5.0, jump_ratio=0.01)) == 1.0
    kept = SurfaceParams(k_en=100.0, jump_time=5.0, jump_ratio=100.0, keep_force=True)
    assert force_jump(kept) == 1.0
    changes = ((5.0, 25.0), (2.0, 400.0))  # 100 -> 400 at 2 s (x4), -> 25 at 5 s
    assert force_jump(SurfaceParams(k_en=100.0, changes=changes)) == 4.0
    assert force_jump(SurfaceParams(k_en=100.0, changes=changes, keep_force=True)) == 1.0
    strips = ((0.0, 1.0, 1e3), (1.0, 2.0, 10.0))
    assert force_jump(SurfaceParams(k_en=100.0, strips=strips)) == 100.0
    assert force_jump(SurfaceParams(k_en=1e4, strips=strips, keep_force=True)) == 1e3
    assert force_jump(SurfaceParams(k_en=100.0, strips=strips, strip_width=0.01)) == 1.0
    loops = SurfaceParams(
        k_en=np.array([100.0, 10.0]),
        jump_time=1.0,
        jump_ratio=np.array([10.0, 0.5]),
        keep_force=np.array([False, False]),
    )
    np.testing.assert_array_equal(force_jump(loops), [10.0, 1.0])
