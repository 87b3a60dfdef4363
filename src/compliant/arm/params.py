"""The arm's parameters: importable without MuJoCo (a scenario is validated before it runs)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

from .._numeric import check_params

__all__ = ["REST_POSTURE", "ArmParams"]

#: A rest posture: elbow out, tool horizontal along +y (used for the null-space task).
REST_POSTURE = (0.0, 0.35, 0.0, 1.55, 0.0, -0.35, 0.0)


@dataclass(frozen=True, slots=True)
class ArmParams:
    """The arm's position controller and start (units: rad/s, s, inch).

    ``omega``, ``zeta``: bandwidth and damping ratio of the computed-torque joint servo;
    ``normal_a``, ``normal_b``: if non-zero, the commanded normal coordinate passes through
    the second-order servo model (1) in free space, ``y_m'' + a y_m' + b (y_m - y_c) = 0``,
    before the stiff servo tracks it: a position controller whose normal axis has the
    dynamics that Section 6.1 identified on the paper's arm (``a = 10``);
    ``joint_speed``: the most the joint references move, rad/s (a step in the command is
    followed at that speed rather than saturating the drives);
    ``physics_dt``: MuJoCo's step (the control period must be a whole multiple of it);
    ``z0``: height of the tool tip, held during the task; ``ik_damping``, ``null_gain``:
    damped least squares; ``posture``: the null-space rest posture (rad);
    ``null_space``: what the elbow's swivel serves (:mod:`compliant.arm.redundancy`, (R2)):
    ``"posture"`` (toward ``posture``), ``"min-impact"`` (the least effective mass along
    the normal, (R1)), ``"force-margin"`` (joint torques away from their limits and the
    tip away from a singularity along the normal while pressing), or ``"weighted"``:
    ``null_weights``, the weights ``(w_p, w_i, w_f)`` of the three.
    """

    omega: float = 250.0
    zeta: float = 1.0
    joint_speed: float = 0.3
    normal_a: float = 0.0
    normal_b: float = 0.0
    physics_dt: float = 0.0005
    z0: float = 40.0
    ik_damping: float = 1e-3
    null_gain: float = 0.002
    posture: tuple[float, float, float, float, float, float, float] = field(default=REST_POSTURE)
    null_space: Literal["posture", "min-impact", "force-margin", "weighted"] = "posture"
    null_weights: tuple[float, float, float] = (1.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        check_params(
            self,
            positive=("omega", "zeta", "joint_speed", "physics_dt", "ik_damping"),
            nonnegative=("null_gain", "normal_a", "normal_b"),
        )
        if (self.normal_a > 0) != (self.normal_b > 0):
            raise ValueError("ArmParams.normal_a and normal_b must both be > 0, or both 0")
        if len(self.posture) != 7 or not all(math.isfinite(v) for v in self.posture):
            raise ValueError(f"ArmParams.posture must be 7 finite angles, got {self.posture!r}")
        if self.null_space not in ("posture", "min-impact", "force-margin", "weighted"):
            raise ValueError(f"ArmParams.null_space: no null-space task {self.null_space!r}")
        w = self.null_weights
        if not all(math.isfinite(v) and v >= 0 for v in w) or not any(w):
            raise ValueError(
                f"ArmParams.null_weights must be 3 finite weights >= 0, not all 0, got {w!r}"
            )
