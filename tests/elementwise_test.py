"""Every compensator runs elementwise on numpy arrays exactly as it runs on scalars."""

import numpy as np
import pytest

from compliant.control.registry import COMPENSATORS

DT = 1e-3
PARAMS = {
    "pi": dict(k_p=0.004, k_i=0.1),
    "pid": dict(k_p=0.004, k_i=0.1, k_d=0.001),
    "adaptive-pi": dict(k_p0=0.004, k_i=0.1, alpha=1e-4),
    "adaptive-pid": dict(
        alpha1=50.0,
        alpha2=0.1,
        beta1=0.05,
        beta2=1e-3,
        gamma1=0.01,
        gamma2=1e-4,
        k_p0=0.005,
        k_d0=0.005,
    ),
    "adaptive-pid-velocity": dict(
        w_p=0.5,
        w_v=1.0,
        alpha1=50.0,
        alpha2=0.1,
        beta1=0.05,
        beta2=1e-3,
        lambda1=100.0,
        lambda2=1.0,
        sigma1=0.01,
        sigma2=0.01,
        sigma3=0.01,
        k_v0=0.5,
    ),
    "lag": dict(k_d=0.05, k_s=1.0),
    "damping": dict(k_d=0.5),
    "lag-feedforward": dict(k_d=0.05, k_s=1.0, alpha=0.002, beta=0.01),
    "impedance": dict(m=0.01, d=0.5, k=20.0),
    "stability-beta": dict(
        k_d=0.05, k_s=1.0, alpha=0.002, beta0=0.0099, gamma=0.012, tau=5.0, F_m=10.0
    ),
    "mrac": dict(
        tau_m=0.2,
        k_m=50.0,
        k_d=0.05,
        k_s=1.0,
        alpha0=1e-5,
        beta0=1e-5,
        gamma1=1e-7,
        lambda1=1e-3,
        sigma1=1e-4,
        sigma2=1e-4,
        gamma2=1e-8,
        lambda2=1e-5,
    ),
}
# a parameter to vary across the batch, per compensator
VARIED = {
    "pi": "k_i",
    "pid": "k_d",
    "adaptive-pi": "alpha",
    "adaptive-pid": "beta1",
    "adaptive-pid-velocity": "sigma1",
    "lag": "k_s",
    "damping": "k_d",
    "lag-feedforward": "beta",
    "impedance": "k",
    "stability-beta": "gamma",
    "mrac": "lambda1",
}
BATCH, STEPS = 5, 400


def test_every_registered_compensator_is_covered():
    assert set(PARAMS) == set(COMPENSATORS) == set(VARIED)


def inputs(names, rng):
    scale = {"F_r": 10.0, "F": 10.0, "v": 0.1, "x_r": 0.2}
    return {n: scale[n] * (1 + 0.3 * rng.standard_normal((STEPS, BATCH))) for n in names}


@pytest.mark.parametrize("name", sorted(PARAMS))
def test_array_inputs_match_scalar_runs(name):
    entry = COMPENSATORS[name]
    rng = np.random.default_rng(7)
    inp = inputs(entry.compensator.inputs, rng)
    factor = np.linspace(0.5, 1.5, BATCH)
    varied = VARIED[name]
    batch = entry.build(dt=DT, **{**PARAMS[name], varied: PARAMS[name][varied] * factor})
    singles = [
        entry.build(dt=DT, **{**PARAMS[name], varied: PARAMS[name][varied] * f}) for f in factor
    ]
    for k in range(STEPS):
        args = [inp[n][k] for n in entry.compensator.inputs]
        out = batch.step(*args)
        assert isinstance(out, np.ndarray) and out.shape == (BATCH,)
        expected = [c.step(*(float(a[i]) for a in args)) for i, c in enumerate(singles)]
        np.testing.assert_allclose(out, expected, rtol=1e-12, atol=1e-15)
    for signal in entry.compensator.signal_names:
        np.testing.assert_allclose(
            batch.signals[signal], [c.signals[signal] for c in singles], rtol=1e-12, atol=1e-15
        )
