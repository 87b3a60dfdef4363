"""One core for each of a local campaign's worker processes.

The compiled engine is one stream of small XLA operations on a batch's state (a few MB,
held in a core's cache). Left to the operating system, two worker processes on two cores
each ran 2.6 to 3 times slower than one process kept on one core, and one process alone
1.4 times slower (docs/performance.md): the processes move between the cores, and XLA,
seeing two cores, splits each operation across threads. A worker kept on one core from
before its first chunk runs XLA on one thread, with its cache its own.

Its BLAS and OpenMP must run on one thread too (``ONE_THREAD``, set before the worker
starts): a library's idle threads wait spinning, and on the one core they take it from
the loop (a process pinned with OpenBLAS's two threads ran the engine 260 times slower).
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Sequence
from typing import Any

from distributed.diagnostics.plugin import WorkerPlugin

__all__ = ["ONE_THREAD", "OneCore", "cores", "pin"]

#: The environment of a worker kept on one core: its numeric libraries on one thread.
ONE_THREAD = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def cores() -> list[int]:
    """The cores this process may run on (empty where the system cannot say or pin)."""
    if not hasattr(os, "sched_getaffinity") or not os.path.isdir("/proc/self/task"):
        return []
    return sorted(os.sched_getaffinity(0))


def pin(*on: int) -> None:
    """Every thread of this process onto the cores ``on``; the threads it starts later
    inherit them."""
    for tid in os.listdir("/proc/self/task"):
        with contextlib.suppress(ProcessLookupError):  # a thread that ended meanwhile
            os.sched_setaffinity(int(tid), set(on))


class OneCore(WorkerPlugin):
    """Keeps the worker named ``i`` (a ``LocalCluster`` names them 0, 1, ...) on core
    ``cores[i % len(cores)]``, from before it runs its first chunk."""

    def __init__(self, cores: Sequence[int]) -> None:
        self.cores = tuple(cores)

    def setup(self, worker: Any) -> None:
        if isinstance(worker.name, int) and self.cores:
            pin(self.cores[worker.name % len(self.cores)])
