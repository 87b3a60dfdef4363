"""A Franka arm through ``pylibfranka``, the official Python binding of libfranka.

Why ``pylibfranka`` and not ``franky-control``: the force loop computes its command every
period from that period's measurement, and ``pylibfranka`` gives exactly that, a
``readOnce()`` / ``writeOnce()`` Cartesian pose loop at the robot's 1 kHz in Python.
``franky`` plans and updates motions asynchronously; its per-period callback observes,
it does not command. The external wrench is libfranka's estimate ``O_F_ext_hat_K``
(base frame, at the stiffness frame), reported as the force the tool applies.

The two libraries must not share a process (both register libfranka's types).
"""

from __future__ import annotations

import socket
import time
from typing import Any

import numpy as np

from .loop import RobotError, Sample

__all__ = ["FRANKA_PORT", "Franka", "require_reachable"]

FRANKA_PORT = 1337  # libfranka's command port
CONNECT_SECONDS = 3.0


def require_reachable(host: str, port: int = FRANKA_PORT, timeout: float = CONNECT_SECONDS) -> None:
    """Refuse, in one line and within ``timeout`` s, a host where nothing listens (a
    refused connection is tried again until then: a robot or simulator starting up)."""
    deadline = time.monotonic() + timeout
    while True:
        left = deadline - time.monotonic()
        try:
            with socket.create_connection((host, port), timeout=max(left, 0.1)):
                return
        except OSError as exc:
            if time.monotonic() + 0.2 >= deadline:
                raise ValueError(
                    f"--host {host}: no robot answers on port {port} ({exc})"
                ) from None
            time.sleep(0.2)


class Franka:
    """The :class:`compliant.robot.loop.Robot` of a Franka arm (FR3 or Panda) at ``host``.

    ``realtime``: ``"enforce"`` (libfranka refuses a kernel without real-time
    capabilities, as it should on hardware) or ``"ignore"`` (for the simulator).
    ``dry_run``: read the robot every period and compute, but never start a motion: the
    commands are only recorded (``commands``).
    """

    period = 0.001

    def __init__(self, host: str, *, realtime: str = "enforce", dry_run: bool = False) -> None:
        import pylibfranka as plf

        self._plf = plf
        self.host, self.dry_run = host, dry_run
        config = plf.RealtimeConfig.kIgnore if realtime == "ignore" else plf.RealtimeConfig.kEnforce
        require_reachable(host)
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
