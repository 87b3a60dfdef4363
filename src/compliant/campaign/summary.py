"""The summary of a finished campaign: per controller, how many runs were stable, how
many reached their setpoint, and where along the first axis the first unstable one lies."""

from __future__ import annotations

from typing import Any

import pandas as pd

from ..sim.metrics import REACHED_CRITERION, STABILITY_CRITERION
from .spec import Campaign

__all__ = ["summarize"]


def summarize(campaign: Campaign, results: pd.DataFrame) -> dict[str, Any]:
    """``summary.json`` of ``compliant campaign``."""
    axis = campaign.axes[0]
    per_controller: dict[str, Any] = {}
    for controller, group in results.groupby("controller", sort=False):
        g = group.sort_values(axis)
        unstable = g[~g["stable"]]
        first = unstable[axis].iloc[0] if len(unstable) else None
        per_controller[str(controller)] = {
            "stable_runs": int(g["stable"].sum()),
            "reached_runs": int(g["reached"].sum()) if "reached" in g else None,
            "runs": len(g),
            f"first_unstable_{axis}": None if first is None else _plain(first),
        }
    return {
        "campaign": campaign.name,
        "runs": len(results),
        "stability_criterion": STABILITY_CRITERION,
        "reached_criterion": REACHED_CRITERION,
        "controllers": per_controller,
    }


def _plain(value: Any) -> Any:
    """A JSON-ready scalar (numpy's become Python's)."""
    return value.item() if hasattr(value, "item") else value
