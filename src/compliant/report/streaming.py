"""A run's rows sent to a viewer while the run goes on, in batches from a thread of its
own, so that the control loop only appends each row and never waits for the viewer."""

from __future__ import annotations

import threading
from collections.abc import Sequence
from typing import Any

__all__ = ["Batched"]


class Batched:
    """``stream(row)`` each period appends the row's named values (``t`` in s, the rest by
    their column names); a thread sends every ``every`` rows together (:meth:`send`, the
    viewer's), so the viewer lags by about ``every`` periods. ``close(faults)`` sends the
    rest and then the faults (:meth:`finish`)."""

    def __init__(self, every: int = 100) -> None:
        self.every = every
        self._rows: list[dict[str, float]] = []
        self._lock = threading.Lock()
        self._ready = threading.Event()
        self._done = False
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def __call__(self, row: dict[str, float]) -> None:
        with self._lock:
            self._rows.append(row)
            if len(self._rows) >= self.every:
                self._ready.set()

    def _run(self) -> None:
        while not self._done:
            self._ready.wait(0.2)
            self._ready.clear()
            self._flush()

    def _flush(self) -> None:
        with self._lock:
            rows, self._rows = self._rows, []
        if rows:
            self.send(rows)

    def send(self, rows: list[dict[str, float]]) -> None:
        """Send ``rows`` to the viewer (the thread's, or the last at :meth:`close`)."""
        raise NotImplementedError

    def finish(self, faults: Sequence[dict[str, Any]]) -> None:
        """Send the faults and end the stream."""
        raise NotImplementedError

    def close(self, faults: Sequence[dict[str, Any]] = ()) -> None:
        """Send what is left and the faults."""
        self._done = True
        self._ready.set()
        self._thread.join()
        self._flush()
        self.finish(faults)
