"""A run as ROS 2 messages: an MCAP file of the ``ros2`` profile (CDR, SI units, REP 103),
which ``ros2 bag``, rosbags, Foxglove and PlotJuggler read, and a rosbag2 folder of it.

Every message is stamped with the run's own time ``t`` (``header.stamp``, and the
record's ``log_time`` and ``publish_time``, in nanoseconds). The frame ``task`` has its z
along the surface normal (into the surface), its x along the tangent; ``/tf_static``
places it in ``world`` (simulated runs: the one-axis plant's is ``world`` itself, the
arm's turns its y normal to z) or in ``base`` (robot runs: the task frame of
``robot.normal`` and ``tilt``). Whatever the scenario's units (the paper's lbf and in),
the messages are in newtons and metres (1 lbf = 4.4482216152605 N, 1 in = 0.0254 m):

- ``/wrench`` (``geometry_msgs/msg/WrenchStamped``, frame ``task``): the contact force
  ``F`` along z; ``/wrench/sensor`` the force the compensator received ``F_meas`` (NaN for
  a dropped sample); ``/wrench/target`` the target ``F_target`` (or the setpoint ``F_r``);
- ``/pose`` (``geometry_msgs/msg/PoseStamped``, frame ``task``): the tool at ``x`` along
  z and, on the arm, its tangent position ``s`` along x and its orientation; ``/pose/
  command`` the command ``x_c`` (and ``s_r``);
- ``/joint_states`` (``sensor_msgs/msg/JointState``): the arm's joint torques (N m);
- ``/diagnostics`` (``diagnostic_msgs/msg/DiagnosticArray``): one ERROR status per
  supervisor fault, at its time (``name`` ``compliant/<kind>``, ``message`` the detail);
- ``/signal/<name>`` (``std_msgs/msg/Float64``): every other column, the law's signals
  among them, in SI (:data:`SIGNAL_UNITS`; the units are also in the file's metadata
  ``units``).

Metadata records as the JSON profile's (:mod:`compliant.report.mcap_log`): ``scenario``
and ``summary``, and ``units`` (topic or signal: its SI unit).
"""

from __future__ import annotations

import re
import struct
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from ..sim import Result
from .labels import signal_unit, unit_names

__all__ = [
    "FORCE_TO_SI",
    "LENGTH_TO_SI",
    "Encoders",
    "ros2_messages",
    "to_rosbag2",
    "write_ros2_mcap",
]

LENGTH_TO_SI = {"in": 0.0254, "m": 1.0}  # to m
FORCE_TO_SI = {"lb": 4.4482216152605, "N": 1.0, "mA": 1.0}  # to N (mA: a sensor's current)
CDR_LE = b"\x00\x01\x00\x00"  # the encapsulation header of little-endian CDR
#: The arm's task frame in its world (columns x, y, z: the tangent, -z, the normal +y).
ARM_TASK = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
#: The columns the geometric topics carry (the rest go to /signal/<name>).
_PLACED = {"t", "F", "F_meas", "F_target", "x", "x_c", "s_r"}
#: Units of the loop's own columns, in L, F and s (the law's are labels.signal_unit's).
SIGNAL_UNITS = {
    "v": "{L}/s",
    "x_r": "{L}",
    "x_f": "{L}",
    "k_e": "{F}/{L}",
    "F_r": "{F}",
    "F_n": "{F}",
    "s": "{L}",
    "d_lat": "{L}",
    "s_error": "{L}",
    "z": "{L}",
    "clearance": "{L}",
    "F_v": "{F}",
    "F_T": "{F}",
    "period": "s",
}


def _si(template: str, units: str) -> tuple[float, str]:
    """The factor to SI of a unit written in ``{L}`` and ``{F}`` (``"{L} s/{F}"``), and
    the SI unit."""
    L, F = unit_names(units)
    top, _, bottom = template.partition("/")
    factor = 1.0
    for part, sign in ((top, 1), (bottom, -1)):
        factor *= LENGTH_TO_SI[L] ** (sign * part.count("{L}"))
        factor *= FORCE_TO_SI[F] ** (sign * part.count("{F}"))
    si = template.format(L="m", F="N" if F != "mA" else "mA")
    return factor, si


def _unit_of(name: str, units: str) -> str:
    """A column's unit template (``{L}``, ``{F}``): the loop's, the law's, or none."""
    if name in SIGNAL_UNITS:
        return SIGNAL_UNITS[name]
    L, F = unit_names(units)
    unit = signal_unit(name, units)
    return unit.replace(F, "{F}").replace(L, "{L}") if unit else ""


def _stamp(ns: int) -> dict[str, int]:
    return {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}


def _header(ns: int, frame: str = "task") -> dict[str, Any]:
    return {"stamp": _stamp(ns), "frame_id": frame}


def _quaternion(R: np.ndarray) -> dict[str, float]:
    from scipy.spatial.transform import Rotation

    x, y, z, w = Rotation.from_matrix(R).as_quat()
    return {"x": float(x), "y": float(y), "z": float(z), "w": float(w)}


