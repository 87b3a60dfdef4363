"""The batch engine against the scalar loop, loop by loop, on random parameter sets."""

import numpy as np
import pytest

from compliant.control import (
    AdaptivePI,
    AdaptivePIParams,
    MRACompliance,
    MRACParams,
    Supervisor,
    SupervisorParams,
)
from compliant.control.registry import COMPENSATORS
from compliant.models import (
    ForceSensor,
    ForceSensorParams,
    ServoAxis,
    ServoAxisParams,
    Surface,
    SurfaceParams,
)
from compliant.sim import simulate
from compliant.sim.batch import simulate_batch, stack_params

DT, N, SAMPLES = 1e-3, 16, 3001


def random_loops(seed):
    rng = np.random.default_rng(seed)
    k_en = 10 ** rng.uniform(1, 3, N)
    c_e = np.where(rng.random(N) < 0.5, 10.0, 0.0)
    t_change = rng.uniform(0.5, 2.5, N)
    k_after = k_en * rng.uniform(0.25, 4.0, N)
    b = rng.uniform(20, 60, N)
    servo = [ServoAxisParams.from_ab(10.0, float(bi), 1e4) for bi in b]
    surfaces = [
        SurfaceParams(x_e=0.0, k_en=float(k), c_e=float(c), changes=((float(tc), float(ka)),))
        for k, c, tc, ka in zip(k_en, c_e, t_change, k_after, strict=True)
    ]
    t = np.arange(SAMPLES) * DT
    k_e = np.stack([Surface(s).stiffness(t) for s in surfaces], axis=1)
    plant = ServoAxis(stack_params(servo), Surface(stack_params(surfaces, ("x_e", "c_e"))), DT)
    return rng, servo, surfaces, (plant, k_e)


def scalar_run(compensator, servo, surface, x_r, F_r, sensor=None):
    axis = ServoAxis(servo, Surface(surface), DT)
    return simulate(
        compensator,
        axis,
        ForceSensor(sensor or ForceSensorParams(), DT),
        x_r=x_r,
        F_r=F_r,
        F_target=0.0 if F_r is None else None,
    )


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_adaptive_pi_batch_equals_scalar_runs(seed):
    rng, servo, surfaces, plant = random_loops(seed)
    k_p0, k_i = rng.uniform(0.002, 0.006, N), rng.uniform(0.02, 0.1, N)
    alpha = rng.uniform(0.0, 2e-4, N)
    t = np.arange(SAMPLES) * DT
    F_r = np.where(t < 1, 5 * (1 - np.cos(np.pi * t)), 10.0)
    batch = simulate_batch(
        AdaptivePI(AdaptivePIParams(DT, k_p0, k_i, alpha)),
        plant[0],
        None,
        k_e=plant[1],
        x_r=np.full((SAMPLES, N), 0.2),
        F_r=np.repeat(F_r[:, None], N, 1),
    )
    for i in range(N):
        pi = AdaptivePI(AdaptivePIParams(DT, float(k_p0[i]), float(k_i[i]), float(alpha[i])))
        r = scalar_run(pi, servo[i], surfaces[i], np.full(SAMPLES, 0.2), F_r)
        np.testing.assert_allclose(batch["F"][:, i], r["F"], rtol=0, atol=1e-9)
        np.testing.assert_allclose(batch["k_p"][:, i], r["k_p"], rtol=0, atol=1e-9)


def test_mrac_batch_equals_scalar_runs():
    rng, servo, surfaces, plant = random_loops(4)
    base = COMPENSATORS["mrac"].example
    lam = base["lambda1"] * rng.uniform(0.5, 1.5, N)
    batch = simulate_batch(
        MRACompliance(MRACParams(dt=DT, **{**base, "lambda1": lam})),
        plant[0],
        None,
        k_e=plant[1],
        x_r=np.full((SAMPLES, N), 0.2),
    )
    for i in range(N):
        mrac = MRACompliance(MRACParams(dt=DT, **{**base, "lambda1": float(lam[i])}))
        r = scalar_run(mrac, servo[i], surfaces[i], np.full(SAMPLES, 0.2), None)
        np.testing.assert_allclose(batch["F"][:, i], r["F"], rtol=0, atol=1e-9)
        np.testing.assert_allclose(batch["beta"][:, i], r["beta"], rtol=0, atol=1e-12)


