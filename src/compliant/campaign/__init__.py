"""Robustness campaigns: many runs over stiffness (and any other field), their metrics."""

from ..sim.metrics import STABILITY_CRITERION, metrics
from .runner import chunks_of, run_campaign, run_chunk
from .spec import Campaign, Controller, builtin_campaigns, load_campaign
from .summary import summarize

__all__ = [
    "STABILITY_CRITERION",
    "Campaign",
    "Controller",
    "builtin_campaigns",
    "chunks_of",
    "load_campaign",
    "metrics",
    "run_campaign",
    "run_chunk",
    "summarize",
]
