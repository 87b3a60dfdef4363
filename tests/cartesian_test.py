"""Section 2's decoupling: one compensator per task axis."""

import numpy as np
import pytest

from compliant.control import (
    AdaptivePI,
    AdaptivePIParams,
    Lag,
    LagParams,
    MRACompliance,
    MRACParams,
)
from compliant.control.cartesian import CartesianCompliance
from compliant.control.registry import COMPENSATORS

DT = 1e-3


def test_each_axis_runs_its_own_compensator_with_its_own_sign():
    pi = AdaptivePI(AdaptivePIParams(DT, 0.004, 0.1, 1e-4))
    lag = Lag(LagParams(DT, 0.05, 1.0))
    mrac = MRACompliance(MRACParams(dt=DT, **COMPENSATORS["mrac"].example))
    cart = CartesianCompliance({"z": mrac, "x": pi, "y": lag})
    twins = (AdaptivePI(pi.params), Lag(lag.params), MRACompliance(mrac.params))
    rng = np.random.default_rng(3)
    for _ in range(50):
        F = rng.uniform(0, 20, 3)
        X_r = np.array([1.0, 2.0, 3.2])
        X_c = cart.step(F, X_r, F_r=np.array([10.0, 0.0, 0.0]), X_e=np.array([0.0, 0.0, 3.0]))
        x_f = [twins[0].step(10.0, F[0]), -twins[1].step(F[1]), -twins[2].step(F[2], 3.2 - 3.0)]
        np.testing.assert_array_equal(X_c, X_r + np.array(x_f))
    assert set(cart.signals) >= {"x.k_p", "y.x_f", "z.beta"}


def test_unselected_axes_follow_their_reference():
    cart = CartesianCompliance({"y": Lag(LagParams(DT, 0.05, 1.0))})
    assert cart.selection == (False, True, False)
    X_c = cart.step(np.array([5.0, 5.0, 5.0]), np.array([1.0, 2.0, 3.0]))
    assert X_c[0] == 1.0 and X_c[2] == 3.0 and X_c[1] < 2.0


def test_bad_selections_are_refused():
    with pytest.raises(ValueError, match="axes must be some of"):
        CartesianCompliance({"w": Lag(LagParams(DT, 0.05, 1.0))})
    with pytest.raises(ValueError, match="axes must be some of"):
        CartesianCompliance({})
    cart = CartesianCompliance({"x": AdaptivePI(AdaptivePIParams(DT, 0.004, 0.1, 1e-4))})
    with pytest.raises(ValueError, match="the x axis needs F_r"):
        cart.step(np.zeros(3), np.zeros(3))


def test_an_avoidance_axis_keeps_the_admittance_sign():
    from compliant.control import PID, PIDParams
    from compliant.control.shaping import CollisionAvoidance

    cart = CartesianCompliance({"y": CollisionAvoidance(PID(PIDParams(DT, 0.5, 0.0)), F_T=5.0)})
    X_c = cart.step(np.array([0.0, 8.0, 0.0]), np.zeros(3))
    assert X_c[1] == pytest.approx(0.5 * (5.0 - 8.0))  # x_c = x_r + x_f: away from the object


def test_arrays_of_loops_step_as_each_loop_alone():
    """Inputs of shape (3, n), n independent loops: each loop's command is the one it has
    stepped alone (one loop's inputs are handed to the laws as floats, n loops' as
    arrays)."""
    rng = np.random.default_rng(5)
    n = 4
    batch = CartesianCompliance({"y": AdaptivePI(AdaptivePIParams(DT, 0.004, 0.1, 1e-4))})
    alone = [
        CartesianCompliance({"y": AdaptivePI(AdaptivePIParams(DT, 0.004, 0.1, 1e-4))})
        for _ in range(n)
    ]
    F_r = np.tile([[0.0], [10.0], [0.0]], (1, n))
    for _ in range(30):
        F, X_r = rng.uniform(0, 20, (3, n)), rng.uniform(-1, 1, (3, n))
        X_c = batch.step(F, X_r, F_r=F_r)
        assert X_c.shape == (3, n)
        for i, c in enumerate(alone):
            np.testing.assert_array_equal(X_c[:, i], c.step(F[:, i], X_r[:, i], F_r=F_r[:, i]))
