"""A Universal Robots arm through ``ur_rtde`` (its RTDE control and receive interfaces).

The compensator runs here and commands positions, as the paper's scheme does: each period
``servoL`` sends the pose the loop computed (``time`` one period, ``lookahead_time`` and
``gain`` as below), paced by ``initPeriod`` / ``waitPeriod`` at the controller's rate
(500 Hz on e-Series, 125 Hz on CB3). The measured pose is ``getActualTCPPose`` (a rotation
vector, base frame) and the wrench ``getActualTCPForce``: the external force on the tool
centre point, base frame, which is reported here, as the loop expects, as the force the
tool applies (its negative). The sensor is not zeroed (``zeroFtSensor`` would zero a load
as well): the loop tares it itself, in the tool's frame, and refuses a bias beyond
``robot.tare_max``. The controller's watchdog stops the script's motion when the loop stops
kicking it. UR's own force mode is not used.
"""

from __future__ import annotations

import contextlib
import math
import struct
import threading
import time
from typing import Any

import mujoco  # at import, not in the first period (its import outlasts a watchdog)
import numpy as np

from . import rtde
from .loop import RobotError, Sample
from .reach import require_answer

__all__ = ["RTDE_PORT", "UR", "hello", "pose_matrix", "pose_vector"]

RTDE_PORT = 30004
LOOKAHEAD = 0.1  # s: servoL's lookahead time (0.03 to 0.2)
GAIN = 300.0  # servoL's proportional gain (100 to 2000)
WATCHDOG = 10.0  # Hz: the controller stops the motion 0.1 s after the last kick
SILENCE = 0.1  # s without a new data package from the controller: the connection is lost
CLOSE_SECONDS = 2.0  # s allowed for closing the connections


def hello(sock: Any) -> bytes:
    """RTDE's first message: request protocol version 2 (``V``), which a controller
    answers whether it accepts it or not."""
    return rtde.message(rtde.REQUEST_PROTOCOL_VERSION, struct.pack(">H", 2))


def _version_reply(data: bytes) -> bool:
    """Whether ``data`` is the header of RTDE's reply to ``V``: a size and the type ``V``."""
    size, kind = struct.unpack(">HB", data)
    return kind == rtde.REQUEST_PROTOCOL_VERSION and 3 < size < 64


#: What the reply's first bytes must be (:func:`require_answer`).
REPLY = (3, _version_reply)


def pose_matrix(pose: Any) -> np.ndarray:
    """A UR pose ``(x, y, z, rx, ry, rz)`` (m, rotation vector in rad) as a 4x4 transform."""
    p = np.asarray(pose, dtype=float)
    T = np.eye(4)
    T[:3, :3] = rotvec_matrix(p[3:])
    T[:3, 3] = p[:3]
    return T


def pose_vector(T: np.ndarray) -> list[float]:
    """The UR pose ``(x, y, z, rx, ry, rz)`` of a 4x4 transform (:func:`pose_matrix`'s inverse)."""
    return [*map(float, T[:3, 3]), *map(float, matrix_rotvec(T[:3, :3]))]


def rotvec_matrix(r: np.ndarray) -> np.ndarray:
    """The rotation matrix of a rotation vector (rad), by MuJoCo's quaternion functions
    (scipy's ``Rotation`` to 1e-15, at a tenth of its cost: every period calls it)."""
    angle = math.sqrt(float(r @ r))
    q, R = np.array([1.0, 0.0, 0.0, 0.0]), np.empty(9)
    if angle > 0.0:
        mujoco.mju_axisAngle2Quat(q, r / angle, angle)
    mujoco.mju_quat2Mat(R, q)
    return R.reshape(3, 3)


