"""The 7-DOF arm (MuJoCo): model, joint servo, inverse kinematics, task-space loop.

Importing this package imports MuJoCo; nothing else in compliant does.
"""

from .model import Arm, ArmParams
from .units import IN, LBF

__all__ = ["IN", "LBF", "Arm", "ArmParams"]
