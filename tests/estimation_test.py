"""The environment estimator: RLS against the least-squares problem it solves, and on
known surfaces with noise, bias, stiffness steps of 100x and no excitation."""

import math

import numpy as np
import pytest

from compliant.control.estimation import EnvironmentEstimator, EstimatorParams

DT = 1e-3


def press(k_e, t, *, x_e=0.0, amplitude=0.005, hz=2.0, depth=0.05):
    """A tool pressing ``depth`` into a spring, with a small sinusoidal excitation."""
    x = x_e + depth + amplitude * np.sin(2 * np.pi * hz * t)
    v = amplitude * 2 * np.pi * hz * np.cos(2 * np.pi * hz * t)
    return x, v, k_e * (x - x_e)


def run(est, F, x, v=None):
    v = np.zeros_like(x) if v is None else v
    return np.array([est.update(f, xi, vi) for f, xi, vi in zip(F, x, v, strict=True)])


@pytest.mark.parametrize("damping", [False, True])
def test_rls_is_the_forgetting_weighted_least_squares_solution(damping):
    rng = np.random.default_rng(1)
    p = EstimatorParams(lam=0.98, P0=1e6, k_e0=3.0, c_e0=0.5, x_0=0.2, damping=damping)
    est = EnvironmentEstimator(p)
    n = 300
    x = 0.2 + rng.normal(0, 0.01, n)
    v = rng.normal(0, 0.1, n)
    F = 50.0 * (x - 0.18) + 2.0 * v + rng.normal(0, 0.05, n) + 1.0
    run(est, F, x, v)
    assert est.state.updates == n - 1  # every sample but the first (no spread yet)
    x, v, F, m = x[1:], v[1:], F[1:], n - 1
    phi = np.column_stack([x - p.x_0, v, np.ones(m)] if damping else [x - p.x_0, np.ones(m)])
    w = p.lam ** np.arange(m - 1, -1, -1)
    theta0 = np.array([3.0, 0.5, 0.0] if damping else [3.0, 0.0])
    prior = p.lam**m / p.P0 * np.eye(len(theta0))  # the initial guess, forgotten as data
    A = prior + (phi * w[:, None]).T @ phi
    b = prior @ theta0 + (phi * w[:, None]).T @ F
    np.testing.assert_allclose(est.state.theta, np.linalg.solve(A, b), rtol=1e-9)


def test_a_known_surface_with_noise_and_bias():
    t = np.arange(2000) * DT
    x, _v, F = press(100.0, t, x_e=-0.3)
    rng = np.random.default_rng(2)
    bias = 0.5  # lb: absorbed by the offset, the stiffness unbiased
    F_meas = F + bias + rng.normal(0, 0.05, t.size)
    est = EnvironmentEstimator(EstimatorParams(lam=0.995, x_0=-0.3, k_e0=10.0))
    k = run(est, F_meas, x)
    s = est.state
    assert abs(s.k_e_hat - 100.0) < 1.0  # 1% after 2 s
    assert abs(s.k_e_hat - 100.0) < 4 * s.k_e_sigma  # its standard error is honest
    # x_e = x_0 - offset/k: a 0.5% error of k moves it by 0.5% of the depth (0.05 in)
    assert s.x_e_hat == pytest.approx(-0.3 - bias / 100.0, abs=5e-4)
    assert s.confidence > 0.9 and s.informed
    first = np.flatnonzero(np.abs(k - 100.0) < 5.0)[0] * DT
    assert first < 0.3  # within 5% in under 0.3 s from a guess 10 times too low


def test_encoder_noise_biases_the_estimate_little():
    t = np.arange(3000) * DT
    x, _v, F = press(100.0, t)
    rng = np.random.default_rng(3)
    x_meas = x + rng.normal(0, 2e-5, t.size)  # in: an encoder's noise, 1/250 of the excitation
    est = EnvironmentEstimator(EstimatorParams(lam=0.995, k_e0=10.0))
    run(est, F, x_meas)
    # errors in the regressor attenuate the slope by var(x)/(var(x) + var(noise)): 1e-4 here
    assert abs(est.state.k_e_hat - 100.0) < 0.5