def matrix_rotvec(R: np.ndarray) -> np.ndarray:
    """The rotation vector (rad, its angle in [0, pi], as scipy's) of a rotation matrix
    (:func:`rotvec_matrix`'s inverse)."""
    q, r = np.empty(4), np.empty(3)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R, dtype=float).ravel())
    if q[0] < 0.0:  # the same rotation, its angle within [0, pi]
        q = -q
    mujoco.mju_quat2Vel(r, q, 1.0)
    return r


class UR:
    """The :class:`compliant.robot.loop.Robot` of a UR arm at ``host``.

    ``frequency``: the controller's rate (Hz; 500 on e-Series, 125 on CB3).
    ``dry_run``: read the robot every period and compute, but never move: the commands
    are only recorded (``commands``).
    """

    def __init__(self, host: str, *, frequency: float = 500.0, dry_run: bool = False) -> None:
        import rtde_control
        import rtde_receive

        self.host, self.dry_run = host, dry_run
        self.period = 1.0 / frequency
        require_answer(host, RTDE_PORT, hello, REPLY)
        try:
            self._receive = rtde_receive.RTDEReceiveInterface(host, frequency)
            self._control = None if dry_run else rtde_control.RTDEControlInterface(host, frequency)
        except Exception as exc:  # ur_rtde's own exceptions: one line
            raise ValueError(f"--host {host}: {exc}") from None
        self._cycle: Any = None
        self._t = -math.inf  # the controller's clock at the last sample
        self._lost = False  # the controller stopped answering
        self.commands: list[np.ndarray] = []

    def _sample(self) -> Sample:
        """The controller's next data package (one newer than the last sample's)."""
        r = self._receive
        deadline = time.monotonic() + SILENCE
        try:
            while True:
                if not r.isConnected():
                    self._lost = True
                    raise RobotError("the receive interface lost its connection")
                t = float(r.getTimestamp())
                if t > self._t:
                    break
                if time.monotonic() > deadline:
                    self._lost = True
                    raise RobotError(f"no data from the controller for {SILENCE} s")
                time.sleep(1e-4)
            pose, force = r.getActualTCPPose(), r.getActualTCPForce()
        except RobotError:
            raise
        except Exception as exc:
            raise RobotError(str(exc)) from None
        self._t = t
        return Sample(t, pose_matrix(pose), -np.asarray(force, dtype=float))

    def start(self) -> Sample:
        if self._control is not None:
            try:
                self._control.setWatchdog(WATCHDOG)
            except Exception as exc:
                raise RobotError(f"starting: {exc}") from None
            self._cycle = self._control.initPeriod()
        return self._sample()

    def read(self) -> Sample:
        control = self._control
        if control is not None and self._cycle is not None:
            control.waitPeriod(self._cycle)
            self._cycle = control.initPeriod()
        return self._sample()

    def command(self, pose: np.ndarray) -> None:
        self.commands.append(pose)
        control = self._control
        if control is None:
            return
        target = pose_vector(pose)
        try:
            control.kickWatchdog()
            if not control.servoL(target, 0.0, 0.0, self.period, LOOKAHEAD, GAIN):
                raise RobotError("servoL was refused (the control script is not running)")
        except RobotError:
            raise
        except Exception as exc:
            raise RobotError(str(exc)) from None

    def stop(self) -> None:
        """Stop servoing where the arm is (the last command held) and end the script.

        If the controller no longer answers, nothing is asked of it (``ur_rtde`` would
        wait for it, reconnecting): its watchdog has stopped the arm ``1/WATCHDOG`` s after
        the last command; the connections are closed in the background."""
        control, self._control = self._control, None
        receive = self._receive
        if not self._lost:
            try:
                if control is not None:
                    control.servoStop()
                    control.stopScript()
            except Exception:  # the connection is gone: the watchdog stops the arm
                pass

        def close() -> None:
            with contextlib.suppress(Exception):
                if control is not None:
                    control.disconnect()
                receive.disconnect()

        closing = threading.Thread(target=close, daemon=True)
        closing.start()
        closing.join(CLOSE_SECONDS)
