"""A Franka arm through ``pylibfranka``, the official Python binding of libfranka.

Why ``pylibfranka`` and not ``franky-control``: the force loop computes its command every
period from that period's measurement, and ``pylibfranka`` gives exactly that, a
``readOnce()`` / ``writeOnce()`` Cartesian pose loop at the robot's 1 kHz in Python.
``franky`` plans and updates motions asynchronously; its per-period callback observes,
it does not command. The external wrench is libfranka's estimate ``O_F_ext_hat_K``
(base frame, at the stiffness frame), reported as the force the tool applies.

Before the Cartesian motion starts, the robot's joints are checked against the task's
``robot.start_joints``, and with ``robot.null_space = "min-impact"`` the elbow swivels to
the least effective mass along the normal by joint position control, the tool held
(:mod:`compliant.robot.elbow`; ``"force-margin"``: to the widest force margin), if that
lowers its measure by ``MIN_GAIN`` at least; ``meta`` says what it found and did. Ctrl-C
during the swivel brakes it to rest along its path, then finishes its motion.

The two libraries must not share a process (both register libfranka's types).
"""

from __future__ import annotations

import math
import socket
import struct
from typing import Any

import numpy as np

from .elbow import JOINTS, Swivel, effective_mass, franka_model, measure, plan, require_joints
from .loop import RobotError, Sample
from .params import RobotParams
from .reach import require_answer

__all__ = ["FRANKA_PORT", "Franka", "hello"]

FRANKA_PORT = 1337  # libfranka's command port
START_TOLERANCE = 0.05  # rad: how far from robot.start_joints a joint may stand
MIN_GAIN = 0.05  # the least relative fall of its measure a swivel is moved for


def hello(sock: socket.socket) -> bytes:
    """libfranka's first message, a Connect request: a header (command 0, id 0, size 16
    bytes, little-endian ``uint32``) and the library's version and UDP port (``uint16``).
    Its version is 0, which no robot accepts: a robot replies that the library is
    incompatible and opens no session (franky-sim accepts any version and streams to the
    UDP port given, here the probe's own TCP port, where nothing listens)."""
    return struct.pack("<IIIHH", 0, 0, 16, 0, sock.getsockname()[1])


def _connect_reply(data: bytes) -> bool:
    """Whether ``data`` is the header of libfranka's Connect reply: command 0, id 0, a
    size that holds the header (12 bytes) and a status."""
    command, command_id, size = struct.unpack("<III", data)
    return command == 0 and command_id == 0 and 12 < size < 1024


#: What the Connect reply's first bytes must be (:func:`require_answer`).
REPLY = (12, _connect_reply)


