"""The arm's redundancy for the force loop: what the elbow changes, and a null-space task.

A 7-joint arm holding a 6-D tool pose keeps one degree of freedom, the elbow's swivel
(the null space of the 6 x 7 Jacobian ``J``, its last right singular vector ``v``). What
the swivel changes for a force task along the unit normal ``n`` (world frame):

- the **effective mass** along ``n`` (Walker's impact measure for redundant arms, 1994):
  a force ``f n`` at the tip accelerates it along ``n`` by ``n' J_v M^-1 J_v' n f``, so::

      m_n(q) = (n' J_v(q) M(q)^-1 J_v(q)' n)^-1                                (R1)

  (kg; ``J_v`` the tip's translational Jacobian, ``M`` the joint inertia with the motors'
  armature). Under the computed-torque servo the tip along ``n`` is
  ``m_n (x'' + k_d x' + k_p x) = -f``: striking a spring ``k_e`` at speed ``u`` it
  oscillates at ``sqrt(k_p + k_e / m_n)`` and the first force peak is about
  ``k_e u / sqrt(k_p + k_e / m_n)``, which tends to ``u sqrt(k_e m_n)`` on surfaces much
  stiffer than ``m_n k_p`` and to ``k_e u / sqrt(k_p)`` (no help from the elbow) on
  softer ones;
- the **torque margin** while pressing with ``F`` (N) along ``n``: the joints hold
  ``tau = g(q) + J_v' n F``, at a fraction ``tau_i / tau_max,i`` of their limits;
- the **transmission along n**: ``n_6' (J J')^-1 n_6`` (``n_6 = (n, 0)``) is the squared
  joint speed per unit tip speed along ``n``, which grows without bound at a singularity
  along the force axis, where the loop's command cannot move the tip.

The null-space task minimises a weighted sum of costs (``ArmParams.null_space``)::

    h(q) = w_p |q - q_rest|^2 / 2 + w_i ln m_n(q)
         + w_f ln( sum_i (tau_i / tau_max,i)^2  n_6' (J J' + lambda^2 I)^-1 n_6 ) / 2     (R2)

(``posture``, ``min-impact``, ``force-margin``; the logarithms make the costs
dimensionless and their gradients relative: the force margin's two factors trade a
relative loss of one against the same relative gain of the other, since the torques
alone would seek the singularity, where the structure holds the force). Its step in the
null space is a Newton step along ``v``, the derivatives by central differences
(:meth:`NullSpaceTask.direction`), kept 0.1 rad inside the joints' limits; the posture's
alone is ``q_rest - q``, projected by the IK as before.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

__all__ = ["NULL_SPACE_WEIGHTS", "NullSpaceTask", "force_margin", "null_weights", "room"]

#: The null-space tasks by name: the weights ``(w_p, w_i, w_f)`` of (R2).
NULL_SPACE_WEIGHTS = {
    "posture": (1.0, 0.0, 0.0),
    "min-impact": (0.0, 1.0, 0.0),
    "force-margin": (0.0, 0.0, 1.0),
}

#: Central-difference step along the null space (rad).
STEP = 1e-4
#: The longest step along the null space (rad).
MAX_STEP = 0.2
#: How near its limit (rad) the null-space task takes a joint.
LIMIT_MARGIN = 0.1


def null_weights(name: str, weights: tuple[float, float, float]) -> tuple[float, float, float]:
    """The weights of (R2) for ``ArmParams.null_space`` (``"weighted"``: ``weights``)."""
    return weights if name == "weighted" else NULL_SPACE_WEIGHTS[name]


class NullSpaceTask:
    """The cost (R2) of one arm and its descent direction in the null space of the tip's pose.

    Works on an ``MjData`` of its own. ``normal``: the force axis ``n`` (world frame);
    ``force``: the force (N) the tool presses with along it (the torque margin's ``F``;
    the loop sets it every period to the one measured).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        site: int,
        weights: tuple[float, float, float],
        normal: np.ndarray,
        torque_limit: np.ndarray,
        damping: float,
    ) -> None:
        self.model, self.site = model, site
        self.data = mujoco.MjData(model)
        self.w_p, self.w_i, self.w_f = weights
        self.normal = np.asarray(normal, dtype=float)
        self.normal6 = np.concatenate([self.normal, np.zeros(3)])
        self.torque_limit = np.asarray(torque_limit, dtype=float)
        self.lower, self.upper = model.jnt_range[:, 0].copy(), model.jnt_range[:, 1].copy()
        self.damping2 = damping * damping
        self.force = 0.0
        nv = model.nv
        self._jac = np.zeros((6, nv))
        self._x = np.zeros((1, nv))
        self._g = np.zeros(nv)

    @property
    def posture_only(self) -> bool:
        """Whether (R2) is the posture's term alone (the IK's own, cheaper, path)."""
        return self.w_i == 0.0 and self.w_f == 0.0

    def _update(self, q: np.ndarray) -> None:
        m, d = self.model, self.data
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_jacSite(m, d, self._jac[:3], self._jac[3:], self.site)

    def _effective_mass(self) -> float:
        """(R1) at the configuration of the last :meth:`_update` (kg)."""
        m, d = self.model, self.data
        mujoco.mj_crb(m, d)
        mujoco.mj_factorM(m, d)
        Jn = self.normal @ self._jac[:3]  # J_v' n
        mujoco.mj_solveM(m, d, self._x, Jn[None, :])
        return 1.0 / float(Jn @ self._x[0])

    def effective_mass(self, q: np.ndarray) -> float:
        """The tip's effective mass along the normal at joint angles ``q`` (R1), kg."""
        self._update(q)
        return self._effective_mass()

    def torque_ratio(self, q: np.ndarray, force: float) -> np.ndarray:
        """``tau_i / tau_max,i`` holding the arm at ``q`` and pressing with ``force`` (N)."""
        self._update(q)
        return self._torque_ratio(force)

    def _torque_ratio(self, force: float) -> np.ndarray:
        m, d = self.model, self.data
        mujoco.mj_rne(m, d, 0, self._g)  # at rest (this data's velocities stay zero): g(q)
        return (self._g + force * (self.normal @ self._jac[:3])) / self.torque_limit

    def cost(self, q: np.ndarray) -> float:
        """(R2) without its posture term (which has no need of the model)."""
        self._update(q)
        h = 0.0
        if self.w_i:
            h += self.w_i * math.log(self._effective_mass())
        if self.w_f:
            ratio = self._torque_ratio(self.force)
            h += self.w_f * force_margin(ratio, self._jac, self.normal6, self.damping2)
        return h

    def direction(self, q: np.ndarray, q_rest: np.ndarray, jac: np.ndarray) -> np.ndarray:
        """The step of (R2) at ``q`` toward its minimum along the null space ``v`` of ``jac``
        (the tip's 6 x 7 Jacobian at ``q``): the Newton step ``-v h_v / h_vv`` of the whole
        weighted cost (the posture's term exactly, ``w_p (q - q_rest) . v`` and ``w_p``;
        the model terms' derivatives by central differences), at most ``MAX_STEP`` long
        (and that long downhill where the cost is not convex along ``v``), and shortened so
        that no joint comes within ``LIMIT_MARGIN`` of its limit (nor moves further in
        where it is); a fraction of it per iteration (the IK's ``null_gain``) goes that
        fraction of the way. Only the weights' ratios matter."""
        v = np.linalg.svd(jac)[2][-1]
        ahead, here, behind = (self.cost(q + k * STEP * v) for k in (1.0, 0.0, -1.0))
        slope = (ahead - behind) / (2.0 * STEP) + self.w_p * float((q - q_rest) @ v)
        curvature = (ahead - 2.0 * here + behind) / STEP**2 + self.w_p
        newton = slope / curvature if curvature > 0 else math.copysign(MAX_STEP, slope)
        step = -min(max(newton, -MAX_STEP), MAX_STEP) * v
        return step * room(q, step, self.lower, self.upper)


