"""Refusing work that cannot fit: an estimate of a run's memory against what is free."""

from __future__ import annotations

import psutil

__all__ = ["require_memory"]


def require_memory(needed: float, what: str) -> None:
    """``ValueError`` naming ``what`` if ``needed`` bytes exceed half the free memory."""
    free = psutil.virtual_memory().available
    if needed > 0.5 * free:
        raise ValueError(
            f"{what} needs about {needed / 2**30:.3g} GiB of memory and "
            f"{free / 2**30:.3g} GiB are free: make it shorter or its period longer"
        )
