"""Shared numeric helpers: parameter validation, finiteness checks, Tustin coefficients.

Everything here works on Python floats and, elementwise, on numpy arrays, so that a
parameter object may hold one loop's numbers or a whole batch's; the laws and models
also run on JAX arrays while :mod:`compliant.sim.compiled` traces them (:func:`namespace`).
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable
from dataclasses import fields
from typing import Any

import numpy as np

__all__ = [
    "NonFiniteError",
    "NonFiniteInputError",
    "NonFiniteOutputError",
    "as_number",
    "check_params",
    "cross3",
    "finite_output",
    "force_error",
    "namespace",
    "on_host",
    "repeat",
    "require_finite",
    "select",
    "table",
]


class NonFiniteError(ValueError):
    """A value that must be a finite number is NaN, infinite or beyond a float's range."""


class NonFiniteInputError(NonFiniteError):
    """A measurement or command handed to a compensator or model is NaN or infinite."""


class NonFiniteOutputError(NonFiniteError):
    """A law's output is not finite: its inputs or gains are beyond its range."""


def table(rows: list[Any], width: int) -> np.ndarray:
    """``rows`` (a loop's record: each a tuple of ``width`` numbers, or one number where
    ``width`` is 1) as an ``(n, width)`` float array, by ``np.fromiter`` over the chained
    rows: half the time of ``np.array`` on a list of tuples (1.4 against 2.7 ms for 5,001
    rows of 6), the same numbers."""
    n = len(rows)
    if n and not isinstance(rows[0], tuple):
        return np.fromiter(rows, float, count=n).reshape(n, 1)
    flat = itertools.chain.from_iterable(rows)
    return np.fromiter(flat, float, count=n * width).reshape(n, width)


def cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a x b`` of two 3-vectors (``np.cross`` costs some 20 us on them: per sample, that
    is a robot period's share)."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def traced(value: Any) -> bool:
    """Whether ``value`` is a JAX array or tracer (a compiled engine is running the code):
    its values are unknown while it is traced, so checks on them are left to the engine."""
    return type(value).__module__.startswith("jax")


def namespace(*values: Any) -> Any:
    """The array namespace of ``values``: ``jax.numpy`` if one is a JAX array, else numpy."""
    if any(traced(v) for v in values):
        import jax.numpy

        return jax.numpy
    return np


def select(condition: Any, a: Any, b: Any) -> Any:
    """``a`` where ``condition`` holds, else ``b``: Python's choice for a ``bool`` (one
    loop), ``where`` elementwise for arrays (a batch, traced or not)."""
    if condition is True or condition is False or isinstance(condition, np.bool_):
        return a if condition else b
    return namespace(condition, a, b).where(condition, a, b)


def repeat(count: int, body: Any, state: Any) -> Any:
    """``state = body(k, state)`` for ``k`` in ``range(count)``: a Python loop, or a
    ``lax.fori_loop`` when ``state`` is traced (one body compiled, not ``count``)."""
    if any(traced(s) for s in state):
        from jax import lax

        return lax.fori_loop(0, count, body, state)
    for k in range(count):
        state = body(k, state)
    return state


def on_host(function: Any, args: tuple[Any, ...], shape: tuple[int, ...]) -> Any:
    """``function(*args)`` computed by numpy on the host, for traced ``args``: a compiled
    loop calls it only when it needs it (scipy's matrix exponential, say)."""
    import jax

    out = jax.ShapeDtypeStruct(shape, np.float64)
    return jax.pure_callback(lambda *a: function(*(np.asarray(v) for v in a)), out, *args)


def require_finite(value: Any, name: str) -> None:
    """Raise :class:`NonFiniteInputError` unless ``value`` (float or array) is finite.

    Cheap on the hot path: one subtraction for a Python (or numpy) float. An integer
    beyond a float's range is not finite either.
    """
    if isinstance(value, float):  # also numpy's float64
        if value - value == 0.0:
            return
    elif isinstance(value, int) and not isinstance(value, bool):
        if abs(value) < 2**1023:
            return
    elif traced(value):
        return
    else:
        try:
            if np.all(np.isfinite(value)):
                return
        except TypeError:
            raise NonFiniteInputError(f"{name} is not a number: {value!r:.60}") from None
    raise NonFiniteInputError(f"{name} is not finite: {value!r:.60}")


def force_error(F_r: Any, F: Any) -> Any:
    """The admittance error ``e = F_r - F``, checked finite (:class:`NonFiniteInputError`
    naming it, also for integers beyond a float's range)."""
    try:
        e = F_r - F
    except OverflowError:
        raise NonFiniteInputError(
            f"force error F_r - F is not finite: {F_r!r:.30} - {F!r:.30}"
        ) from None
    require_finite(e, "force error F_r - F")
    return e


def finite_output(x_f: Any, law: Any) -> Any:
    """``x_f``, unless it is a non-finite float: then :class:`NonFiniteOutputError`.

    Every law returns through this, so that no NaN or infinity leaves a compensator
    silently. Arrays (a batch of loops) pass: the batch records a loop's divergence, and
    its metrics judge it.
    """
    if isinstance(x_f, float) and x_f - x_f != 0.0:
        raise NonFiniteOutputError(
            f"{type(law).__name__}: x_f = {x_f!r} is not finite: the inputs or the adapted "
            f"gains are beyond the law's range (see docs/safety.md)"
        )
    return x_f


def as_number(value: Any) -> Any:
    """A Python float for a scalar, a float64 array otherwise (for derived constants)."""
    if np.ndim(value) == 0:
        return float(value)
    return np.asarray(value, dtype=float)


def _is_number(value: Any) -> bool:
    if isinstance(value, bool):
        return False
    if isinstance(value, int | float | np.floating | np.integer):
        return True
    return isinstance(value, np.ndarray) and value.dtype.kind in "fi"


#: No parameter may exceed the larger magnitude, and none that must be > 0 (a period, a
#: time constant, a divisor) may be below the smaller: within them the laws and models
#: keep finite arithmetic for inputs up to about 1e100 (docs/safety.md).
MAGNITUDE = (1e-100, 1e100)


def check_params(
    params: Any,
    *,
    positive: Iterable[str] = (),
    nonnegative: Iterable[str] = (),
    allow_inf: Iterable[str] = (),
) -> None:
    """Validate the float fields of a parameter dataclass.

    Every field annotated ``float`` must be a real number (``TypeError`` otherwise),
    finite unless listed in ``allow_inf``, and of a magnitude below ``MAGNITUDE[1]``;
    fields in ``positive`` must be > 0 and at least ``MAGNITUDE[0]``, fields in
    ``nonnegative`` >= 0 (``ValueError`` naming the class, the field and the rule).
    Arrays are checked elementwise.
    """
    cls = type(params).__name__
    allow_inf, positive = set(allow_inf), tuple(positive)
    low, high = MAGNITUDE
    for f in fields(params):
        if f.type not in ("float", float):
            continue
        value = getattr(params, f.name)
        if not _is_number(value):
            raise TypeError(f"{cls}.{f.name} must be a number, got {value!r:.60}")
        try:
            size = np.abs(np.asarray(value, dtype=float))
        except OverflowError:
            raise ValueError(f"{cls}.{f.name} is beyond a float's range") from None
        bad = ~np.isfinite(size) if f.name not in allow_inf else np.isnan(size)
        if np.any(bad):
            raise ValueError(f"{cls}.{f.name} must be finite, got {value!r}")
        if np.any(np.isfinite(size) & (size > high)):
            raise ValueError(f"{cls}.{f.name} must be of a magnitude below {high:g}, got {value!r}")
        if f.name in positive and np.any((size < low) & (size > 0)):
            raise ValueError(f"{cls}.{f.name} must be at least {low:g}, got {value!r}")
    for name in positive:
        if not np.all(np.asarray(getattr(params, name)) > 0):
            raise ValueError(f"{cls}.{name} must be > 0, got {getattr(params, name)!r}")
    for name in nonnegative:
        if not np.all(np.asarray(getattr(params, name)) >= 0):
            raise ValueError(f"{cls}.{name} must be >= 0, got {getattr(params, name)!r}")


def require_finite_derived(params: Any, *values: Any) -> None:
    """Refuse parameters whose derived constants overflow (a ``k_d`` of 1e-300, say)."""
    if not all(np.all(np.isfinite(v)) for v in values):
        raise ValueError(
            f"{type(params).__name__}: these values give non-finite filter or "
            f"model coefficients at dt = {getattr(params, 'dt', '?')}: {params!r}"
        )


def lowpass_coefficients(omega: Any, dt: float) -> tuple[Any, Any]:
    """Tustin (trapezoidal) coefficients of ``omega / (s + omega)``.

    ``y_k = c y_{k-1} + g (u_k + u_{k-1})`` with ``c + 2 g = 1`` (unit DC gain), which is
    the trapezoidal rule applied to ``y' = omega (u - y)``; hence ``omega (u_k - y_k)`` is
    the derivative of the filtered signal whose trapezoidal integral is exactly
    ``y_k - y_{k-1}``.
    """
    wh = omega * dt / 2.0
    with np.errstate(over="ignore", invalid="ignore"):
        return as_number((1.0 - wh) / (1.0 + wh)), as_number(wh / (1.0 + wh))


def first_order_coefficients(k_d: Any, k_s: Any, dt: float) -> tuple[Any, Any, Any]:
    """Coefficients ``(c, g0, g1)`` of ``1 / (k_d s + k_s)`` by the trapezoidal rule.

    ``y_k = c y_{k-1} + g0 u_k + g1 u_{k-1}``. For ``k_d = 0`` the filter is the static
    gain ``1/k_s`` (``c = g1 = 0``) rather than the marginal Tustin recursion.
    """
    k_d = np.asarray(k_d, dtype=float)
    k_s = np.asarray(k_s, dtype=float)
    h = dt / 2.0
    den = k_d + h * k_s
    lag = k_d > 0
    with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
        c = np.where(lag, (k_d - h * k_s) / np.where(den > 0, den, 1.0), 0.0)
        g0 = np.where(lag, h / np.where(den > 0, den, 1.0), 1.0 / np.where(k_s > 0, k_s, 1.0))
    g1 = np.where(lag, g0, 0.0)
    return as_number(c), as_number(g0), as_number(g1)


def static_gain(k_s: Any) -> Any:
    """``1/k_s``, or 0 where ``k_s = 0`` (an integrator has no static gain to seed)."""
    k_s = np.asarray(k_s, dtype=float)
    with np.errstate(over="ignore", divide="ignore"):
        return as_number(np.where(k_s > 0, 1.0 / np.where(k_s > 0, k_s, 1.0), 0.0))
