"""A simulated Franka that speaks libfranka's protocol: ``franky-sim`` with the scenario's
surface, served on 127.0.0.1 (``compliant robot-sim franka SCENARIO``).

``franky-sim`` (a MuJoCo FR3 behind libfranka's network protocol) is used as shipped,
with five changes, each made by subclassing or wrapping, none by editing it:

- **the surface**: a plane across the scenario's normal (the task frame's z, tilted as
  the scenario says), ``environment.x_e`` (m) beyond the tool's start pose, pushing on
  the tool centre point with ``F = k_e d + c_e d'`` (penetration ``d``, the damper only
  while moving in) and dragging it with Coulomb's friction ``environment.friction F``
  against its motion in the plane (below 1 mm/s proportionally to the speed), applied
  to the hand through MuJoCo's ``xfrc_applied`` each physics step. ``environment.strips``
  lie along the task frame's x from the start pose (the path's, from the contact point),
  their edges ``strip_width`` wide. ``environment.misalign`` turns the plane from the
  task frame (through the same point); a ``[tool]`` of some ``radius`` meets it with a
  flat face across the hand's z (:mod:`compliant.models.face`: its moments on the hand,
  about the tool centre point, reported with the force; the stiffness the one under the
  face's centre). MuJoCo's own soft contact is nearly rigid
  whatever its ``solref``, so its stiffness would not be the scenario's; this one is, in
  N/m. ``environment.changes`` times count from the first contact of a press (a contact
  after more than 0.5 s without one starts a new press), so that "the stiffness drops
  4x at 2.5 s" means 2.5 s into the press;
- **the wrench**: ``O_F_ext_hat_K`` (zero as shipped) reports the surface's force, as the
  force the tool applies (libfranka's convention, the counter-force of the contact), and
  the weight of a ``[tool]`` load (the scenario's): a body of its mass at the tool centre
  point's frame, added to the hand before the model is compiled, whose wrench on the
  hand MuJoCo's force and torque sensors read (moments about the tool centre point), a
  load the controller was not told of (franky-sim's gravity compensation omits it),
  averaged over the last four physics steps (franky-sim's joint PD, explicit at the
  physics rate, rings a loaded hand at 500 Hz, some 6 m/s^2 for a micrometre once the
  tool is turned: no robot's filtered estimate passes that);
- **the pose**: franky-sim 1.0.4 reports the commanded pose as ``O_T_EE`` (its forward
  kinematics returns a reference that the next call overwrites); it is copied here, so
  ``O_T_EE`` is the measured pose;
- **the start**: the arm stands at ``robot.start_joints`` if given (franky-sim's own start
  pose if not);
- **loopback only**: its UDP socket is bound to 127.0.0.1 (as shipped, to all
  interfaces); its TCP ports (1337 robot, 1338 gripper) are bound to 127.0.0.1.

Physics runs at 1 kHz paced on absolute deadlines (the shipped pacing sleeps 1 ms after
each step and drifts behind real time).
"""

from __future__ import annotations

import math
import socket
import threading
from collections.abc import Callable
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from .._numeric import cross3
from ..models.environment import strips_at
from ..models.face import Face
from .elbow import LOWER, UPPER, require_joints
from .params import require_face
from .realtime import paced

__all__ = ["HOST", "TCP_OFFSET", "serve"]

HOST = "127.0.0.1"
TCP_OFFSET = 0.1034  # m: the FR3 hand's tool centre point beyond the hand frame, along its z
RESTART_SECONDS = 0.5  # s out of contact after which a contact is a new press
STICK_SPEED = 1e-3  # m/s: below this tangent speed, friction is proportional to it
LOAD_STEPS = 4  # physics steps (ms) a [tool] load's wrench is averaged over


