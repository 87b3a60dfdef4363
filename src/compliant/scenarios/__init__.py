"""Scenario files and their runner: the paper's studies are data."""

from .runner import (
    Case,
    analysis_subject,
    build_compensator,
    run,
    run_cases,
    signals,
    simulated_builtins,
    summarize,
)
from .schema import (
    ARRAY_SECTIONS,
    Scenario,
    ScenarioError,
    builtin_names,
    load,
    parse_override,
    validate,
    with_arrays,
    with_values,
)

__all__ = [
    "ARRAY_SECTIONS",
    "Case",
    "Scenario",
    "ScenarioError",
    "analysis_subject",
    "build_compensator",
    "builtin_names",
    "load",
    "parse_override",
    "run",
    "run_cases",
    "signals",
    "simulated_builtins",
    "summarize",
    "validate",
    "with_arrays",
    "with_values",
]
