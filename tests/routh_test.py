"""Routh-Hurwitz against numerical roots, and its special cases."""

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from compliant.analysis import routh

AXIS_BAND = 1e-6  # numerical roots this close to the imaginary axis are "on" it


def polynomials(elements):
    return st.integers(2, 6).flatmap(
        lambda n: st.lists(elements, min_size=n + 1, max_size=n + 1).filter(lambda c: c[0] != 0)
    )


def check_against_roots(coeffs):
    verdict = routh(coeffs)
    real = np.real(np.roots(np.asarray(coeffs, dtype=float)))
    if verdict.stable:  # numerical roots of a barely stable polynomial may sit on the axis
        assert np.max(real) < AXIS_BAND, (coeffs, real)
    else:
        assert np.max(real) > -AXIS_BAND, (coeffs, real)
    if not verdict.special:
        assume(np.all(np.abs(real) > AXIS_BAND))
        assert verdict.rhp == int(np.sum(real > 0)), (coeffs, real)
    return verdict


@settings(max_examples=6000, deadline=None)
@given(polynomials(st.integers(-4, 4)))
def test_verdict_matches_roots_on_small_integer_polynomials(coeffs):
    """Small integers make exact zeros in the array: the special cases come up often."""
    check_against_roots(coeffs)


@settings(max_examples=4000, deadline=None)
@given(polynomials(st.floats(-100, 100, allow_nan=False).filter(lambda x: abs(x) > 1e-3)))
def test_verdict_matches_roots_on_real_polynomials(coeffs):
    check_against_roots(coeffs)


@settings(max_examples=500, deadline=None)
@given(st.lists(st.floats(0.05, 20.0), min_size=2, max_size=6))
def test_products_of_left_half_plane_factors_are_stable(rates):
    """A polynomial built from roots with negative real parts is always declared stable."""
    coeffs = np.poly([-r for r in rates])
    assert routh(coeffs).stable


@pytest.mark.parametrize(
    ("coeffs", "rhp", "special"),
    [
        ([1, 1, 2, 2, 3], 2, ("epsilon",)),  # zero first element, non-zero row
        (np.poly([1j, -1j, -1, -2]).real, 0, ("zero-row",)),  # (s^2 + 1)(s + 1)(s + 2)
        (np.poly([1, -1, 1j, -1j, -2]).real, 1, ("zero-row",)),  # (s^4 - 1)(s + 2)
        ([1, 3, -1, -3], 1, ()),  # (s^2 - 1)(s + 3): a sign change
        ([1, 2, 3, 0], 0, ("zero-constant",)),  # a root at s = 0
        ([-1, -2, -3, -1], 0, ()),  # a negative leading coefficient is normalised
    ],
)
def test_special_cases(coeffs, rhp, special):
    verdict = routh(coeffs)
    assert verdict.rhp == rhp
    assert set(special) <= set(verdict.special)
    assert verdict.stable is (not special and rhp == 0)


@pytest.mark.parametrize(
    ("coeffs", "message"),
    [
        ([3.0], "degree >= 1"),
        ([0.0, 0.0, 2.0], "degree >= 1"),
        ([1.0, float("nan"), 1.0], "finite"),
        ([1.0, float("inf")], "finite"),
        (["a", 1.0], "finite"),
    ],
)
def test_bad_polynomials_are_refused(coeffs, message):
    with pytest.raises(ValueError, match=message):
        routh(coeffs)
