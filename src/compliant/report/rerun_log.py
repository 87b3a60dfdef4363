"""A run for the Rerun viewer (optional extra ``compliant[view]``): ``run.rrd``, or a live
viewer where a display exists.

The same groups as the MCAP log (:mod:`compliant.report.mcap_log`), each signal a
scalar entity (``force/F``, ``motion/x_f``, ``law/k_p``, ...) on the timeline ``time``
(the run's own time); supervisor faults as text entries on ``faults``; for arm runs the
tool tip as a 3-D point track on ``arm/tip`` and the tool's pose (position and
orientation) as a moving frame on ``arm/tool`` (inch, as the run is in).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..sim import Result
from .mcap_log import topics_of
from .streaming import Batched

__all__ = ["Stream", "has_display", "log_run"]


def has_display() -> bool:
    """Whether a viewer window could open here (an X or Wayland display)."""
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def log_run(result: Result, *, save: str | Path | None = None, name: str = "compliant") -> Any:
    """Send ``result`` to a new Rerun recording: saved to ``save`` (an ``.rrd``), else to
    a viewer spawned for it. Returns the recording stream."""
    import rerun as rr

    rec = rr.RecordingStream(name)
    if save is not None:
        rec.save(str(save))
    else:
        rec.spawn()
    time = [rr.TimeColumn("time", duration=result.t)]
    for topic, fields in topics_of(result).items():
        for column in fields:
            entity = f"{topic.strip('/')}/{column}"
            rec.send_columns(
                entity, indexes=time, columns=rr.Scalars.columns(scalars=result[column])
            )
    for fault in result.meta.get("faults", []):
        rec.set_time("time", duration=float(fault["t"]))
        rec.log("faults", rr.TextLog(f"{fault['kind']}: {fault['detail']}", level="WARN"))
    if {"s", "x", "z"} <= set(result.columns):
        tip = np.stack([result["s"], result["x"], result["z"]], axis=1)
        rec.send_columns("arm/tip", indexes=time, columns=rr.Points3D.columns(positions=tip))
    if {"s", "x", "z", "q_w"} <= set(result.columns):  # the tool's pose: its frame moves
        wxyz = np.stack([result[f"q_{c}"] for c in "wxyz"], axis=1)
        rec.send_columns(
            "arm/tool",
            indexes=time,
            columns=rr.Transform3D.columns(translation=tip, quaternion=wxyz[:, [1, 2, 3, 0]]),
        )
    rec.flush()
    return rec


class Stream(Batched):
    """A run sent to Rerun while it runs (a robot's task), in batches of ``every`` rows
    (:class:`compliant.report.streaming.Batched`, ``send_columns``); Rerun's first send,
    which costs a quarter of a second, is made here, empty, before the run."""

    def __init__(
        self, *, save: str | Path | None = None, name: str = "compliant", every: int = 100
    ) -> None:
        import rerun as rr

        self._rr = rr
        self.rec = rr.RecordingStream(name)
        if save is not None:
            self.rec.save(str(save))
        else:
            self.rec.spawn()
        empty = [rr.TimeColumn("time", duration=[])]  # Rerun's start-up, now, not mid-run
        self.rec.send_columns("force/F", indexes=empty, columns=rr.Scalars.columns(scalars=[]))
        self._topics: dict[str, str] | None = None
        super().__init__(every)

    def send(self, rows: list[dict[str, float]]) -> None:
        rr = self._rr
        if self._topics is None:  # each column's entity, as the MCAP log groups them
            probe = Result({k: np.zeros(1) for k in rows[0]}, {})
            self._topics = {
                column: f"{topic.strip('/')}/{column}"
                for topic, fields in topics_of(probe).items()
                for column in fields
            }
        time = [rr.TimeColumn("time", duration=[r["t"] for r in rows])]
        for column, entity in self._topics.items():
            values = np.array([r[column] for r in rows], dtype=float)
            self.rec.send_columns(entity, indexes=time, columns=rr.Scalars.columns(scalars=values))

    def finish(self, faults: Sequence[dict[str, Any]]) -> None:
        rr = self._rr
        for fault in faults:
            self.rec.set_time("time", duration=float(fault["t"]))
            self.rec.log("faults", rr.TextLog(f"{fault['kind']}: {fault['detail']}", level="WARN"))
        self.rec.flush()
