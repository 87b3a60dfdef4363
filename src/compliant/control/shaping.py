"""Error shaping for proximity control (Section 3.3): the same admittance compensators,
acting on a virtual force.

- Constant distance (9): ``F_v = F_r``, the admittance compensator as it is, with the
  virtual-force setpoint that means the target distance.
- Collision avoidance (8): ``F_v < F_T``; the error is 0 while ``F_v <= F_T`` and
  ``F_T - F_v`` beyond (``e = min(0, F_T - F_v)``), which moves the end-effector away.
  :class:`CollisionAvoidance` feeds that error to any admittance compensator by giving
  it the setpoint ``min(F_T, F_v)``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .._numeric import require_finite
from .base import Compensator, Wrapper

__all__ = ["CollisionAvoidance"]


class CollisionAvoidance(Wrapper):
    """Collision avoidance (8) around an admittance compensator: ``step(F_v) -> x_f``.

    ``F_T``: the virtual-force threshold (force units, lb or N).

    >>> from compliant.control import PID, PIDParams
    >>> c = CollisionAvoidance(PID(PIDParams(dt=0.001, k_p=0.5, k_i=0.0)), F_T=5.0)
    >>> c.step(3.0), c.step(7.0)   # below the threshold: no error; beyond: e = 5 - 7
    (0.0, -1.0)
    """

    inputs = ("F",)

    def __init__(self, compensator: Compensator, F_T: float) -> None:
        if compensator.mode != "admittance" or compensator.inputs != ("F_r", "F"):
            raise ValueError(
                f"collision avoidance needs an admittance compensator taking (F_r, F), "
                f"not {type(compensator).__name__}"
            )
        super().__init__(compensator)
        self.F_T = F_T

    def step(self, F_v: Any) -> Any:
        """One sample of the virtual force ``F_v`` in, ``x_f`` out."""
        require_finite(F_v, "virtual force F_v")
        return self.inner.step(
            np.minimum(self.F_T, F_v) if F_v.__class__ is not float else min(self.F_T, F_v), F_v
        )
