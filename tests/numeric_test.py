import math
from dataclasses import dataclass

import numpy as np
import pytest

from compliant._numeric import (
    NonFiniteInputError,
    check_params,
    first_order_coefficients,
    lowpass_coefficients,
    require_finite,
    table,
)


@dataclass
class Demo:
    a: float
    b: float = 1.0
    label: str = "x"

    def __post_init__(self):
        check_params(self, positive=("a",), nonnegative=("b",))


def test_check_params_names_the_field_and_rule():
    with pytest.raises(ValueError, match=r"Demo\.a must be > 0"):
        Demo(a=0.0)
    with pytest.raises(ValueError, match=r"Demo\.b must be >= 0"):
        Demo(a=1.0, b=-1.0)
    with pytest.raises(ValueError, match=r"Demo\.b must be finite"):
        Demo(a=1.0, b=float("nan"))
    with pytest.raises(TypeError, match=r"Demo\.a must be a number"):
        Demo(a="1")
    with pytest.raises(TypeError, match=r"Demo\.a must be a number"):
        Demo(a=True)


def test_check_params_accepts_arrays_elementwise():
    Demo(a=np.array([1.0, 2.0]), b=np.array([0.0, 3.0]))
    with pytest.raises(ValueError, match=r"Demo\.a must be > 0"):
        Demo(a=np.array([1.0, -2.0]))


@pytest.mark.parametrize("value", [float("nan"), float("inf"), np.array([1.0, np.nan])])
def test_require_finite_rejects(value):
    with pytest.raises(NonFiniteInputError, match="F is not finite"):
        require_finite(value, "F")


def test_require_finite_accepts():
    require_finite(1.5, "F")
    require_finite(np.array([1.0, 2.0]), "F")
    require_finite(np.float64(3.0), "F")


def test_lowpass_is_trapezoidal_rule_of_its_ode():
    omega, dt = 50.0, 1e-3
    c, g = lowpass_coefficients(omega, dt)
    assert c + 2 * g == pytest.approx(1.0)
    # y' = omega (u - y) by the trapezoidal rule gives the same recursion
    y_prev, u_prev, u = 0.3, 1.0, 2.0
    y = c * y_prev + g * (u + u_prev)
    assert y - y_prev == pytest.approx(dt / 2 * omega * ((u - y) + (u_prev - y_prev)))


def test_first_order_static_gain_and_pure_spring():
    c, g0, g1 = first_order_coefficients(0.05, 2.0, 1e-3)
    assert (g0 + g1) / (1 - c) == pytest.approx(0.5)
    assert first_order_coefficients(0.0, 4.0, 1e-3) == (0.0, 0.25, 0.0)


def test_a_loops_record_becomes_the_array_numpy_makes_of_it():
    rng = np.random.default_rng(3)
    rows = [tuple(rng.normal(size=6).tolist()) for _ in range(101)]
    rows[7] = (*rows[7][:5], math.nan)  # a dropped sample's F_meas
    rows[9] = (np.float64(1.5), 2, -0.0, math.inf, 1e-310, 3.0)  # mixed number types
    assert np.array_equal(table(rows, 6), np.array(rows, dtype=float), equal_nan=True)
    single = rng.normal(size=11).tolist()  # one signal: attrgetter's values, not tuples
    assert np.array_equal(table(single, 1), np.array(single).reshape(11, 1))
    assert table([], 6).shape == (0, 6)