def _task_frame(result: Result) -> tuple[str, np.ndarray]:
    """The parent of ``task`` and the rotation from it."""
    frame = result.meta.get("task_frame")
    if frame is not None:
        return "base", np.asarray(frame, dtype=float)
    if "q_w" in result.columns:
        return "world", ARM_TASK
    return "world", np.eye(3)


def ros2_messages(
    result: Result,
) -> tuple[list[tuple[str, str, list[tuple[int, dict[str, Any]]]]], dict[str, str]]:
    """``[(topic, type, [(ns, message), ...]), ...]`` of ``result`` (module docstring),
    and each topic's or signal's SI unit."""
    c, units = result.columns, str(result.meta.get("units", ""))
    kL, _ = _si("{L}", units)
    kF, force_unit = _si("{F}", units)
    times = np.round(result.t * 1e9).astype(np.int64).tolist()
    n = len(times)
    topics: list[tuple[str, str, list[tuple[int, dict[str, Any]]]]] = []
    unit_of: dict[str, str] = {}

    def wrench(column: np.ndarray) -> list[tuple[int, dict[str, Any]]]:
        z = (column * kF).tolist()
        zero = {"x": 0.0, "y": 0.0, "z": 0.0}
        return [
            (ns, {"header": _header(ns), "wrench": {"force": {**zero, "z": f}, "torque": zero}})
            for ns, f in zip(times, z, strict=True)
        ]

    for topic, name in (("/wrench", "F"), ("/wrench/sensor", "F_meas")):
        if name in c:
            topics.append((topic, "geometry_msgs/msg/WrenchStamped", wrench(c[name])))
            unit_of[topic] = f"{force_unit} ({name})"
    target = "F_target" if "F_target" in c else "F_r" if "F_r" in c else None
    if target is not None:
        topics.append(("/wrench/target", "geometry_msgs/msg/WrenchStamped", wrench(c[target])))
        unit_of["/wrench/target"] = f"{force_unit} ({target})"
    parent, R_task = _task_frame(result)
    tangent = "s" in c and "d_lat" not in c  # the arm's tangent track (a path's s is a length)
    orientation = [_quaternion(np.eye(3))] * n
    if "q_w" in c:
        from scipy.spatial.transform import Rotation

        quats = np.column_stack([c["q_x"], c["q_y"], c["q_z"], c["q_w"]])
        turned = Rotation.from_matrix(R_task.T) * Rotation.from_quat(quats)
        orientation = [_quaternion(R) for R in turned.as_matrix()]
    for topic, normal, along in (("/pose", "x", "s"), ("/pose/command", "x_c", "s_r")):
        if normal not in c:
            continue
        z = (c[normal] * kL).tolist()
        x = (c[along] * kL).tolist() if tangent and along in c else [0.0] * n
        poses = [
            (
                ns,
                {
                    "header": _header(ns),
                    "pose": {"position": {"x": a, "y": 0.0, "z": b}, "orientation": q},
                },
            )
            for ns, a, b, q in zip(times, x, z, orientation, strict=True)
        ]
        topics.append((topic, "geometry_msgs/msg/PoseStamped", poses))
        unit_of[topic] = f"m ({along + ', ' if tangent else ''}{normal})"
    tf = {
        "header": _header(0, parent),
        "child_frame_id": "task",
        "transform": {
            "translation": {"x": 0.0, "y": 0.0, "z": 0.0},
            "rotation": _quaternion(R_task),
        },
    }
    topics.append(("/tf_static", "tf2_msgs/msg/TFMessage", [(0, {"transforms": [tf]})]))
    torques = sorted((k for k in c if re.fullmatch(r"tau_\d", k)), key=lambda k: int(k[4:]))
    if torques:
        names = [f"j{k[4:]}" for k in torques]
        effort = np.column_stack([c[k] for k in torques]).tolist()
        states = [
            (
                ns,
                {
                    "header": _header(ns, ""),
                    "name": names,
                    "position": [],
                    "velocity": [],
                    "effort": e,
                },
            )
            for ns, e in zip(times, effort, strict=True)
        ]
        topics.append(("/joint_states", "sensor_msgs/msg/JointState", states))
        unit_of["/joint_states"] = "N m (effort)"
    faults = []
    for fault in result.meta.get("faults", []):
        ns = round(fault["t"] * 1e9)
        status = {
            "level": 2,  # ERROR
            "name": f"compliant/{fault['kind']}",
            "message": str(fault["detail"]),
            "hardware_id": "",
            "values": [{"key": "t", "value": repr(fault["t"])}],
        }
        faults.append((ns, {"header": _header(ns, ""), "status": [status]}))
    topics.append(("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", faults))
    skip = _PLACED | {"q_w", "q_x", "q_y", "q_z", *torques} | ({"s"} if tangent else set())
    for name in c:
        if name in skip or (name == "F_r" and target == "F_r"):
            continue
        template = _unit_of(name, units)
        factor, si = _si(template, units) if template else (1.0, "")
        values = (np.asarray(c[name], dtype=float) * factor).tolist()
        topic = f"/signal/{name}"
        topics.append(
            (
                topic,
                "std_msgs/msg/Float64",
                [(ns, {"data": v}) for ns, v in zip(times, values, strict=True)],
            )
        )
        unit_of[topic] = si or "1"
    return topics, unit_of