class Surface:
    """The scenario's surface as a force on the tool centre point (module docstring)."""

    def __init__(self, scenario: Any) -> None:
        env = scenario.surface
        frame = scenario.robot.frame
        self.direction, self.tangent = frame[:, 2], frame[:, 0]
        turn = np.radians(env.misalign[0]) * frame[:, 0] + np.radians(env.misalign[1]) * frame[:, 1]
        self.normal = Rotation.from_rotvec(turn).apply(self.direction)  # the plane's, into it
        tool = scenario.tool
        self.face = Face(tool.radius) if tool is not None and tool.radius > 0.0 else None
        self.gap = float(env.x_e)  # m beyond the start pose, along the normal
        self.k_en, self.c_e = float(env.k_en), float(env.c_e)
        self.friction = float(env.friction)
        self.changes = sorted((float(t), float(k)) for t, k in env.changes)
        self.env = env
        self.plane: float | None = None  # the surface along the normal (m), set at start
        self.start: np.ndarray | None = None  # the tool centre point at start (m)
        self.contact_time: float | None = None  # sim time of the first contact
        self.force = np.zeros(3)  # on the robot, base frame (N)
        self.moment = np.zeros(3)  # on the robot about the tool centre point, base frame (N m)
        self.time = 0.0
        self.left = 0.0
        self._hand: int | None = None

    def stiffness(self, tcp: np.ndarray) -> float:
        """``k_en`` now (N/m) at the tool centre point ``tcp``: the schedule counts from
        the first contact, the strips lie along the task frame's x from the start."""
        k = self.k_en
        if self.contact_time is not None:
            for t, k_new in self.changes:
                if self.time - self.contact_time >= t:
                    k = k_new
        if self.env.strips:
            k = float(strips_at(self.env, k, float(self.tangent @ (tcp - self.start))))
        return k

    def __call__(self, sim: Any) -> None:
        import mujoco

        m, d = sim.model, sim.data
        if self._hand is None:
            self._hand = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "robot0_hand")
        h = self._hand
        self.time = float(d.time)
        R = d.xmat[h].reshape(3, 3)
        tcp = d.xpos[h] + R[:, 2] * TCP_OFFSET
        if self.plane is None:  # the plane through the point gap beyond the start
            self.start = tcp.copy()
            self.plane = float(self.normal @ (tcp + self.gap * self.direction))
        depth = float(self.normal @ tcp) - self.plane
        k = self.stiffness(tcp) if self.face is not None or depth > 0.0 else 0.0
        spring, moment = (
            (k * depth, np.zeros(3))
            if self.face is None
            else self.face.press(depth, R, self.normal, k)
        )
        if spring <= 0.0:
            if self.contact_time is not None and self.time - self.left > RESTART_SECONDS:
                self.contact_time = None  # a new press: the schedule starts again
            if self.force.any() or self.moment.any():
                d.xfrc_applied[h] = 0.0
                self.force, self.moment = np.zeros(3), np.zeros(3)
            return
        if self.contact_time is None:
            self.contact_time = self.time
        self.left = self.time  # the last time in contact
        v = np.zeros(6)
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, h, v, 0)  # [angular, linear]
        velocity = v[3:] + cross3(v[:3], tcp - d.xpos[h])
        rate = float(self.normal @ velocity)
        push = max(spring + (self.c_e * rate if rate > 0 else 0.0), 0.0)
        self.force, self.moment = -push * self.normal, moment
        if self.friction:
            slide = velocity - rate * self.normal  # in the plane
            speed = float(np.sqrt(slide @ slide))
            self.force = self.force - self.friction * push * slide / max(speed, STICK_SPEED)
        d.xfrc_applied[h, :3] = self.force
        d.xfrc_applied[h, 3:] = cross3(tcp - d.xipos[h], self.force) + moment  # about the COM


class Load:
    """A ``[tool]`` load on the hand (module docstring): its body and sensors, added to
    franky-sim's scene before it is compiled, and the wrench they read."""

    def __init__(self, sim: Any, tool: Any) -> None:
        import xml.etree.ElementTree as ET

        hand = next(b for b in sim.worldbody.iter("body") if b.get("name") == "robot0_hand")
        body = ET.SubElement(hand, "body", name="robot0_load", pos=f"0 0 {TCP_OFFSET}")
        inertia = " ".join([f"{1e-3 * tool.mass}"] * 3)
        com = " ".join(map(str, tool.com))
        ET.SubElement(body, "inertial", pos=com, mass=str(tool.mass), diaginertia=inertia)
        ET.SubElement(body, "site", name="robot0_load_ft")
        sensors = ET.SubElement(sim.scene, "sensor")
        ET.SubElement(sensors, "force", name="robot0_load_force", site="robot0_load_ft")
        ET.SubElement(sensors, "torque", name="robot0_load_torque", site="robot0_load_ft")
        self.readings = [np.zeros(6)] * LOAD_STEPS  # the last physics steps' readings

    def __call__(self, sim: Any) -> None:
        """Each physics step: the hand's wrench on the load, as MuJoCo's sensors read it
        (base frame, about the tool centre point)."""
        d = sim.data
        R = d.site("robot0_load_ft").xmat.reshape(3, 3)
        f, tau = d.sensor("robot0_load_force").data, d.sensor("robot0_load_torque").data
        self.readings = [*self.readings[1:], np.concatenate([R @ f, R @ tau])]

    def wrench(self) -> np.ndarray:
        """The wrench the load applies through the tool (base frame, N and N m about the tool
        centre point), averaged over the last :data:`LOAD_STEPS` physics steps."""
        return np.mean(self.readings, axis=0)


