"""How far a long command has come: a bar on a terminal, a line every few seconds
elsewhere (a log, CI), where a bar shows nothing."""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager

__all__ = ["SECONDS", "reporting"]

#: How often a command not on a terminal says how far it has come (s).
SECONDS = 5.0


@contextmanager
def reporting(label: str, total: float, unit: str) -> Iterator[Callable[[float], None]]:
    """A context yielding ``at(done)``, to be told how much of ``total`` (in ``unit``) is
    done: a transient bar on a terminal; elsewhere a line on stderr every ``SECONDS`` s,
    ``label: done of total unit``."""
    from rich.console import Console
    from rich.progress import Progress

    console = Console()
    if console.is_terminal:
        with Progress(console=console, transient=True) as bar:
            task = bar.add_task(label, total=total)
            yield lambda done: bar.update(task, completed=done)
        return
    said = time.monotonic()

    def at(done: float) -> None:
        nonlocal said
        if time.monotonic() - said >= SECONDS:
            said = time.monotonic()
            shown = f"{done:,}" if isinstance(done, int) else f"{done:,.1f}"
            print(f"{label}: {shown} of {total:,} {unit}", file=sys.stderr, flush=True)

    yield at
