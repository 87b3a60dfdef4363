"""The 7-DOF arm (MuJoCo): model, joint servo, inverse kinematics, task-space loop.

Importing this package imports MuJoCo; nothing else in compliant does. On Linux it sets
``MUJOCO_GL=egl`` unless the variable is already set, so that pictures render headless
(MuJoCo reads it once, at its import).
"""

import os
import platform

if platform.system() == "Linux":
    os.environ.setdefault("MUJOCO_GL", "egl")

from .model import Arm, ArmParams
from .units import IN, LBF

__all__ = ["IN", "LBF", "Arm", "ArmParams"]