def _robot_class(base: type, surface: Surface, load: Load | None) -> type:
    """franky-sim's robot, reporting the measured pose and the surface's wrench (and the
    load's, if any)."""

    class Robot(base):
        def kinematics(self, q: Any) -> Any:
            return super().kinematics(q).copy()  # not the reference the next call overwrites

        @property
        def state(self) -> Any:
            s = super().state
            applied = np.zeros(6)  # the wrench the tool applies, at the tool centre point
            applied[:3] = -surface.force  # on the surface
            applied[3:] = -surface.moment
            if load is not None:
                applied += load.wrench()
            R = self.kinematics(np.array(self._get_state().q)).rotation
            local = np.concatenate([R.T @ applied[:3], R.T @ applied[3:]])
            return s.replace(O_F_ext_hat_K=tuple(applied.tolist()), K_F_ext_hat_K=tuple(local))

    return Robot


def _loopback_udp() -> None:
    """Bind franky-sim's per-client UDP socket to 127.0.0.1 (it binds all interfaces)."""
    import franky_sim.franka_server as server

    if getattr(server.FrankaServer, "_compliant_loopback", False):
        return
    setup = server.FrankaServer._setup_udp_connection

    def _setup_udp_connection(self: Any, network_udp_port: int) -> None:
        setup(self, network_udp_port)
        self._FrankaServer__udp_socket.close()
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        sock.bind((HOST, 0))
        sock.setblocking(False)
        self._FrankaServer__udp_socket = sock
        self._FrankaServer__udp_receiver = server.NonBlockingReceiver(sock)

    server.FrankaServer._setup_udp_connection = _setup_udp_connection
    server.FrankaServer._compliant_loopback = True


def serve(
    scenario: Any,
    *,
    stop: threading.Event,
    ready: Callable[[str], None] = print,
    freeze_wrench_after: float = math.inf,
) -> None:
    """Serve a simulated Franka with ``scenario``'s surface on 127.0.0.1 until ``stop``.

    ``ready`` is told the address once clients may connect. ``freeze_wrench_after`` (s
    of simulated time after the first contact): from then on the reported wrench no
    longer changes, a stale force stream, for testing a loop's watchdog.
    """
    from franky_sim import SimulationServer
    from franky_sim.mujoco_simulator import MujocoSimulator

    require_face(scenario)
    _loopback_udp()
    surface = Surface(scenario)
    require_joints(scenario.robot)
    joints = scenario.robot.start_joints
    for i, (q, low, high) in enumerate(zip(joints, LOWER, UPPER, strict=False)):
        if not low <= q <= high:
            raise ValueError(
                f"robot.start_joints: joint {i + 1} at {q:g} rad is outside the Franka's "
                f"limits ({low:g} to {high:g} rad)"
            )
    with MujocoSimulator() as sim:
        robot = sim.add_robot(**({"initial_q": joints} if joints else {}))
        tool = scenario.tool
        load = Load(sim, tool) if tool is not None and tool.mass > 0.0 else None
        robot.__class__ = _robot_class(type(robot), surface, load)
        sim.register_pre_step_callback(surface)
        if load is not None:
            sim.register_pre_step_callback(load)
        frozen: dict[str, Any] = {}
        if math.isfinite(freeze_wrench_after):
            state = type(robot).state

            def stale(self: Any) -> Any:
                s = state.fget(self)
                t = surface.contact_time
                if t is not None and surface.time - t >= freeze_wrench_after:
                    return s.replace(O_F_ext_hat_K=frozen.setdefault("w", s.O_F_ext_hat_K))
                return s

            robot.__class__ = type("StaleRobot", (type(robot),), {"state": property(stale)})
        with SimulationServer(sim, hostname_candidates=[HOST]) as server:
            ready(f"{HOST}")
            paced(lambda: server.run_once(realtime=False), 0.001, stop)
