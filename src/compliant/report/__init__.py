"""Figures, tables and files from recorded runs.

The figures import matplotlib, and the reproduction the analysis: they are loaded when
first asked for (``compliant.report.plot_run``, say), so that a module that only writes
files (:mod:`compliant.report.outputs`, which a campaign's workers use) does not pay for
them.
"""

from importlib import import_module
from typing import Any

_WHERE = {
    "Claim": "claims",
    "claims_6_1": "claims",
    "claims_6_2": "claims",
    "plot_adaptive_pid": "figures",
    "plot_force": "figures",
    "plot_gains": "figures",
    "plot_run": "figures",
    "reproduce": "reproduce",
}

__all__ = sorted(_WHERE)


def __getattr__(name: str) -> Any:
    if name not in _WHERE:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(import_module(f".{_WHERE[name]}", __name__), name)
    globals()[name] = value  # over the submodule of the same name (``reproduce``)
    return value