def test_batch_refuses_what_it_cannot_run():
    _, _, _, (plant, k_e) = random_loops(5)
    pi = AdaptivePI(AdaptivePIParams(DT, 0.004, 0.1, 1e-4))
    with pytest.raises(ValueError, match="give F_r"):
        simulate_batch(pi, plant, None, k_e=k_e, x_r=np.zeros((SAMPLES, N)))
    supervised = Supervisor(pi, SupervisorParams(x_f_max=1.0))
    with pytest.raises(TypeError, match="unsupervised"):
        simulate_batch(supervised, plant, None, k_e=k_e, x_r=np.zeros((SAMPLES, N)))


def test_sensor_noise_bias_filter_and_delay_match_the_scalar_sensor():
    rng, servo, surfaces, plant = random_loops(6)
    sensors = [
        ForceSensorParams(
            noise_std=float(rng.uniform(0, 0.2)),
            bias=float(rng.uniform(-0.5, 0.5)),
            omega_c=float(rng.choice([0.0, 200.0])),
            seed=int(i),
            delay=int(rng.integers(0, 4)),
        )
        for i in range(N)
    ]
    batch_sensor = ForceSensor(stack_params(sensors), DT)
    k_p0 = rng.uniform(0.002, 0.006, N)
    t = np.arange(SAMPLES) * DT
    F_r = np.where(t < 1, 5 * (1 - np.cos(np.pi * t)), 10.0)
    batch = simulate_batch(
        AdaptivePI(AdaptivePIParams(DT, k_p0, 0.05, 1e-4)),
        plant[0],
        batch_sensor,
        k_e=plant[1],
        x_r=np.full((SAMPLES, N), 0.2),
        F_r=np.repeat(F_r[:, None], N, 1),
    )
    for i in range(N):
        pi = AdaptivePI(AdaptivePIParams(DT, float(k_p0[i]), 0.05, 1e-4))
        r = scalar_run(pi, servo[i], surfaces[i], np.full(SAMPLES, 0.2), F_r, sensors[i])
        np.testing.assert_allclose(batch["F"][:, i], r["F"], rtol=0, atol=1e-9)
        np.testing.assert_allclose(batch["x_f"][:, i], r["x_f"], rtol=0, atol=1e-9)


def test_a_force_continuous_stiffness_change_matches_the_scalar_loop():
    """keep_force (the force continuous at the change, 100 -> 10,000 or 100 -> 1 lb/in):
    the batch steps the scalar surface model, so it cannot drift from it."""
    servo = ServoAxisParams.from_ab(10.0, 25.0, 1e4)
    surfaces = [
        SurfaceParams(k_en=100.0, changes=((2.0, k),), keep_force=keep)
        for k in (1e4, 1.0)
        for keep in (True, False)
    ]
    n = len(surfaces)
    t = np.arange(SAMPLES) * DT
    k_e = np.stack([Surface(s).stiffness(t) for s in surfaces], axis=1)
    keep = stack_params(surfaces, ("x_e", "c_e", "keep_force"))
    axis = ServoAxis(stack_params([servo] * n), Surface(keep), DT)
    F_r = np.where(t < 1, 5 * (1 - np.cos(np.pi * t)), 10.0)
    pi = AdaptivePIParams(DT, 0.002, 0.01, 1e-4)  # slow enough to be stable at 10,000 lb/in
    batch = simulate_batch(
        AdaptivePI(pi),
        axis,
        None,
        k_e=k_e,
        x_r=np.full((SAMPLES, n), 0.2),
        F_r=np.repeat(F_r[:, None], n, 1),
    )
    for i in range(n):
        r = scalar_run(AdaptivePI(pi), servo, surfaces[i], np.full(SAMPLES, 0.2), F_r)
        np.testing.assert_allclose(batch["F"][:, i], r["F"], rtol=0, atol=1e-9)
    before, after = batch["F"][1999], batch["F"][2000]
    assert abs(after[0] - before[0]) < 0.05 and abs(after[1] - before[1]) > 5.0  # kept / jumped
