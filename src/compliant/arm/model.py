"""The 7-DOF arm: its MJCF, the stiff joint servo, the wrist sensor and the tool-tip force.

MuJoCo works in SI; this module converts to and from the paper's inch and pound-force
through :mod:`compliant.arm.units` only.
"""

from __future__ import annotations

import math
from importlib import resources

import mujoco
import numpy as np

from .._numeric import cross3
from .kinematics import InverseKinematics
from .params import ArmParams
from .redundancy import NullSpaceTask, null_weights
from .units import IN, LBF

__all__ = ["Arm", "ArmParams"]


class Arm:
    """The simulated arm: model, data, joint servo, IK, wrist sensor and tip force.

    The task frame is the world frame: ``y`` is the surface normal (positive into the
    surface), ``x`` the tangent direction, ``z`` up. ``data`` is the simulation's state:
    its contents change, never the object (the per-step methods hold views of its arrays).
    """

    def __init__(
        self, params: ArmParams, control_dt: float, gravity: np.ndarray | None = None
    ) -> None:
        xml = resources.files("compliant.arm").joinpath("k1607.xml").read_text()
        self.model = m = mujoco.MjModel.from_xml_string(xml)
        m.opt.timestep = params.physics_dt
        if gravity is not None:  # m/s^2, world frame (the model's: -z)
            m.opt.gravity[:] = gravity
        ratio = control_dt / params.physics_dt
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise ValueError(
                f"control period {control_dt} is not a multiple of physics_dt {params.physics_dt}"
            )
        self.substeps = round(ratio)
        self.params = params
        self._data = mujoco.MjData(m)
        self.tip = m.site("tip").id
        self.ft = m.site("ft").id
        self.tool = m.body("tool").id
        self.payload = m.body("payload").id
        self.surface_body = m.body("surface").mocapid[0]
        self.gear = m.actuator_gear[:, 0].copy()
        self.torque_limit = self.gear * m.actuator_ctrlrange[:, 1]
        self.tool_weight = -m.body_mass[self.tool] * m.opt.gravity  # N: what holds the tool
        self.kp, self.kd = params.omega**2, 2.0 * params.zeta * params.omega
        self.null_task = NullSpaceTask(
            m,
            self.tip,
            null_weights(params.null_space, params.null_weights),
            np.array([0.0, 1.0, 0.0]),  # the normal: +y
            self.torque_limit,
            params.ik_damping,
        )
        self.ik = InverseKinematics(
            m, "tip", damping=params.ik_damping, null_gain=params.null_gain, task=self.null_task
        )
        self.posture = np.array(params.posture)
        self.rotation = np.array(
            [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]]
        )  # tool z = +y
        self._accel, self._e, self._de = np.zeros(m.nv), np.zeros(m.nv), np.zeros(m.nv)
        self._jacp = np.zeros((3, m.nv))
        d = self.data  # views the per-step methods read and write (its arrays never move)
        self._tip_pos, self._tool_com = d.site_xpos[self.tip], d.xipos[self.tool]
        self._qpos, self._qvel, self._bias, self._ctrl = d.qpos, d.qvel, d.qfrc_bias, d.ctrl
        self._damping, self._wrench = m.dof_damping, d.xfrc_applied[self.tool]
        self._tip_mat3, self._ft_mat3 = (d.site_xmat[s].reshape(3, 3) for s in (self.tip, self.ft))
        self._sensed_force = d.sensordata[:3]

    @property
    def data(self) -> mujoco.MjData:
        """The simulation's state (read-only: the per-step methods hold views of it)."""
        return self._data

    def solve(
        self,
        position_in: np.ndarray,
        q_guess: np.ndarray,
        iterations: int = 1,
        rotation: np.ndarray | None = None,
    ) -> np.ndarray:
        """Joint angles for a tip position in inches and the tool's ``rotation`` (world
        frame; default: held along +y)."""
        R = self.rotation if rotation is None else rotation
        return self.ik.solve(q_guess, np.asarray(position_in) * IN, R, self.posture, iterations)

    def reference(
        self,
        position_in: np.ndarray,
        q_d: np.ndarray,
        dt: float,
        rotation: np.ndarray | None = None,
    ) -> np.ndarray:
        """The next joint reference toward the IK solution, no joint faster than ``joint_speed``.

        A longer step is scaled down as a whole, so that the joints stay coordinated and the
        tool keeps to its Cartesian path.
        """
        delta = self.solve(position_in, q_d, rotation=rotation) - q_d
        largest = float(np.abs(delta).max())
        limit = self.params.joint_speed * dt
        return q_d + (delta if largest <= limit else delta * (limit / largest))

    def start(self, position_in: np.ndarray) -> np.ndarray:
        """Put the arm at rest with its tip at ``position_in``; returns the joint angles."""
        target = np.asarray(position_in, dtype=float) * IN
        q = self.ik.solve(self.posture, target, self.rotation, self.posture, 400, null_gain=0.1)
        q = self.ik.solve(q, target, self.rotation, self.posture, 50, null_gain=0.0)
        if np.linalg.norm(self.ik.pose(q)[0] - target) / IN > 1e-3:
            where = ", ".join(f"{float(v):g}" for v in position_in)
            raise ValueError(
                f"the arm cannot reach ({where}) in with the tool along +y "
                f"(null_space {self.params.null_space!r})"
            )
        d = self.data
        mujoco.mj_resetData(self.model, d)
        d.qpos[:] = q
        mujoco.mj_forward(self.model, d)
        d.act[:] = np.clip(
            d.qfrc_bias / self.gear,
            -self.model.actuator_ctrlrange[:, 1],
            self.model.actuator_ctrlrange[:, 1],
        )  # the drives start holding the arm against gravity
        mujoco.mj_forward(self.model, d)
        return q

    def place_surface(self, y_e_in: float, s_in: float, z_in: float) -> None:
        """Draw the reaction surface at ``y = y_e`` (drawing only: no MuJoCo contact)."""
        self.data.mocap_pos[self.surface_body] = [s_in * IN, y_e_in * IN + 0.02, z_in * IN]

    def tip_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Tip position (in) and velocity (in/s); needs ``mj_step1`` (or forward) first."""
        mujoco.mj_jacSite(self.model, self.data, self._jacp, None, self.tip)
        return self._tip_pos / IN, (self._jacp @ self._qvel) / IN

    def tip_normal(self) -> tuple[float, float]:
        """The tip's position and velocity along the normal ``y`` (in, in/s): what
        :meth:`tip_state` gives there."""
        mujoco.mj_jacSite(self.model, self.data, self._jacp, None, self.tip)
        velocity = self._jacp @ self._qvel  # the whole product: its row rounds as tip_state's
        return float(self._tip_pos[1]) / IN, float(velocity[1]) / IN

    def apply_tip_force(
        self,
        force_lbf: tuple[float, float, float] | np.ndarray,
        moment: np.ndarray | None = None,
    ) -> None:
        """An external force (lbf, world frame) at the tool tip, and a ``moment`` (N m,
        world frame) if given, as a wrench at the tool's COM."""
        fx, fy, fz = (float(v) * LBF for v in force_lbf)
        px, py, pz = self._tip_pos.tolist()
        cx, cy, cz = self._tool_com.tolist()
        rx, ry, rz = px - cx, py - cy, pz - cz
        self._wrench[:] = (fx, fy, fz, ry * fz - rz * fy, rz * fx - rx * fz, rx * fy - ry * fx)
        if moment is not None:
            self._wrench[3:] += moment

    def measured_force(self) -> np.ndarray:
        """External force on the tool (lbf, world frame) from the wrist F/T sensor.

        The sensor reports the force of the wrist on the tool in its own frame; the
        external force is minus that, rotated to the world, with the tool's weight removed.
        """
        return -(self._ft_mat3 @ self._sensed_force - self.tool_weight) / LBF

    def carry(self, mass: float, com: np.ndarray) -> None:
        """Give the tool a load of ``mass`` (kg) centred at ``com`` (m, the tip's frame),
        which the tool's weight (:attr:`tool_weight`) does not include: the F/T sensor reads
        it, as a tool the controller was not told of. Before :meth:`start` (this resets
        the state)."""
        m = self.model
        m.body_mass[self.payload] = mass
        m.body_ipos[self.payload] = com
        m.body_inertia[self.payload] = 1e-4 * mass  # kg m^2: a small body
        mujoco.mj_setConst(m, self.data)

    def external_wrench(self) -> np.ndarray:
        """External wrench on the tool (N, N m, world frame; moments about the tip) from the
        wrist F/T sensor, the tool's weight removed (its load's, :meth:`carry`, not).

        The sensor reads the wrist's wrench on the tool in its frame, moments about itself;
        the external one balances it and the tool's weight (at rest)."""
        d = self.data
        R = d.site_xmat[self.ft].reshape(3, 3)
        at = d.site_xpos[self.ft]
        f = -(R @ d.sensordata[:3] - self.tool_weight)
        held = cross3(d.xipos[self.tool] - at, -self.tool_weight)  # the tool's weight
        moment = -(R @ d.sensordata[3:6] + held)
        return np.concatenate([f, moment + cross3(at - d.site_xpos[self.tip], f)])

    def servo(self, q_d: np.ndarray, qd_d: np.ndarray) -> None:
        """Computed-torque joint servo with gravity, bias and viscous-friction compensation.

        ``tau = M (k_p (q_d - q) + k_d (q_d' - q')) + bias + damping q'``; dry friction is
        not compensated (stiction), torques saturate at the motors' limits.
        """
        e, de, accel = self._e, self._de, self._accel
        np.subtract(q_d, self._qpos, out=e)
        np.multiply(e, self.kp, out=e)
        np.subtract(qd_d, self._qvel, out=de)
        np.multiply(de, self.kd, out=de)
        np.add(e, de, out=e)
        mujoco.mj_mulM(self.model, self.data, accel, e)
        np.add(accel, self._bias, out=accel)
        np.multiply(self._damping, self._qvel, out=de)
        np.add(accel, de, out=accel)
        np.divide(accel, self.gear, out=self._ctrl)

    def orientation_error(self) -> float:
        """Angle (degrees) between the tool's orientation and the held one."""
        cos = (float((self._tip_mat3 * self.rotation).sum()) - 1.0) / 2.0
        return math.degrees(math.acos(min(1.0, max(-1.0, cos))))

    def tool_quaternion(self) -> np.ndarray:
        """The tool's orientation in the world frame, a unit quaternion ``(w, x, y, z)``."""
        q = np.empty(4)
        mujoco.mju_mat2Quat(q, self.data.site_xmat[self.tip])
        return q

    @property
    def joint_torque(self) -> np.ndarray:
        """Motor torques at the joints (N m), after the drives' lag and saturation."""
        return self.data.qfrc_actuator.copy()
