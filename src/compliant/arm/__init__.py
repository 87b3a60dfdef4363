"""The 7-DOF arm (MuJoCo): model, joint servo, inverse kinematics, task-space loop.

``ArmParams`` imports without MuJoCo; ``Arm`` (and everything that simulates) imports
MuJoCo when first used. On Linux importing this package sets ``MUJOCO_GL=egl`` unless
the variable is already set, so that pictures render headless (MuJoCo reads it once,
at its own import).
"""

import os
import platform
from typing import Any

from .params import ArmParams
from .units import IN, LBF

if platform.system() == "Linux":
    os.environ.setdefault("MUJOCO_GL", "egl")

__all__ = ["IN", "LBF", "Arm", "ArmParams"]


def __getattr__(name: str) -> Any:
    if name == "Arm":
        from .model import Arm

        return Arm
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