class Franka:
    """The :class:`compliant.robot.loop.Robot` of a Franka arm (FR3 or Panda) at ``host``.

    ``realtime``: ``"enforce"`` (libfranka refuses a kernel without real-time
    capabilities, as it should on hardware) or ``"ignore"`` (for the simulator).
    ``dry_run``: read the robot every period and compute, but never start a motion: the
    commands are only recorded (``commands``; the elbow's swivel is planned, not moved).
    ``task``: the scenario's robot (its start joints, null space and normal); ``force``
    (N): the force the task presses with (the force margin's).
    """

    period = 0.001

    def __init__(
        self,
        host: str,
        *,
        realtime: str = "enforce",
        dry_run: bool = False,
        task: RobotParams | None = None,
        force: float = 0.0,
    ) -> None:
        import pylibfranka as plf

        if task is not None:
            require_joints(task)
        self._plf = plf
        self.host, self.dry_run = host, dry_run
        self.task, self.force = task, force
        self.meta: dict[str, Any] = {}
        config = plf.RealtimeConfig.kIgnore if realtime == "ignore" else plf.RealtimeConfig.kEnforce
        require_answer(host, FRANKA_PORT, hello, REPLY)
        try:
            self._robot = plf.Robot(host, config)
        except Exception as exc:  # libfranka's own exceptions: one line
            raise ValueError(f"--host {host}: {exc}") from None
        self._control: Any = None
        self._last: np.ndarray | None = None
        self.commands: list[np.ndarray] = []

    def _sample(self, state: Any) -> Sample:
        pose = np.array(state.O_T_EE, dtype=float).reshape(4, 4).T  # column-major
        return Sample(state.time.to_sec(), pose, np.array(state.O_F_ext_hat_K, dtype=float))

    def start(self) -> Sample:
        plf = self._plf
        try:
            state = self._robot.read_once()
        except Exception as exc:
            raise RobotError(f"reading the robot: {exc}") from None
        task = self.task
        if task is not None:
            _require_start(task, np.array(state.q))
            if task.null_space != "posture":
                self._swivel(state, task)
        try:
            if self.dry_run:
                return self._sample(self._robot.read_once())
            self._control = self._robot.start_cartesian_pose_control(
                plf.ControllerMode.CartesianImpedance
            )
            state, _ = self._control.readOnce()
        except Exception as exc:
            raise RobotError(f"starting the motion: {exc}") from None
        sample = self._sample(state)
        self._last = sample.pose
        return sample

    def _swivel(self, state: Any, task: RobotParams) -> None:
        """Plan the elbow's swivel on the robot's model and move it (module docstring)."""
        armature = np.array(task.armature or (0.0,) * JOINTS)
        try:
            mass, jacobian, gravity = franka_model(self._robot.load_model(), state, armature)
        except Exception as exc:
            raise RobotError(f"loading the robot's model: {exc}") from None
        q0, n = np.array(state.q), task.direction
        cost = measure(task.null_space, mass, jacobian, gravity, n, self.force)
        path, costs = plan(cost, jacobian, q0)
        if not np.isfinite(costs[0]):
            raise ValueError(
                "robot.null_space: the arm stands singular along the normal (the tool cannot "
                "move along it): start from another pose"
            )
        swivel = Swivel(path)
        ends = [effective_mass(mass(q), jacobian(q), n) for q in (path[0], path[-1])]
        ratio = math.exp(costs[-1] - costs[0])  # the measure's, end over start
        self.meta = {
            "null_space": task.null_space,
            "effective_mass_start": ends[0],
            "effective_mass": ends[1],
            "measure_ratio": ratio,
            "swivel_rad": float(swivel.s[-1]),
            "swivel_joints": path[-1].tolist(),
            "swivel_moved": not self.dry_run and ratio <= 1.0 - MIN_GAIN,
        }
        if not self.meta["swivel_moved"]:
            return
        before = self._sample(state).pose
        try:
            now = self._move(swivel)  # (Ctrl-C, a BaseException, passes: it has braked)
        except Exception as exc:
            raise RobotError(f"moving the elbow: {exc}") from None
        after = self._sample(now).pose
        turn = np.clip((np.trace(before[:3, :3].T @ after[:3, :3]) - 1.0) / 2.0, -1.0, 1.0)
        self.meta["swivel_tool_moved_m"] = float(np.linalg.norm(after[:3, 3] - before[:3, 3]))
        self.meta["swivel_tool_turned_rad"] = float(np.arccos(turn))

    def _move(self, swivel: Swivel) -> Any:
        """Command ``swivel`` by joint position control to its end and finish the motion
        there; the last state. Ctrl-C brakes it to rest along its path within its limits
        (a second one leaves the stop to the robot's reflexes), then raises."""
        plf = self._plf
        control = self._robot.start_joint_position_control(plf.ControllerMode.JointImpedance)
        state, period = control.readOnce()
        t, written, braking = period.to_sec(), False, False
        while True:
            try:
                while True:
                    done = t >= swivel.duration
                    command = plf.JointPositions(swivel.at(t).tolist())
                    command.motion_finished = done
                    control.writeOnce(command)
                    written = True
                    if done:
                        break
                    state, period = control.readOnce()
                    written = False
                    t += period.to_sec()
                break
            except KeyboardInterrupt:
                if braking:
                    raise
                braking = True
                swivel.brake(t)
                t = 0.0
                if written:  # libfranka alternates: a read before the next write
                    state, period = control.readOnce()
                    written = False
                    t = period.to_sec()
        if braking:
            raise KeyboardInterrupt
        return state

    def read(self) -> Sample:
        try:
            if self._control is None:
                return self._sample(self._robot.read_once())
            state, _ = self._control.readOnce()
        except Exception as exc:
            raise RobotError(str(exc)) from None
        return self._sample(state)

    def command(self, pose: np.ndarray) -> None:
        self.commands.append(pose)
        if self._control is None:
            return
        self._last = pose
        try:
            self._control.writeOnce(self._plf.CartesianPose(pose.T.ravel().tolist()))
        except Exception as exc:
            raise RobotError(str(exc)) from None

    def stop(self) -> None:
        """Hold the last commanded pose and finish the motion (nothing if none runs)."""
        control, self._control = self._control, None
        if control is None or self._last is None:
            return
        try:
            hold = self._plf.CartesianPose(self._last.T.ravel().tolist())
            hold.motion_finished = True
            control.readOnce()
            control.writeOnce(hold)
        except Exception:  # the connection is gone: the robot's own reflexes hold it
            pass


def _require_start(task: RobotParams, q: np.ndarray) -> None:
    """Refuse a robot standing more than ``START_TOLERANCE`` from ``task.start_joints``."""
    if not task.start_joints:
        return
    off = np.abs(q - np.array(task.start_joints))
    if off.max() > START_TOLERANCE:
        joint = int(np.argmax(off))
        stands = ", ".join(f"{a:.3f}" for a in q)
        raise ValueError(
            f"robot.start_joints: the robot stands at ({stands}) rad, joint {joint + 1} "
            f"{off[joint]:.3f} rad from the task's: move it there first"
        )
