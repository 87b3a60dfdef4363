"""TOML tables to validated dataclasses: keys checked, values coerced, refusals named by key."""

from __future__ import annotations

import functools
import math
import types
import typing
from dataclasses import MISSING, fields
from typing import Any

__all__ = ["ScenarioError", "build_dataclass", "coerce", "show"]


class ScenarioError(ValueError):
    """A scenario or campaign file, or an override, is wrong; the message names the key."""


def show(value: Any) -> str:
    """``repr(value)``, cut to a readable length for a one-line message."""
    text = repr(value)
    return text if len(text) <= 60 else f"{text[:40]}... ({len(text)} characters)"


@functools.cache
def _hints(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def _number(value: Any, key: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ScenarioError(f"{key}: expected a number, got {show(value)}")
    try:
        number = float(value)
    except OverflowError:
        raise ScenarioError(f"{key}: {show(value)} is too large for a float") from None
    return number


def coerce(value: Any, hint: Any, key: str) -> Any:
    """``value`` read from TOML as the dataclass type ``hint``, or :class:`ScenarioError`."""
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        options = [a for a in typing.get_args(hint) if a is not type(None)]
        return coerce(value, options[0], key)
    if origin is typing.Literal:
        if value not in typing.get_args(hint):
            allowed = ", ".join(repr(a) for a in typing.get_args(hint))
            raise ScenarioError(f"{key}: expected one of {allowed}, got {show(value)}")
        return value
    if origin is tuple:
        if not isinstance(value, list | tuple):
            raise ScenarioError(f"{key}: expected an array, got {show(value)}")
        args = typing.get_args(hint)
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(coerce(v, args[0], f"{key}[{i}]") for i, v in enumerate(value))
        if len(value) != len(args):
            raise ScenarioError(f"{key}: expected {len(args)} values, got {show(value)}")
        return tuple(
            coerce(v, a, f"{key}[{i}]") for i, (v, a) in enumerate(zip(value, args, strict=True))
        )
    if hint is bool:
        if not isinstance(value, bool):
            raise ScenarioError(f"{key}: expected true or false, got {show(value)}")
        return value
    if hint is float:
        return _number(value, key)
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ScenarioError(f"{key}: expected an integer, got {show(value)}")
        return value
    if hint is str:
        if not isinstance(value, str):
            raise ScenarioError(f"{key}: expected a string, got {show(value)}")
        return value
    raise ScenarioError(f"{key}: unsupported field type {hint!r}")  # pragma: no cover


def build_dataclass(
    cls: type, table: Any, section: str, *, fixed: dict[str, Any] | None = None
) -> Any:
    """``cls(**table)`` with keys checked, values coerced and refusals named by key.

    ``fixed``: values the table may not set (the control period ``dt``, say).
    """
    if not isinstance(table, dict):
        raise ScenarioError(f"{section}: expected a table, got {show(table)}")
    fixed = fixed or {}
    hints = _hints(cls)
    names = [f.name for f in fields(cls)]
    values = {}
    for key, value in table.items():
        if key not in names or key in fixed:
            allowed = ", ".join(n for n in names if n not in fixed)
            raise ScenarioError(f"{section}.{key}: unknown key (allowed: {allowed})")
        values[key] = coerce(value, hints[key], f"{section}.{key}")
    values.update(fixed)
    missing = [
        f.name
        for f in fields(cls)
        if f.name not in values and f.default is MISSING and f.default_factory is MISSING
    ]
    if missing:
        raise ScenarioError(f"{section}: missing {', '.join(missing)}")
    try:
        return cls(**values)
    except (TypeError, ValueError, OverflowError, ZeroDivisionError) as exc:
        raise ScenarioError(f"{section}: {exc}") from None


def finite(value: float, key: str) -> float:
    """``value`` if finite, else :class:`ScenarioError` naming ``key``."""
    if not math.isfinite(value):
        raise ScenarioError(f"{key}: must be finite, got {show(value)}")
    return value