def force_margin(ratio: np.ndarray, jac: np.ndarray, normal6: np.ndarray, damping2: float) -> float:
    """(R2)'s force-margin term: ``ln(sum_i ratio_i^2 n_6' (J J' + lambda^2 I)^-1 n_6) / 2``
    of the torque ratios ``ratio`` (``tau_i / tau_max,i``) and the 6 x n Jacobian ``jac``
    (``damping2``: ``lambda^2``)."""
    JJt = jac @ jac.T
    JJt.flat[::7] += damping2
    transmission = float(normal6 @ np.linalg.solve(JJt, normal6))
    return 0.5 * math.log(float(ratio @ ratio) * transmission)


def room(q: np.ndarray, step: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> float:
    """The fraction (0 to 1) of ``step`` from ``q`` that keeps every joint ``LIMIT_MARGIN``
    inside its limits ``lower`` and ``upper`` (rad), or moving back toward them."""
    up, low = upper - LIMIT_MARGIN - q, lower + LIMIT_MARGIN - q
    fraction = 1.0
    for d, u, lo in zip(step.tolist(), up.tolist(), low.tolist(), strict=True):
        if d > 0.0 and d > u:
            fraction = min(fraction, max(u, 0.0) / d)
        elif d < 0.0 and d < lo:
            fraction = min(fraction, max(lo / d, 0.0))
    return fraction