class Encoders:
    """Each ROS 2 type's definition (generated by rosbags' typestore) and its CDR encoder:
    packed by ``struct`` for the fixed layouts a run sends most (``std_msgs/msg/Float64``,
    ``WrenchStamped``, ``PoseStamped``: some forty times faster), mcap-ros2-support's
    dynamic encoder (its writer's) for the others; the two are equal byte for byte
    (tests/logs_test.py)."""

    FIXED: ClassVar[dict[str, Any]] = {
        "std_msgs/msg/Float64": lambda m: (False, (m["data"],)),
        "geometry_msgs/msg/WrenchStamped": lambda m: (
            True,
            (*_xyz(m["wrench"]["force"]), *_xyz(m["wrench"]["torque"])),
        ),
        "geometry_msgs/msg/PoseStamped": lambda m: (
            True,
            (
                *_xyz(m["pose"]["position"]),
                *_xyz(m["pose"]["orientation"]),
                m["pose"]["orientation"]["w"],
            ),
        ),
    }

    def __init__(self) -> None:
        from rosbags.typesys import Stores, get_typestore

        self._store = get_typestore(Stores.ROS2_HUMBLE)
        self._definitions: dict[str, str] = {}
        self._dynamic: dict[str, Any] = {}

    def definition(self, kind: str) -> str:
        if kind not in self._definitions:
            self._definitions[kind] = self._store.generate_msgdef(kind, 2)[0]
        return self._definitions[kind]

    def dynamic(self, kind: str, message: dict[str, Any]) -> bytes:
        """``message`` by mcap-ros2-support's encoder."""
        if kind not in self._dynamic:
            from mcap_ros2._dynamic import serialize_dynamic

            self._dynamic[kind] = serialize_dynamic(kind, self.definition(kind))[kind]
        return bytes(self._dynamic[kind](message))

    def encode(self, kind: str, message: dict[str, Any]) -> bytes:
        """``message`` of ``kind`` in CDR (little-endian, its encapsulation header first)."""
        fixed = self.FIXED.get(kind)
        if fixed is None:
            return self.dynamic(kind, message)
        stamped, values = fixed(message)
        body = b""
        if stamped:  # std_msgs/Header: stamp, frame_id, then 8-byte alignment
            h = message["header"]
            frame = h["frame_id"].encode() + b"\0"
            body = struct.pack("<iII", h["stamp"]["sec"], h["stamp"]["nanosec"], len(frame))
            body += frame + b"\0" * (-(len(body) + len(frame)) % 8)
        return CDR_LE + body + struct.pack(f"<{len(values)}d", *values)


def _xyz(v: dict[str, float]) -> tuple[float, float, float]:
    return v["x"], v["y"], v["z"]


def write_ros2_mcap(
    path: str | Path,
    result: Result,
    *,
    scenario: dict[str, Any] | None = None,
    summary: dict[str, Any] | None = None,
) -> Path:
    """Write ``result`` to ``path`` as an MCAP file of ROS 2 messages (module docstring)."""
    from mcap.writer import Writer

    from .mcap_log import add_run_metadata

    path = Path(path)
    topics, unit_of = ros2_messages(result)
    encoders = Encoders()
    with open(path, "wb") as f:
        writer = Writer(f)
        writer.start(profile="ros2", library="compliant")
        schemas: dict[str, int] = {}
        for topic, kind, messages in topics:
            if kind not in schemas:
                text = encoders.definition(kind).encode()
                schemas[kind] = writer.register_schema(kind, "ros2msg", text)
            channel = writer.register_channel(topic, "cdr", schemas[kind])
            for i, (ns, message) in enumerate(messages):
                writer.add_message(channel, ns, encoders.encode(kind, message), ns, i)
        writer.add_metadata("units", unit_of)
        add_run_metadata(writer, scenario, summary)
        writer.finish()
    return path


def to_rosbag2(mcap: Path, folder: Path) -> Path:
    """A rosbag2 folder (``metadata.yaml`` and its MCAP storage) holding the messages of
    ``mcap`` (written by :func:`write_ros2_mcap`), by rosbags' own reader and writer, so
    that ``ros2 bag play folder`` replays the run. ``folder`` must not exist."""
    from rosbags.rosbag2 import Reader, StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    with (
        Reader(mcap) as reader,
        Writer(folder, version=8, storage_plugin=StoragePlugin.MCAP) as writer,
    ):
        out = {}
        for connection in reader.connections:
            out[connection.id] = writer.add_connection(
                connection.topic, connection.msgtype, typestore=store
            )
        for connection, ns, data in reader.messages():
            writer.write(out[connection.id], ns, data)
    return folder
