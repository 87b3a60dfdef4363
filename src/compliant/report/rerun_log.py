"""A run for the Rerun viewer (optional extra ``compliant[view]``): ``run.rrd``, or a live
viewer where a display exists.

The same groups as the MCAP log (:mod:`compliant.report.mcap_log`), each signal a
scalar entity (``force/F``, ``motion/x_f``, ``law/k_p``, ...) on the timeline ``time``
(the run's own time); supervisor faults as text entries on ``faults``; for arm runs the
tool tip as a 3-D point track on ``arm/tip`` (inch, as the run is in).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from ..sim import Result
from .mcap_log import topics_of

__all__ = ["has_display", "log_run"]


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
    rec.flush()
    return rec
