"""Inverse kinematics with redundancy resolution: damped least squares plus a null-space task.

``dq = J^+ e + (I - J^+ J) k_n (q_rest - q)`` with ``J^+ = J^T (J J^T + lambda^2 I)^-1``, the
6-D pose error ``e`` (position, and orientation as a rotation vector), iterated from the
previous solution (one iteration per control period tracks a smooth target: the error
left is second order in the target's motion over a period). The null-space term pulls
the posture (the elbow's swivel about the shoulder-wrist line, for this arm) toward
``q_rest`` without moving the tool; with a :class:`compliant.arm.redundancy.NullSpaceTask`
``k_n (q_rest - q)`` is ``k_n`` times that task's descent direction instead.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import mujoco
import numpy as np

if TYPE_CHECKING:
    from .redundancy import NullSpaceTask

__all__ = ["InverseKinematics"]


class InverseKinematics:
    """IK of one site of a MuJoCo model, on its own ``MjData`` (the simulation's is untouched)."""

    def __init__(
        self,
        model: mujoco.MjModel,
        site: str,
        *,
        damping: float = 1e-3,
        null_gain: float = 0.002,
        task: NullSpaceTask | None = None,
    ) -> None:
        self.model = model
        self.data = mujoco.MjData(model)
        self.site = model.site(site).id
        self.null_gain = null_gain
        self.task = None if task is None or task.posture_only else task
        self.lower = model.jnt_range[:, 0].copy()
        self.upper = model.jnt_range[:, 1].copy()
        self._jac = np.zeros((6, model.nv))
        self._quat = np.zeros(4)
        self._target_quat = np.zeros(4)
        self._err = np.zeros(6)
        self._local = np.zeros(3)
        self._JJt = np.zeros((6, 6))
        self._damping2 = damping * damping * np.eye(6)  # lambda^2 I
        self._y = np.zeros(6)
        self._jacp, self._jacr = self._jac[:3], self._jac[3:]
        self._err_p, self._err_r = self._err[:3], self._err[3:]
        d = self.data  # views of the site's pose (the data's arrays never move)
        self._site_pos = d.site_xpos[self.site]
        self._site_mat = d.site_xmat[self.site]
        self._site_mat3 = self._site_mat.reshape(3, 3)

    def pose(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Site position and rotation matrix at joint angles ``q``."""
        d = self.data
        d.qpos[:] = q
        mujoco.mj_kinematics(self.model, d)
        return d.site_xpos[self.site].copy(), d.site_xmat[self.site].reshape(3, 3).copy()

    def solve(
        self,
        q: np.ndarray,
        position: np.ndarray,
        rotation: np.ndarray,
        q_rest: np.ndarray,
        iterations: int = 1,
        null_gain: float | None = None,
    ) -> np.ndarray:
        """Joint angles near ``q`` that put the site at ``position`` with ``rotation``.

        ``null_gain``: the fraction of the posture error removed per iteration (default:
        the constructor's, small, so that the posture moves slowly during a task).
        """
        k_null = self.null_gain if null_gain is None else null_gain
        m, d, jac = self.model, self.data, self._jac
        mujoco.mju_mat2Quat(self._target_quat, rotation.ravel())
        q = q.copy()
        JJt, err = self._JJt, self._err
        for _ in range(iterations):
            d.qpos[:] = q
            mujoco.mj_kinematics(m, d)
            mujoco.mj_comPos(m, d)
            mujoco.mj_jacSite(m, d, self._jacp, self._jacr, self.site)
            np.subtract(position, self._site_pos, out=self._err_p)
            mujoco.mju_mat2Quat(self._quat, self._site_mat)
            mujoco.mju_subQuat(self._local, self._target_quat, self._quat)  # in the site frame
            np.matmul(self._site_mat3, self._local, out=self._err_r)
            np.matmul(jac, jac.T, out=JJt)
            np.add(JJt, self._damping2, out=JJt)
            if self.task is None:
                null = k_null * (q_rest - q)
            else:
                null = k_null * self.task.direction(q, q_rest, jac)
            mujoco.mju_cholFactor(JJt, 0.0)  # SPD: J J^T + lambda^2 I
            mujoco.mju_cholSolve(self._y, JJt, err - jac @ null)
            q += jac.T @ self._y + null
            q.clip(self.lower, self.upper, out=q)
        return q
