"""The Routh-Hurwitz criterion, with its two special cases, in exact rational arithmetic.

The python-control and scipy libraries give numerical roots but no Routh array, and the
paper's conditions are Routh conditions; so this one is written here. The array is built
with :class:`fractions.Fraction` from the (exactly converted) coefficients, so that a zero
in the first column or a row of zeros is found exactly, never guessed from round-off.

- A zero first element in an otherwise non-zero row is replaced by a small positive
  ``epsilon`` (the epsilon method) and the signs are read in the limit.
- A row of zeros means roots symmetric about the origin: the row is replaced by the
  derivative of the auxiliary polynomial formed from the row above.

Either special case means the polynomial is not Hurwitz (some root is on or right of the
imaginary axis); the sign changes in the first column still count the roots in the open
right half-plane.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

__all__ = ["RouthResult", "routh", "routh_array"]

_EPSILON = Fraction(1, 10**40)


@dataclass(frozen=True)
class RouthResult:
    """The verdict of the Routh-Hurwitz test.

    ``stable``: every root in the open left half-plane. ``rhp``: roots in the open right
    half-plane (sign changes in the first column). ``special``: the special cases met,
    ``"epsilon"`` and/or ``"zero-row"`` (also ``"zero-constant"``: a root at ``s = 0``).
    ``first_column``: the first column as floats (an ``epsilon`` entry shows as ~1e-40
    times the row's scale, and the entries after it as ~1e40).
    """

    stable: bool
    rhp: int
    special: tuple[str, ...]
    first_column: tuple[float, ...]


def _coefficients(coeffs: Sequence[float] | np.ndarray) -> list[Fraction]:
    values = np.atleast_1d(np.asarray(coeffs, dtype=object))
    if values.ndim != 1:
        raise ValueError("polynomial coefficients must be a 1-D sequence, highest power first")
    try:
        out = [Fraction(v) if isinstance(v, int | Fraction) else Fraction(float(v)) for v in values]
    except (TypeError, ValueError, OverflowError):
        raise ValueError(
            f"polynomial coefficients must be finite numbers, got {coeffs!r}"
        ) from None
    while out and out[0] == 0:
        out.pop(0)
    if len(out) < 2:
        raise ValueError(f"polynomial must have degree >= 1, got coefficients {coeffs!r}")
    if out[0] < 0:
        out = [-c for c in out]
    return out


def routh_array(
    coeffs: Sequence[float] | np.ndarray,
) -> tuple[list[list[Fraction]], tuple[str, ...]]:
    """The Routh array of ``coeffs`` (highest power first) and the special cases met.

    >>> rows, special = routh_array([1, 2, 3, 4])   # s^3 + 2 s^2 + 3 s + 4
    >>> [float(r[0]) for r in rows], special
    ([1.0, 2.0, 1.0, 4.0], ())
    """
    c = _coefficients(coeffs)
    n = len(c) - 1
    width = n // 2 + 1
    rows = [
        c[0::2] + [Fraction(0)] * (width - len(c[0::2])),
        c[1::2] + [Fraction(0)] * (width - len(c[1::2])),
    ]
    special: list[str] = []
    if c[-1] == 0:
        special.append("zero-constant")
    for i in range(2, n + 1):
        above, top = rows[i - 1], rows[i - 2]
        if all(v == 0 for v in above):
            # auxiliary polynomial from `top`, of degree n - i + 2, in even steps
            degree = n - i + 2
            above = [top[j] * (degree - 2 * j) for j in range(width)]
            rows[i - 1] = above
            special.append("zero-row")
        if above[0] == 0:
            scale = max(abs(v) for v in above + top) or Fraction(1)
            above = [scale * _EPSILON, *above[1:]]
            rows[i - 1] = above
            special.append("epsilon")
        row = [(above[0] * top[j + 1] - top[0] * above[j + 1]) / above[0] for j in range(width - 1)]
        rows.append([*row, Fraction(0)])
    return rows, tuple(dict.fromkeys(special))


def routh(coeffs: Sequence[float] | np.ndarray) -> RouthResult:
    """Routh-Hurwitz verdict for the polynomial ``coeffs`` (highest power first).

    >>> routh([1, 10, 141, 1000]).stable     # paper-6.1's loop at k_e = 100, roughly
    True
    >>> r = routh([1, 1, 2, 2, 3])            # s^4 + s^3 + 2 s^2 + 2 s + 3: epsilon case
    >>> r.stable, r.rhp, r.special
    (False, 2, ('epsilon',))
    """
    rows, special = routh_array(coeffs)
    column = [r[0] for r in rows]
    signs = [1 if v > 0 else -1 for v in column if v != 0]
    rhp = sum(1 for x, y in itertools.pairwise(signs) if x != y)
    stable = not special and all(v > 0 for v in column)
    return RouthResult(stable, rhp, special, tuple(float(v) for v in column))