@pytest.mark.parametrize("ratio", [100.0, 0.01])
def test_it_follows_a_force_continuous_stiffness_step_of_100x(ratio):
    t = np.arange(4000) * DT
    x = 0.05 + 5e-4 * np.sin(2 * np.pi * 2 * t)  # the tool's small motion about its press
    jump = 2000  # the surface's keep_force change: the new material begins at the tool
    x_e = np.where(t < t[jump], 0.0, x[jump] - (x[jump] - 0.0) / ratio)
    k = np.where(t < t[jump], 100.0, 100.0 * ratio)
    F = k * (x - x_e)
    est = EnvironmentEstimator(EstimatorParams(lam=0.995, k_e0=10.0, x_min=1e-6))
    k_hat = run(est, F, x)
    good = np.abs(k_hat / k - 1.0) < 0.02
    settled = jump + np.flatnonzero(good[jump:])[0]
    # the old samples keep a share lam^N of the weight: within eps after N samples with
    # lam^N |k_old/k_new - 1| = eps (the docstring's rule), 778 and 1700 samples here
    predicted = math.log(0.02 / abs(1.0 / ratio - 1.0)) / math.log(0.995)
    assert 0.9 * predicted < settled - jump < 1.15 * predicted
    assert np.all(good[settled:])  # and stays there
    # x_e = x_0 - offset/k: k's relative error moves it by that share of the depth
    depth, k_error = x[-1] - x_e[-1], abs(k_hat[-1] / k[-1] - 1.0)
    assert abs(est.state.x_e_hat - x_e[-1]) <= 1.5 * k_error * abs(depth) + 1e-9


def test_without_excitation_it_freezes_and_says_so():
    est = EnvironmentEstimator(EstimatorParams(lam=0.99, k_e0=10.0, x_min=1e-6))
    t = np.arange(1000) * DT
    x, _v, F = press(100.0, t)
    run(est, F, x)
    assert est.state.informed and abs(est.state.k_e_hat - 100.0) < 1e-3
    drift = np.linspace(0.0, 0.3, 5000)  # at rest, the force reading drifts (a warming sensor)
    run(est, F[-1] + drift, np.full(5000, x[-1]))
    s = est.state
    assert not s.informed  # it says so
    assert abs(s.k_e_hat - 100.0) < 1.0  # the drift is not taken for a stiffness
    frozen_P = s.P.copy()
    run(est, F[-1] + 0.3 + drift, np.full(5000, x[-1]))
    np.testing.assert_array_equal(s.P, frozen_P)  # no covariance wind-up while frozen
    assert s.k_e_hat == est.state.k_e_hat


def test_out_of_contact_it_learns_nothing():
    est = EnvironmentEstimator(EstimatorParams(F_min=0.1))
    t = np.arange(500) * DT
    x = -0.1 + 0.01 * np.sin(2 * np.pi * 2 * t)
    run(est, np.zeros_like(t), x)  # moving in free space: F = 0
    assert est.state.updates == 0 and not est.state.informed
    assert est.state.k_e_hat == 1.0  # the initial guess, untouched


def test_it_estimates_the_damping_where_asked():
    t = np.arange(3000) * DT
    x, v, F = press(100.0, t, hz=3.0)
    F = F + 2.0 * v  # lb s/in
    est = EnvironmentEstimator(EstimatorParams(lam=0.995, k_e0=10.0, damping=True))
    run(est, F, x, v)
    assert est.state.k_e_hat == pytest.approx(100.0, rel=1e-4)
    assert est.state.c_e_hat == pytest.approx(2.0, rel=1e-3)


def test_bad_inputs_and_parameters_are_refused_by_name():
    est = EnvironmentEstimator(EstimatorParams())
    with pytest.raises(ValueError, match="position x"):
        est.update(1.0, math.nan)
    with pytest.raises(ValueError, match="lam must be <= 1"):
        EstimatorParams(lam=1.5)
    with pytest.raises(ValueError, match="x_min"):
        EstimatorParams(x_min=0.0)


def test_a_force_below_the_threshold_that_rises_with_the_position_is_a_contact():
    """Under ``F_min`` the estimate learns only from a force that moves with the position
    for ``excitation_samples`` samples in a row: a noise-free soft contact does; sensor
    noise on free space (the tool moving) does not, nor a force that moves against it."""
    p = EstimatorParams(lam=0.995, k_e0=1e3, P0=1e6, F_min=0.1)
    x = 1e-4 * np.arange(400)  # in, moving in
    est = EnvironmentEstimator(p)
    informed = [(est.update(2.0 * xi, xi), est.state.informed)[1] for xi in x]  # 2 lb/in
    assert 2.0 * x[-1] < p.F_min and sum(informed) == len(x) - p.excitation_samples
    assert est.state.k_e_hat == pytest.approx(2.0, rel=0.01)  # the prior (1e3) forgotten
    noise = np.random.default_rng(1).normal(0.0, 0.02, len(x))  # F_min is 5 of its sigmas
    for F in (noise, 0.09 - 2.0 * x * 0.1):  # free space; a force falling as x rises
        est.reset()
        pairs = zip(F, x, strict=True)
        assert not any((est.update(Fi, xi), est.state.informed)[1] for Fi, xi in pairs)
        assert est.state.k_e_hat == p.k_e0


