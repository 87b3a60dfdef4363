"""A robot scenario on the project's 7-DOF MuJoCo arm, in process and as fast as it computes.

The arm is the UR emulator's (:class:`compliant.robot.ur_sim.URSim`: the base frame
mapped onto the arm's, the normal servo (1) with ``a = 40`` 1/s and ``b = 400`` 1/s^2, the
scenario's surface with its strips and friction) stepped at the scenario's period, with
no network, no register protocol and no real-time pacing: the same loop
(:func:`compliant.robot.loop.run_robot`), phases, supervisor and records as on a robot
(``compliant robot SCENARIO --robot arm``, or ``compliant run`` on a robot scenario).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .loop import Sample
from .ur import pose_matrix, pose_vector
from .ur_sim import SERVOL, URSim

__all__ = ["ArmRobot"]

_COMMAND = ["input_int_register_0", *(f"input_double_register_{i}" for i in range(6))]


class ArmRobot:
    """The :class:`compliant.robot.loop.Robot` of the 7-DOF arm model (module docstring)."""

    def __init__(self, scenario: Any) -> None:
        self.sim = URSim(scenario, period=scenario.dt)
        self.period = self.sim.period

    def _sample(self) -> Sample:
        s = self.sim  # the wrench the tool applies: the negative of the external force
        return Sample(s.time, pose_matrix(s.pose()), -np.array(s.output("actual_TCP_force")))

    def start(self) -> Sample:
        self.sim.start_program()
        return self._sample()

    def read(self) -> Sample:
        self.sim.step()
        return self._sample()

    def command(self, pose: np.ndarray) -> None:
        self.sim.inputs(_COMMAND, [SERVOL, *pose_vector(pose)])

    def stop(self) -> None:
        """The arm holds its last target (nothing else runs it)."""
