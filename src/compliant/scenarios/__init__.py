"""Scenario files and their runner: the paper's studies are data."""

from .runner import Case, build_compensator, run, run_cases, signals
from .schema import (
    Scenario,
    ScenarioError,
    builtin_names,
    load,
    parse_override,
    validate,
    with_values,
)

__all__ = [
    "Case",
    "Scenario",
    "ScenarioError",
    "build_compensator",
    "builtin_names",
    "load",
    "parse_override",
    "run",
    "run_cases",
    "signals",
    "validate",
    "with_values",
]
