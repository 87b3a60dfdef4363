"""A run as an MCAP file: the format Foxglove and PlotJuggler open.

One JSON channel per group of signals, each message a sample at the run's own time
(``log_time`` = ``t`` in nanoseconds), each with a JSON schema that names its fields and
their units, so that a viewer plots them without configuration:

- ``/force``: the contact force ``F``, the measured ``F_meas``, the target or setpoint;
- ``/motion``: the tool's position ``x`` and velocity ``v``, the reference ``x_r``, the
  command ``x_c`` and the perturbation ``x_f``; the surface's stiffness ``k_e``;
- ``/law``: the compensator's signals (adapted gains by the paper's symbols);
- ``/path``: a robot's path: the length done ``s``, the distance ``d_lat`` from it, the
  feed-rate override, the normal force ``F_n``;
- ``/arm``: the arm's tangent track, height, orientation error and joint torques;
- ``/proximity``: the proximity columns (distance, clearance, virtual force);
- ``/faults``: one message per supervisor fault, at its time.

Metadata records: ``scenario`` (the scenario's data as JSON, which validates back into
the scenario) and ``summary`` (the run's ``summary.json``). docs/logs.md says more.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from ..sim import Result
from .labels import signal_unit, unit_names

__all__ = ["TOPICS", "add_run_metadata", "mcap_writer", "topics_of", "write_mcap"]

#: Topic -> the columns it carries (those a run has), with their units in L, F, s.
TOPICS: dict[str, dict[str, str]] = {
    "/force": {"F": "{F}", "F_meas": "{F}", "F_target": "{F}", "F_r": "{F}"},
    "/motion": {
        "x": "{L}",
        "v": "{L}/s",
        "x_r": "{L}",
        "x_c": "{L}",
        "x_f": "{L}",
        "k_e": "{F}/{L}",
    },
    "/robot": {"phase": "0 tare, 1 approach, 2 force, 3 retract", "period": "s"},
    "/path": {  # a robot's path (before /arm, whose s is the arm's tangent track)
        "s": "{L} (path length done)",
        "d_lat": "{L}",
        "feed": "1 (the override, a fraction of the path's speed)",
        "F_n": "{F}",
    },
    "/arm": {
        "s": "{L}",
        "s_r": "{L}",
        "s_error": "{L}",
        "z": "{L}",
        "orientation_error": "deg",
        **{f"q_{c}": "1 (tool orientation, unit quaternion, world frame)" for c in "wxyz"},
        **{f"tau_{i}": "N m" for i in range(1, 8)},
    },
    "/proximity": {
        "distance": "mm",
        "distance_target": "mm",
        "in_range": "1",
        "clearance": "{L}",
        "F_v": "{F}",
        "F_T": "{F}",
    },
}


def _schema(topic: str, fields: dict[str, str]) -> bytes:
    properties = {"t": {"type": "number", "description": "run time (s)"}}
    for name, unit in fields.items():
        properties[name] = {"type": "number", "description": f"{name} ({unit})"}
    title = f"compliant{topic.replace('/', '.')}"
    return json.dumps({"title": title, "type": "object", "properties": properties}).encode()


def topics_of(result: Result) -> dict[str, dict[str, str]]:
    """Each topic's columns present in ``result``, with units; the law's signals too."""
    L, F = unit_names(str(result.meta.get("units", "")))
    placed: set[str] = {"t"}
    out: dict[str, dict[str, str]] = {}
    path = "d_lat" in result.columns  # a robot's path: its s is the path's, not the arm's
    for topic, fields in TOPICS.items():
        if topic == "/path" and not path:
            continue
        present = {
            n: u.format(L=L, F=F)
            for n, u in fields.items()
            if n in result.columns and n not in placed
        }
        if present:
            out[topic] = present
            placed |= set(present)
    units = str(result.meta.get("units", ""))
    law = {n: signal_unit(n, units) or "see the law" for n in result.columns if n not in placed}
    if law:
        out["/law"] = law
    return out


def write_mcap(
    path: str | Path,
    result: Result,
    *,
    scenario: dict[str, Any] | None = None,
    summary: dict[str, Any] | None = None,
) -> Path:
    """Write ``result`` to ``path`` as MCAP (module docstring)."""
    from mcap.writer import Writer

    path = Path(path)
    times = np.round(result.t * 1e9).astype(np.int64).tolist()
    with open(path, "wb") as f:
        writer = Writer(f)
        writer.start(profile="", library="compliant")
        for topic, fields in topics_of(result).items():
            schema = writer.register_schema(
                name=f"compliant{topic.replace('/', '.')}",
                encoding="jsonschema",
                data=_schema(topic, fields),
            )
            channel = writer.register_channel(topic, message_encoding="json", schema_id=schema)
            columns = {n: result[n].tolist() for n in fields}
            for i, ns in enumerate(times):
                message = {"t": result.t[i].item(), **{n: c[i] for n, c in columns.items()}}
                writer.add_message(
                    channel,
                    log_time=ns,
                    data=json.dumps(message).encode(),
                    publish_time=ns,
                    sequence=i,
                )
        faults = result.meta.get("faults", [])
        fault_schema = writer.register_schema(
            name="compliant.faults",
            encoding="jsonschema",
            data=json.dumps(
                {
                    "title": "compliant.faults",
                    "type": "object",
                    "properties": {
                        "t": {"type": "number", "description": "run time (s)"},
                        "sample": {"type": "integer"},
                        "kind": {"type": "string"},
                        "detail": {"type": "string"},
                    },
                }
            ).encode(),
        )
        channel = writer.register_channel(
            "/faults", message_encoding="json", schema_id=fault_schema
        )
        for fault in faults:
            ns = round(fault["t"] * 1e9)
            writer.add_message(
                channel, log_time=ns, data=json.dumps(fault).encode(), publish_time=ns
            )
        add_run_metadata(writer, scenario, summary)
        writer.finish()
    return path


def add_run_metadata(
    writer: Any, scenario: dict[str, Any] | None, summary: dict[str, Any] | None
) -> None:
    """The metadata records ``scenario`` and ``summary`` (each as ``json``), if given."""
    if scenario is not None:
        writer.add_metadata("scenario", {"json": json.dumps(scenario)})
    if summary is not None:
        writer.add_metadata("summary", {"json": json.dumps(summary)})


def mcap_writer(profile: str) -> Any:
    """The writer of run.mcap for ``profile``: ``"ros2"`` (ROS 2 messages in SI,
    :func:`compliant.report.ros2_log.write_ros2_mcap`) or ``"json"`` (:func:`write_mcap`)."""
    if profile == "json":
        return write_mcap
    from .ros2_log import write_ros2_mcap

    return write_ros2_mcap
