"""The RTDE protocol of Universal Robots controllers: its messages, and the server's side
(for the emulator; the client asks a host for its protocol version before connecting).

From UR's public "Real-Time Data Exchange (RTDE) Guide": every message is a header, a
big-endian ``uint16`` size (header included) and a ``uint8`` type, then its payload.
The client asks for a protocol version (``V``), the controller's version (``v``), sets
up an output recipe (``O``: a frequency and variable names, answered with a recipe id and
the names' types) and input recipes (``I``), starts (``S``) or pauses (``P``) the stream;
data packages (``U``) carry a recipe id and the recipe's values in order.
"""

from __future__ import annotations

import re
import struct
from typing import Any

__all__ = [
    "CONTROL_PACKAGE_PAUSE",
    "CONTROL_PACKAGE_SETUP_INPUTS",
    "CONTROL_PACKAGE_SETUP_OUTPUTS",
    "CONTROL_PACKAGE_START",
    "DATA_PACKAGE",
    "FORMATS",
    "GET_URCONTROL_VERSION",
    "REQUEST_PROTOCOL_VERSION",
    "TEXT_MESSAGE",
    "message",
    "pack",
    "read_message",
    "unpack",
    "variable_type",
]

REQUEST_PROTOCOL_VERSION = ord("V")
GET_URCONTROL_VERSION = ord("v")
TEXT_MESSAGE = ord("M")
DATA_PACKAGE = ord("U")
CONTROL_PACKAGE_SETUP_OUTPUTS = ord("O")
CONTROL_PACKAGE_SETUP_INPUTS = ord("I")
CONTROL_PACKAGE_START = ord("S")
CONTROL_PACKAGE_PAUSE = ord("P")

#: The RTDE data types and their big-endian ``struct`` formats.
FORMATS = {
    "BOOL": "?",
    "UINT8": "B",
    "UINT32": "I",
    "UINT64": "Q",
    "INT32": "i",
    "DOUBLE": "d",
    "VECTOR3D": "3d",
    "VECTOR6D": "6d",
    "VECTOR6INT32": "6i",
    "VECTOR6UINT32": "6I",
}

_VECTOR6D = [
    "target_q",
    "target_qd",
    "target_qdd",
    "target_current",
    "target_moment",
    "actual_q",
    "actual_qd",
    "actual_current",
    "joint_control_output",
    "actual_TCP_pose",
    "actual_TCP_speed",
    "actual_TCP_force",
    "target_TCP_pose",
    "target_TCP_speed",
    "joint_temperatures",
    "actual_joint_voltage",
    "ft_raw_wrench",
    "payload_inertia",
    "external_force_torque",
    "target_current_window",
    "actual_current_as_torque",
    "joint_position_deviation_ratio",
]
_DOUBLE = [
    "timestamp",
    "actual_execution_time",
    "speed_scaling",
    "target_speed_fraction",
    "actual_momentum",
    "actual_main_voltage",
    "actual_robot_voltage",
    "actual_robot_current",
    "standard_analog_input0",
    "standard_analog_input1",
    "standard_analog_output0",
    "standard_analog_output1",
    "io_current",
    "tool_analog_input0",
    "tool_analog_input1",
    "tool_output_current",
    "tool_temperature",
    "tcp_force_scalar",
    "payload",
    "speed_slider_fraction",
    "standard_analog_output_0",
    "standard_analog_output_1",
    "collision_detection_ratio",
]
_UINT32 = [
    "runtime_state",
    "robot_status_bits",
    "safety_status_bits",
    "analog_io_types",
    "euromap67_input_bits",
    "euromap67_output_bits",
    "tool_mode",
    "tool_analog_input_types",
    "output_bit_registers0_to_31",
    "output_bit_registers32_to_63",
    "input_bit_registers0_to_31",
    "input_bit_registers32_to_63",
    "speed_slider_mask",
    "script_control_line",
    "tool_output_mode",
    "time_scale_source",
]
_INT32 = (
    "robot_mode",
    "safety_mode",
    "safety_status",
    "tool_output_voltage",
)
_UINT64 = (
    "actual_digital_input_bits",
    "actual_digital_output_bits",
)
_UINT8 = [
    "standard_digital_output_mask",
    "standard_digital_output",
    "configurable_digital_output_mask",
    "configurable_digital_output",
    "tool_digital_output_mask",
    "tool_digital_output",
    "standard_analog_output_mask",
    "standard_analog_output_type",
    "tool_digital_output0_mode",
    "tool_digital_output1_mode",
]
_TYPES = {
    **dict.fromkeys(_VECTOR6D, "VECTOR6D"),
    **dict.fromkeys(_DOUBLE, "DOUBLE"),
    **dict.fromkeys(_UINT32, "UINT32"),
    **dict.fromkeys(_INT32, "INT32"),
    **dict.fromkeys(_UINT64, "UINT64"),
    **dict.fromkeys(_UINT8, "UINT8"),
    "joint_mode": "VECTOR6INT32",
    "actual_tool_accelerometer": "VECTOR3D",
    "payload_cog": "VECTOR3D",
    "elbow_position": "VECTOR3D",
    "elbow_velocity": "VECTOR3D",
}
_REGISTER = re.compile(r"(input|output)_(int|double|bit)_register_(\d+)$")


def variable_type(name: str) -> str | None:
    """The RTDE type of variable ``name``, or None (the controller answers NOT_FOUND)."""
    match = _REGISTER.match(name)
    if match:
        kind, index = match.group(2), int(match.group(3))
        if kind == "bit":
            return "BOOL" if 64 <= index <= 127 else None
        return ("INT32" if kind == "int" else "DOUBLE") if index <= 47 else None
    return _TYPES.get(name)


def message(kind: int, payload: bytes = b"") -> bytes:
    """One RTDE message: header (size, type) and payload."""
    return struct.pack(">HB", 3 + len(payload), kind) + payload


def read_message(read: Any) -> tuple[int, bytes]:
    """``(type, payload)`` of the next message; ``read(n)`` returns exactly ``n`` bytes."""
    size, kind = struct.unpack(">HB", read(3))
    return kind, read(size - 3)


def pack(types: list[str], values: list[Any]) -> bytes:
    """Values of ``types`` in order, big-endian."""
    out = b""
    for kind, value in zip(types, values, strict=True):
        fmt = FORMATS[kind]
        out += struct.pack(">" + fmt, *(value if fmt[0].isdigit() else (value,)))
    return out


def unpack(types: list[str], payload: bytes) -> list[Any]:
    """The values of a data package's payload (after its recipe id)."""
    out: list[Any] = []
    offset = 0
    for kind in types:
        fmt = ">" + FORMATS[kind]
        size = struct.calcsize(fmt)
        values = struct.unpack_from(fmt, payload, offset)
        offset += size
        out.append(values if len(values) > 1 else values[0])
    return out
