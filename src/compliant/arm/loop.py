"""The compliant-motion loop on the arm: Cartesian compensation, IK, joint servo, MuJoCo.

The task frame is the world frame with ``y`` the surface normal. Per Section 2's
decoupling (:class:`compliant.control.cartesian.CartesianCompliance`), the normal axis is
force-controlled by the scenario's compensator and the others are position-controlled:
``X_c = (s_r, y_r +/- y_f, z0)`` with the orientation held.
Each control period: the wrist sensor's force (tool weight removed) through the sensor
model to the compensator, ``X_c`` through IK to the joint servo, then ``substeps``
physics steps, each applying the surface's force (docs/equations.md §6,
:class:`compliant.models.Surface`) at the tool tip.
"""

from __future__ import annotations

from collections.abc import Callable
from operator import attrgetter
from typing import Any

import mujoco
import numpy as np

from .._numeric import NonFiniteError, NonFiniteInputError
from ..control.base import Compensator
from ..control.cartesian import CartesianCompliance
from ..control.stage import ControlStage, as_stage
from ..models import ForceSensor, FreeSpace, ServoAxis, ServoAxisParams, Surface, force_jump
from ..sim import Result
from ..sim.loop import (
    PROGRESS_SAMPLES,
    SimulationDivergedError,
    add_target_columns,
    check_targets,
    run_info,
)
from .model import Arm
from .units import IN, LBF

__all__ = ["simulate_arm"]


