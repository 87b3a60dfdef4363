"""Names and units for the figures: every axis labelled with its quantity and unit, every
title said from the scenario as it was run (overrides included)."""

from __future__ import annotations

import textwrap
from typing import Any

__all__ = [
    "axis_label",
    "describe",
    "quantity",
    "signal_label",
    "signal_unit",
    "title",
    "unit_names",
]

#: Units of the adapted gains and signals, in terms of the length ``L`` and force ``F``.
_SIGNALS = {
    "k_p": ("$k_p$", "{L}/{F}"),
    "k_d": ("$k_d$", "{L} s/{F}"),
    "k_v": ("$k_v$", "s"),
    "g": ("$g$", "{L}"),
    "alpha": (r"$\alpha$", "{L} s/{F}"),
    "beta": (r"$\beta$", "{L}/{F}"),
    "e": ("$e$", "{F}"),
    "e_m": ("$e_m$", "{F}"),
    "k_e_hat": (r"estimated stiffness $\hat k_e$", "{F}/{L}"),
    "k_e_sigma": (r"its standard error $\sigma_k$", "{F}/{L}"),
    "k_s": ("scheduled stiffness $k_s$", "{F}/{L}"),
    "c_e_hat": (r"estimated damping $\hat c_e$", "{F} s/{L}"),
    "F_hat": (r"predicted force $\hat F$", "{F}"),
    "F_m": ("model force $F_m$", "{F}"),
    "e_dot": (r"$\dot e$", "{F}/s"),
}

#: Campaign axes worth a name: the quantity and its unit.
_KEYS = {
    "environment.k_en": ("environment stiffness $k_{en}$", "{F}/{L}"),
    "environment.c_e": ("surface damping $c_e$", "{F} s/{L}"),
    "environment.jump_ratio": ("stiffness jump ratio", ""),
    "sensor.noise_std": ("sensor noise (std)", "{F}"),
    "sensor.delay": ("sensor delay", "samples"),
    "dt": ("control period", "s"),
    "reference.approach_speed": ("approach speed", "{L}/s"),
    "controller.k_i": ("integral gain $k_i$", "{L}/({F} s)"),
    "controller.lambda1": (r"$\beta$'s adaptation gain $\lambda_1$", "{L}/({F}$^3$ s)"),
}


def unit_names(units: str) -> tuple[str, str]:
    """``(length, force)`` of a scenario's ``units`` ("in, s, lbf": in and lb)."""
    length = "m" if units.startswith("m,") else "in"
    if "mA" in units:
        return length, "mA"
    return length, "N" if length == "m" else "lb"


def _with_unit(name: str, unit: str, units: str) -> str:
    L, F = unit_names(units)
    unit = unit.format(L=L, F=F)
    return f"{name} ({unit})" if unit else name


def signal_unit(name: str, units: str) -> str:
    """The unit of a recorded signal of a law (``in/lb`` for ``k_p``), "" if unknown."""
    L, F = unit_names(units)
    return _SIGNALS.get(name, (name, ""))[1].format(L=L, F=F)


def signal_label(name: str, units: str) -> str:
    """``$k_p$ (in/lb)``: a recorded signal with its unit."""
    symbol, unit = _SIGNALS.get(name, (name, ""))
    return _with_unit(symbol, unit, units)


def axis_label(quantity_name: str, unit: str, units: str) -> str:
    """``force (lb)``: a quantity with a unit written in ``{L}``/``{F}``."""
    return _with_unit(quantity_name, unit, units)


def quantity(key: str, units: str) -> str:
    """A campaign axis's dotted key as the quantity it is, with its unit."""
    name, unit = _KEYS.get(key, (key, ""))
    return _with_unit(name, unit, units)


def describe(scenario: Any) -> str:
    """The scenario as run: its law and its surface, from the values (not its description)."""
    from ..control.registry import COMPENSATORS

    L, F = unit_names(scenario.units)
    law = COMPENSATORS[scenario.controller_type].summary
    if scenario.proximity is not None:
        return f"{law}, proximity {scenario.proximity.mode}"
    p = scenario.surface
    surface = f"k_en = {p.k_en:g} {F}/{L}"
    for t, k in sorted(p.changes):
        surface += f", {k:g} from {t:g} s"
    if p.jump_ratio != 1.0:
        surface += f", x{p.jump_ratio:g} at {p.jump_time:g} s"
    if p.keep_force and (p.changes or p.jump_ratio != 1.0):
        surface += " (force continuous)"
    if p.c_e:
        surface += f", damper {p.c_e:g} {F} s/{L}"
    for t0, t1 in p.absent:
        surface += f", absent {t0:g}-{t1:g} s"
    supervised = ", supervised" if scenario.supervisor is not None else ""
    return f"{law}{supervised}; {surface}"


def title(text: str, width: int = 78) -> str:
    """``text`` wrapped to lines a figure's width can hold."""
    return textwrap.fill(text, width)
