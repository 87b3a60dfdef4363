"""Fixed PI/PID and the adaptive PI (27), (31)."""

import numpy as np
import pytest
import scipy.signal

from compliant.control import PID, AdaptivePI, AdaptivePIParams, PIDParams

DT = 1e-3


def error_signal(n=3000, seed=2):
    rng = np.random.default_rng(seed)
    t = np.arange(n) * DT
    e = sum(a * np.sin(w * t + p) for a, w, p in rng.uniform([0, 1, 0], [3, 30, 6], (4, 3)))
    return e - e[0]


def test_pid_equals_scipy_tustin_of_its_transfer_function():
    k_p, k_i, k_d, w = 0.004, 0.1, 0.002, 100.0
    e = error_signal()
    pid = PID(PIDParams(DT, k_p, k_i, k_d, w))
    ours = np.array([pid.step(ei, 0.0) for ei in e])
    # k_p + k_i/s + k_d w s/(s + w) over a common denominator s (s + w)
    num = np.polyadd(np.polymul([k_p], [1, w, 0]), np.polyadd([k_i, k_i * w], [k_d * w, 0, 0]))
    b, a, _ = scipy.signal.cont2discrete((num, [1, w, 0]), DT, method="bilinear")
    np.testing.assert_allclose(ours, scipy.signal.lfilter(np.ravel(b), a, e), atol=1e-12)


def test_adaptive_pi_gain_law_27_and_control_law_31():
    p = AdaptivePIParams(DT, k_p0=0.004, k_i=0.1, alpha=1e-4)
    c = AdaptivePI(p)
    e = error_signal()
    x_f = np.array([c.step(ei, 0.0) for ei in e])
    integral = np.concatenate([[0.0], np.cumsum((e[1:] + e[:-1]) / 2 * DT)])
    np.testing.assert_allclose(x_f, (p.k_p0 + p.alpha * e**2) * e + p.k_i * integral, atol=1e-15)
    assert c.state.k_p == pytest.approx(p.k_p0 + p.alpha * e[-1] ** 2)


def test_adaptive_pi_without_adaptation_is_the_fixed_pi():
    e = error_signal()
    a = AdaptivePI(AdaptivePIParams(DT, 0.004, 0.1, 0.0))
    f = PID(PIDParams(DT, 0.004, 0.1))
    np.testing.assert_array_equal([a.step(x, 0.0) for x in e], [f.step(x, 0.0) for x in e])


def test_reset_restores_initial_or_given_state():
    c = AdaptivePI(AdaptivePIParams(DT, 0.004, 0.1, 1e-4))
    first = [c.step(10.0, f) for f in (0.0, 1.0, 2.0)]
    saved = c.state
    c.reset(saved)
    assert c.state == saved and c.state is not saved
    later = c.step(10.0, 3.0)
    c.reset(saved)
    assert c.step(10.0, 3.0) == later
    c.reset()
    assert [c.step(10.0, f) for f in (0.0, 1.0, 2.0)] == first


def test_a_nan_force_raises_a_clear_error():
    c = AdaptivePI(AdaptivePIParams(DT, 0.004, 0.1, 1e-4))
    c.step(10.0, 1.0)
    with pytest.raises(ValueError, match=r"force error F_r - F is not finite: nan"):
        c.step(10.0, float("nan"))