def simulate_arm(
    controller: ControlStage | Compensator,
    arm: Arm,
    surface: Surface,
    sensor: ForceSensor,
    *,
    y_r: np.ndarray,
    s_r: np.ndarray,
    F_r: np.ndarray | None = None,
    F_target: np.ndarray | float | None = None,
    y0: float | None = None,
    probe: Any = None,
    meta: dict[str, Any] | None = None,
    progress: Callable[[float], None] | None = None,
) -> Result:
    """Run the arm over the samples of ``y_r`` (normal reference) and ``s_r`` (tangent).

    Inputs and outputs in the paper's units (inch, lbf). Returns a :class:`Result` with the
    columns of :func:`compliant.sim.simulate` plus ``s`` (tangent position), ``s_r``,
    ``s_error``, ``z``, ``orientation_error`` (degrees), the tool's orientation as a unit
    quaternion ``q_w, q_x, q_y, q_z`` (world frame: with ``s, x, z`` the tool's whole
    pose) and the joint torques ``tau_1`` ... ``tau_7`` (N m). With a ``probe`` (proximity
    control) no contact force acts: the probe turns the tip's position into the virtual
    force, and its record adds columns; an
    object ``attach``-ed to a mocap body is moved by its ``motion`` and read back from it.
    ``progress`` is told the simulated time (s) every ``PROGRESS_SAMPLES`` samples.
    """
    stage = as_stage(controller)
    dt = stage.dt
    check_targets(stage, F_r, F_target)
    n = len(y_r)
    t = np.arange(n) * dt
    x_e = surface.params.x_e
    z0 = arm.params.z0
    q_d = arm.start(np.array([s_r[0], x_e if y0 is None else y0, z0]))
    arm.place_surface(x_e, float(np.mean(s_r)), z0)
    time_only = not surface.params.strips
    k_e_sched = np.broadcast_to(surface.stiffness(t, 0.0), (n,)).tolist() if time_only else None
    sensor.reset()
    m, d = arm.model, arm.data
    cartesian = CartesianCompliance({"y": stage})  # Section 2: y force-controlled
    cartesian.reset()
    signals = attrgetter(*stage.signal_names)
    F_r_task, X_r, X_e, V = np.zeros(3), np.zeros(3), np.array([0.0, x_e, 0.0]), np.zeros(3)
    F_r_list = np.asarray(F_r if F_r is not None else np.zeros(n), dtype=float).tolist()
    y_r_list, s_r_list = np.asarray(y_r, float).tolist(), np.asarray(s_r, float).tolist()
    qd_d = np.zeros(m.nv)
    shaping = None
    if arm.params.normal_b > 0:  # the normal axis's servo dynamics: model (1) in free space
        shaping = ServoAxis(
            ServoAxisParams.from_ab(arm.params.normal_a, arm.params.normal_b, 1.0), FreeSpace(), dt
        )
    y_m, v_m = (x_e if y0 is None else y0), 0.0
    rows, logged, torques, attitude = [], [], [], []
    extras: list[dict[str, Any]] = []
    carrier = _carrier(arm, probe)
    margin = arm.null_task.w_f > 0  # the force-margin task is told the force pressed with
    m_n = None  # the effective mass along the normal at first contact (R1)
    if probe is not None:
        probe.reset()
    step1, step2, servo, tip_state = mujoco.mj_step1, mujoco.mj_step2, arm.servo, arm.tip_state
    contact_force = surface.force

    def push(y: float, v: float, k_e: float) -> float:
        """The surface's force (lbf) at the tip's normal position and velocity, applied."""
        nonlocal m_n
        F = contact_force(y, v, k_e)
        arm.apply_tip_force((0.0, -F, 0.0))
        if m_n is None and F > 0:
            m_n = arm.null_task.effective_mass(d.qpos)
        return F

    k = 0
    try:
        for k in range(n):
            if progress is not None and not k % PROGRESS_SAMPLES:
                progress(k * dt)
            step1(m, d)  # the period's first physics step: sense, control, command
            pos, vel = tip_state()
            y, v = float(pos[1]), float(vel[1])
            k_e = (
                k_e_sched[k]
                if k_e_sched is not None
                else float(surface.stiffness(t[k], float(pos[0])))
            )
            if probe is None:
                F = push(y, v, k_e)
                F_task = -arm.measured_force()  # compressive force, task (world) axes
                F_task[1] = F_meas = sensor.measure(float(F_task[1]))
            else:
                if carrier is not None:
                    probe.center = carrier(t[k])
                F, record = probe.sense(t[k], pos)
                F_task = np.array([0.0, F, 0.0])
                F_meas = F
                extras.append(record)
            if margin:
                arm.null_task.force = max(F_meas, 0.0) * LBF
            F_r_task[1] = F_r_list[k]
            X_r[:] = s_r_list[k], y_r_list[k], z0
            V[1] = v
            y_c = float(cartesian.step(F_task, X_r, F_r=F_r_task, X_e=X_e, V=V, X=pos)[1])
            if shaping is not None:
                y_m, v_m = shaping.advance(y_m, v_m, y_c, 0.0)
            else:
                y_m = y_c
            q_new = arm.reference(np.array([s_r_list[k], y_m, z0]), q_d, dt)
            qd_d = (q_new - q_d) / dt
            q_d = q_new
            x, z = pos[0::2].tolist()
            rows.append((y, v, y_c, stage.x_f, F, F_meas, k_e, x, z, arm.orientation_error()))
            logged.append(signals(stage.state))
            torques.append(arm.joint_torque)
            attitude.append(arm.tool_quaternion())
            servo(q_d, qd_d)
            step2(m, d)
            for _ in range(1, arm.substeps):  # the period's other physics steps
                step1(m, d)
                if probe is None:
                    push(*arm.tip_normal(), k_e)
                servo(q_d, qd_d)
                step2(m, d)
            if not np.isfinite(d.qacc).all():
                raise NonFiniteInputError("joint accelerations are not finite")
    except NonFiniteError as exc:
        raise SimulationDivergedError(
            f"the arm loop diverged at t = {k * dt:.4f} s ({exc})"
        ) from None
    data = np.array(rows, dtype=float)
    columns: dict[str, np.ndarray] = {
        "t": t,
        "x": data[:, 0],
        "v": data[:, 1],
        "x_r": np.asarray(y_r, dtype=float),
    }
    columns.update(x_c=data[:, 2], x_f=data[:, 3], k_e=data[:, 6], F=data[:, 4], F_meas=data[:, 5])
    add_target_columns(columns, stage, logged, F_r, F_target, n)
    columns.update(
        s=data[:, 7], s_r=np.asarray(s_r, dtype=float), z=data[:, 8], orientation_error=data[:, 9]
    )
    columns["s_error"] = columns["s"] - columns["s_r"]
    if probe is not None:
        for name in probe.columns:
            columns[name] = np.array([r[name] for r in extras], dtype=float)
    tau = np.array(torques)
    for i in range(tau.shape[1]):
        columns[f"tau_{i + 1}"] = tau[:, i]
    quaternion = np.array(attitude).reshape(n, 4)
    for i, name in enumerate(("q_w", "q_x", "q_y", "q_z")):
        columns[name] = quaternion[:, i]
    info = {
        **run_info(stage),
        "plant": "arm",
        "torque_limits": arm.torque_limit.tolist(),
        "peak_torque_ratio": float(np.max(np.abs(tau) / arm.torque_limit)),
        "null_space": arm.params.null_space,
        "effective_mass": arm.null_task.effective_mass(d.qpos) if m_n is None else m_n,
        "force_jump": float(force_jump(surface.params)),
    }
    return Result(columns, {**info, **(meta or {})})


def _carrier(arm: Arm, probe: Any) -> Any:
    """For an object attached to a mocap body: a function of ``t`` that moves the body along
    the object's motion and returns where the body is (inch)."""
    surface = getattr(probe, "surface", None)
    if surface is None or not surface.params.attach:
        return None
    m, d = arm.model, arm.data
    try:
        body = m.body(surface.params.attach)
    except KeyError:
        raise ValueError(
            f"proximity.object.attach: no body {surface.params.attach!r} in the arm model"
        ) from None
    mocap = int(body.mocapid[0])
    if surface.params.shape == "sphere":
        m.geom_size[m.body_geomadr[body.id], 0] = surface.params.radius * IN

    def carry(t: float) -> np.ndarray:
        if mocap >= 0:
            d.mocap_pos[mocap] = (surface.center + surface.offset(t)) * IN
            mujoco.mj_kinematics(m, d)
        return d.xpos[body.id] / IN

    return carry