@pytest.mark.parametrize("ratio", [100.0, 0.01])
def test_a_force_the_model_cannot_explain_resets_the_covariance(ratio):
    """A tool sliding onto a material ``ratio`` times as stiff at the same depth: the force
    jumps within a sample (not force-continuous). With ``reset_ratio = 1`` a rise of 100x
    (990 lb against the 10 predicted) is no longer averaged with the old samples: the
    estimate is within 2% of the new stiffness in a few samples, not after the forgetting's
    900 or so; a fall to 1/100 (the force drops by 99%, less than the prediction) is left to the
    forgetting, as is a force-continuous step (the test above, with the reset on)."""
    t = np.arange(3000) * DT
    x = 0.1 + 0.005 * np.sin(2 * np.pi * 2 * t)
    jump = 2000
    k = np.where(t < t[jump], 100.0, 100.0 * ratio)
    F = k * x  # the surface at 0 for both materials
    rng = np.random.default_rng(7)
    F_meas = F + rng.normal(0, 0.05, t.size)
    resetting = EnvironmentEstimator(EstimatorParams(lam=0.995, k_e0=10.0, reset_ratio=1.0))
    k_hat = run(resetting, F_meas, x)
    plain = run(EnvironmentEstimator(EstimatorParams(lam=0.995, k_e0=10.0)), F_meas, x)
    assert np.all(np.abs(k_hat[1000:jump] / 100.0 - 1.0) < 0.02)  # before: the same surface
    if ratio > 1.0:
        assert resetting.state.resets == 1  # at the jump only, never on the noise
        assert np.all(np.abs(k_hat[jump + 10 :] / k[-1] - 1.0) < 0.02)
        late = np.flatnonzero(np.abs(plain / k - 1.0) >= 0.02)[-1] - jump
        assert late > 500  # without: the old samples' weight, forgotten over 911 samples
    else:
        assert resetting.state.resets == 0
        np.testing.assert_array_equal(k_hat, plain)


def test_no_reset_on_a_force_continuous_step():
    t = np.arange(4000) * DT
    x = 0.05 + 5e-4 * np.sin(2 * np.pi * 2 * t)
    jump = 2000
    x_e = np.where(t < t[jump], 0.0, x[jump] - x[jump] / 100.0)
    F = np.where(t < t[jump], 100.0, 1e4) * (x - x_e)
    est = EnvironmentEstimator(EstimatorParams(lam=0.995, k_e0=10.0, reset_ratio=1.0))
    run(est, F, x)
    assert est.state.resets == 0


@pytest.mark.parametrize("reset_ratio", [1.0, math.inf])
def test_noise_off_the_surface_the_model_knows_is_no_contact(reset_ratio):
    """A tool lifted off a 1e4 lb/in surface the estimate knows (0.003 in off it), the
    sensor reading 0.05 lb of noise: one sample in 40 is above the contact threshold F_min
    = 0.1 lb. Taken as contact, those samples dragged the stiffness to 400 lb/in within a
    few (a known model predicting -30 lb, an apparent contradiction that reset it, then
    data that say F = 0 everywhere). Where the model puts the tool off the surface, a force
    counts as contact from twice F_min: the estimate keeps what it knew, no reset. A real
    contact closer than the model says (0.5 lb) is still one, and resets it; a force that
    rises with the tool coming back, below F_min, is a contact but no contradiction (judged
    against none where the model predicts less: against its -30 lb, any force was one)."""
    rng = np.random.default_rng(3)
    t = np.arange(2000) * DT
    x, v, F = press(1e4, t, depth=0.001, amplitude=5e-4)
    est = EnvironmentEstimator(EstimatorParams(lam=0.995, k_e0=1e3, reset_ratio=reset_ratio))
    run(est, F + rng.normal(0, 0.05, t.size), x, v)
    known = est.state.k_e_hat
    assert abs(known / 1e4 - 1.0) < 0.01
    off = -0.003 + 1e-4 * np.sin(2 * np.pi * 5 * t)  # off the surface, moving
    noise = rng.normal(0, 0.05, t.size)
    assert np.sum(noise > 0.1) > 20  # beyond F_min: what a single-sample test takes for contact
    run(est, noise, off, np.gradient(off, DT))
    assert est.state.k_e_hat == known and est.state.resets == 0
    for i in range(30):  # coming back: a force that rises with the position, below F_min
        est.update(0.002 * i, off[-1] + 1e-5 * i, 0.01)
    assert est.state.resets == 0  # a contact, but no contradiction: less than F_min
    if reset_ratio < math.inf:  # the surface 0.0035 in closer: 0.5 lb where -30 was predicted
        est.update(0.5, off[-1], 0.0)
        assert est.state.resets == 1
