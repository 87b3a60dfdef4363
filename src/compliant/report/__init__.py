"""Figures, tables and files from recorded runs (imports matplotlib: load on use)."""

from .claims import Claim, claims_6_1, claims_6_2
from .figures import plot_adaptive_pid, plot_force, plot_gains, plot_run
from .reproduce import reproduce

__all__ = [
    "Claim",
    "claims_6_1",
    "claims_6_2",
    "plot_adaptive_pid",
    "plot_force",
    "plot_gains",
    "plot_run",
    "reproduce",
]
