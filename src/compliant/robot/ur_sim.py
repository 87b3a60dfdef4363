"""An emulated Universal Robots controller for ``ur_rtde``: RTDE, the dashboard server and
the control script's register protocol, on 127.0.0.1 (``compliant robot-sim ur SCENARIO``).

Written from UR's public RTDE guide (:mod:`compliant.robot.rtde`) and from what the
unmodified ``ur_rtde`` 1.6.5 client needs of a controller (docs/robots.md lists each
message). It serves:

- **RTDE** (30004): protocol version 2, controller version 5.11.1 (an e-Series, 500 Hz;
  or 3.15.7, a CB3 at 125 Hz),
  output recipes of any variables it knows (``NOT_FOUND`` otherwise), input recipes
  numbered from 1 per connection, start and pause, and the outputs streamed from their own
  thread every period (never a gap: the client drops a connection silent for 2.5 s);
- **the dashboard** (29999): the banner, ``PolyscopeVersion``, ``get serial number``,
  ``is in remote control``, ``stop``;
- **the control script** (30003): the script ``ur_rtde`` uploads is received, not run;
  its register protocol is emulated (``output_int_register_0``: 0 not ready, 1 ready, 2
  done; ``runtime_state`` 2 while it plays): servoL (24), servoStop (16), zeroFtSensor (8),
  setWatchdog (35, a stop after ``1/f`` s without an input package), stopScript (255),
  clear (0); any other command is answered done and ignored.

The arm behind it is the project's 7-DOF MuJoCo arm (:class:`compliant.arm.Arm`) and a
surface of the scenario's stiffness. The base frame of the UR is mapped rigidly onto the
arm's task frame: the scenario's normal onto the arm's ``+y`` (into the surface), the
tool's start pose (:data:`START_POSITION`, the tool along the normal) onto the arm's tip
at :data:`TIP_START`. Each
period the servoL target goes, as on the arm loop, through the normal axis's servo
dynamics (1) in free space (``ARM``: ``a = 40`` 1/s, ``b = 400`` 1/s^2, 20 rad/s,
critically damped, a UR's position loop), then IK (to the target's orientation) and the
stiff joint servo, over MuJoCo steps of 0.5 ms, under the scenario's ``robot.gravity``
(base frame, turned into the arm's); at every step the surface ``environment.x_e`` m
beyond the tool's start pushes on the tip (``F = k_e d + c_e d'``, N/m; the
``environment.changes`` count from the first contact of a press, as the simulated
Franka's). ``actual_TCP_pose`` and ``actual_TCP_speed`` are the tip's after the period's
last MuJoCo step (its orientation's drift from the held one included),
``environment.misalign`` turns the plane from the task frame (through the same point),
and a ``[tool]`` of some ``radius`` meets it with a flat face (:mod:`compliant.models.face`:
its moments on the tip, the stiffness the one under the face's centre),
``actual_TCP_force`` the wrist F/T sensor's external wrench at that step (base frame,
moments about the TCP; the tool's own weight removed, its inertia not, and a ``[tool]``
load, the scenario's, read as a tool the controller was not told of); ``zeroFtSensor``
zeroes it in the sensor's frame, which turns with the tool.
"""

from __future__ import annotations

import math
import socket
import struct
import threading
from collections.abc import Callable
from typing import Any

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

from ..arm import IN, LBF, Arm, ArmParams
from ..models import FreeSpace, ServoAxis, ServoAxisParams, Surface, SurfaceParams
from ..models.face import Face
from . import rtde
from .params import require_face
from .realtime import paced
from .ur import matrix_rotvec, rotvec_matrix

__all__ = [
    "ARM",
    "CONTROLLERS",
    "HOST",
    "START_POSITION",
    "TIP_START",
    "URSim",
    "base_to_task",
    "serve",
    "start_rotation",
]

HOST = "127.0.0.1"
#: The controllers it can answer as: version (RTDE's ``v``), PolyScope's, rate (Hz).
CONTROLLERS = {
    "e-series": ((5, 11, 1, 108318), "URSoftware 5.11.1.108318 (Mar 22 2021)", 500.0),
    "cb3": ((3, 15, 7, 106331), "URSoftware 3.15.7.106331 (Sep 28 2021)", 125.0),
}
#: The arm's position controller: its normal axis a UR's servo, 20 rad/s critically damped;
#: its joints as fast as 1 rad/s (a UR's reach pi).
ARM = ArmParams(normal_a=40.0, normal_b=400.0, joint_speed=1.0)
#: The tool's start position (m, base frame); the tool points along the normal (down, a
#: half turn about x, for "-z"): :func:`start_rotation`.
START_POSITION = (0.4, 0.1, 0.3)
TIP_START = (0.0, -23.0, ARM.z0)  # in: where the start pose puts the arm's tip, arm frame
RESTART_SECONDS = 0.5  # s out of contact after which a contact is a new press
STICK_SPEED = 1e-3  # m/s: below this tangent speed, friction is proportional to it
SCRIPT_END = b"# NODE_CONTROL_LOOP_ENDS\nend\n"

READY, DONE = 1, 2  # output_int_register_0
STOPPED, PLAYING = 1, 2  # runtime_state
SERVOL, SERVO_STOP, ZERO_FT, WATCHDOG, STOP_SCRIPT = 24, 16, 8, 35, 255


def start_rotation(normal: np.ndarray) -> Rotation:
    """The tool's start orientation: its z axis along ``normal`` (base frame), the
    smallest turn from the tool pointing down (a half turn about x)."""
    down = Rotation.from_rotvec([math.pi, 0.0, 0.0])
    turn = Rotation.align_vectors([normal], [[0.0, 0.0, -1.0]])[0]
    return turn * down


def base_to_task(frame: np.ndarray) -> np.ndarray:
    """The rotation from the UR's base frame to the arm's frame that takes the scenario's
    task frame (columns ``t1``, ``t2``, ``n``, base frame: :attr:`RobotParams.frame`) to
    the arm's: the normal into the surface to the arm's ``+y``, ``t1`` to its ``+x``
    (rows ``t1, n, t1 x n``)."""
    t1, n = frame[:, 0], frame[:, 2]
    return np.array([t1, n, np.cross(t1, n)])


class _Contact:
    """The surface on the arm's tip where it is not the point on a plane across the arm's
    ``+y`` (module docstring): a plane turned by ``environment.misalign``, a flat face.
    Arm frame, m, N."""

    def __init__(self, env: Any, tool: Any) -> None:
        radius = 0.0 if tool is None else tool.radius
        self.face = Face(radius) if radius > 0.0 else None
        self.general = self.face is not None or any(env.misalign)
        t1, n = np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])  # the task's, arm frame
        t2 = np.cross(n, t1)
        turn = np.radians(env.misalign[0]) * t1 + np.radians(env.misalign[1]) * t2
        self.n = Rotation.from_rotvec(turn).apply(n)  # the plane's normal, into it
        self.point = np.array(TIP_START) * IN + float(env.x_e) * n  # a point of the plane
        self.c_e, self.friction = float(env.c_e), float(env.friction)
        self.F = 0.0  # the last normal force (N)

    def wrench(
        self, tip: np.ndarray, velocity: np.ndarray, R: np.ndarray, k_e: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """The surface's force (N) and moment (N m, about the tip) on the tip at position
        ``tip`` (m) moving at ``velocity`` (m/s), the TCP's orientation ``R`` (its z the
        face's normal), ``k_e`` (N/m) under it: the spring (C1), (C2), the damper while
        moving in, Coulomb's friction along the plane."""
        n = self.n
        depth, rate = float(n @ (tip - self.point)), float(n @ velocity)
        if self.face is None:
            F, moment = max(k_e * depth, 0.0), np.zeros(3)
        else:
            F, moment = self.face.press(depth, R, n, k_e)
        if F > 0.0 and rate > 0.0:
            F += self.c_e * rate
        self.F = F
        force = -F * n
        if self.friction and F > 0.0:
            slide = velocity - rate * n
            force -= self.friction * F * slide / max(float(np.sqrt(slide @ slide)), STICK_SPEED)
        return force, moment


class URSim:
    """The emulated controller and its arm (module docstring), stepped every period
    (``period``: the controller's, unless given: :mod:`compliant.robot.arm_robot`)."""

    def __init__(
        self,
        scenario: Any,
        *,
        controller: str = "e-series",
        freeze_wrench_after: float = math.inf,
        period: float | None = None,
    ) -> None:
        require_face(scenario)
        env = scenario.surface
        params = SurfaceParams(
            x_e=float(env.x_e),
            k_en=float(env.k_en),
            c_e=float(env.c_e),
            changes=env.changes,
            strips=env.strips,
            strip_width=float(env.strip_width),
        )
        self.surface = Surface(params)
        self.version, self.polyscope, frequency = CONTROLLERS[controller]
        self.period = 1.0 / frequency if period is None else period  # s: the controller's
        self.frame = base_to_task(scenario.robot.frame)
        self.arm = Arm(ARM, self.period, gravity=self.frame @ np.array(scenario.robot.gravity))
        self.start_rotation = start_rotation(self.frame[1])
        # the TCP's frame in the tip's (a constant turn: the tip holds arm.rotation at start)
        self._start_matrix = self.start_rotation.as_matrix()
        self.tcp_in_tip = self.arm.rotation.T @ self.frame @ self._start_matrix
        tool = scenario.tool
        if tool is not None and tool.mass > 0.0:
            self.arm.carry(tool.mass, self.tcp_in_tip @ np.array(tool.com))
        self.q_d = self.arm.start(np.array(TIP_START))
        self.qd_d = np.zeros(self.arm.model.nv)
        self.normal = ServoAxis(
            ServoAxisParams.from_ab(ARM.normal_a, ARM.normal_b, 1.0), FreeSpace(), self.period
        )
        self.y_m, self.v_m = TIP_START[1], 0.0  # the normal servo's output (in, in/s)
        self.friction = float(env.friction)
        self.contact = _Contact(env, tool)
        self.freeze_wrench_after = freeze_wrench_after
        self.lock = threading.RLock()
        self.time = 0.0
        self._turned: tuple[tuple[float, ...], np.ndarray | None] = ((), None)
        self._t = 0.0  # s since the press began (the stiffness schedule's time)
        self.start = np.array([*START_POSITION, *self.start_rotation.as_rotvec()])
        self.target = self.start.copy()
        self.force = np.zeros(6)  # the wrist sensor's external wrench on the tool, base frame
        self.offset = np.zeros(6)  # zeroFtSensor's, in the TCP's frame (the sensor turns)
        self.F = 0.0  # the surface's force on the tip (N)
        self.contact_time: float | None = None
        self.left = 0.0
        self.runtime_state = STOPPED
        self.int_out = [0] * 48
        self.double_out = [0.0] * 48
        self.int_in = [0] * 48
        self.double_in = [0.0] * 48
        self.executing = False
        self.watchdog: float | None = None  # s allowed between input packages
        self.last_input = 0.0
        self.frozen: np.ndarray | None = None
        self._jacr = np.zeros((3, self.arm.model.nv))
        self._observe()
        self.force = self._wrench()  # at rest, as the arm starts

    # -- the arm ------------------------------------------------------------------------

    def _stiffness(self) -> float:
        self._t = 0.0 if self.contact_time is None else self.time - self.contact_time
        return float(self.surface.stiffness(self._t))

    def step(self) -> None:
        """One controller period: the watchdog, the arm toward the target, the surface."""
        with self.lock:
            self.time += self.period
            if self.watchdog is not None and self.time - self.last_input > self.watchdog:
                self._end_program()  # the controller stops the program, the arm holds
            self._move(self._stiffness())
            self._observe()
            if self.F > 0.0:
                if self.contact_time is None:
                    self.contact_time = self.time  # a press begins: the schedule's origin
                self.left = self.time
            elif self.contact_time is not None and self.time - self.left > RESTART_SECONDS:
                self.contact_time = None
            wrench = self._wrench()
            t = self.contact_time
            if t is not None and self.time - t >= self.freeze_wrench_after:
                if self.frozen is None:
                    self.frozen = wrench
                wrench = self.frozen
            self.force = wrench

    def _wrench(self) -> np.ndarray:
        """The wrist sensor's external wrench now, base frame (N, N m about the TCP)."""
        external = self.arm.external_wrench()
        return np.concatenate([self.frame.T @ external[:3], self.frame.T @ external[3:]])

    def _move(self, k_e: float) -> None:
        """The target through the normal servo (1), IK and the joint servo, one period of
        MuJoCo steps with the surface's force on the tip (as the arm loop's)."""
        arm, m, d = self.arm, self.arm.model, self.arm.data
        goal = np.array(TIP_START) + self.frame @ (self.target[:3] - self.start[:3]) / IN
        self.y_m, self.v_m = self.normal.advance(self.y_m, self.v_m, float(goal[1]), 0.0)
        goal[1] = self.y_m
        q_new = arm.reference(goal, self.q_d, self.period, self._tip_rotation())
        self.qd_d = (q_new - self.q_d) / self.period
        self.q_d = q_new
        strips = bool(self.surface.params.strips)
        for _ in range(arm.substeps):
            mujoco.mj_step1(m, d)
            pos, vel = arm.tip_state()
            if strips:  # along the task frame's x (the arm's) from the start, m
                k_e = float(self.surface.stiffness(self._t, (pos[0] - TIP_START[0]) * IN))
            if self.contact.general:
                R = d.site_xmat[arm.tip].reshape(3, 3) @ self.tcp_in_tip  # the TCP's
                force, moment = self.contact.wrench(pos * IN, vel * IN, R, k_e)
                self.F = self.contact.F
                arm.apply_tip_force(force / LBF, moment)
            else:
                self.F = float(self.surface.force((pos[1] - TIP_START[1]) * IN, vel[1] * IN, k_e))
                drag = np.zeros(2)  # Coulomb's friction along the plane (the arm's x and z), N
                if self.friction and self.F > 0.0:
                    slide = np.array([vel[0], vel[2]]) * IN
                    speed = float(np.sqrt(slide @ slide))
                    drag = -self.friction * self.F * slide / max(speed, STICK_SPEED)
                arm.apply_tip_force((drag[0] / LBF, -self.F / LBF, drag[1] / LBF))
            arm.servo(self.q_d, self.qd_d)
            mujoco.mj_step2(m, d)

    def _tip_rotation(self) -> np.ndarray | None:
        """The tip's orientation (arm frame) the target's asks for; None while it is the
        start's (the arm holds its own)."""
        turn = tuple(self.target[3:].tolist())
        if turn != self._turned[0]:
            R = Rotation.from_rotvec(turn).as_matrix()
            held = np.allclose(R, self.start_rotation.as_matrix(), atol=1e-12)
            tip = None if held else self.frame @ R @ self.tcp_in_tip.T
            self._turned = (turn, tip)
        return self._turned[1]

    def _observe(self) -> None:
        """The TCP's pose and speed now, base frame (the kinematics brought up to the state
        the last MuJoCo step reached): what the outputs report until the next period."""
        arm, m, d, tip = self.arm, self.arm.model, self.arm.data, self.arm.tip
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        position = self.start[:3] + self.frame.T @ (d.site_xpos[tip] / IN - TIP_START) * IN
        drift = self.frame.T @ d.site_xmat[tip].reshape(3, 3) @ arm.rotation.T @ self.frame
        rotation = matrix_rotvec(drift @ self._start_matrix)
        self._pose = [*position.tolist(), *rotation.tolist()]
        _, vel = arm.tip_state()
        mujoco.mj_jacSite(m, d, None, self._jacr, tip)
        angular = self.frame.T @ self._jacr @ d.qvel
        self._speed = [*(self.frame.T @ vel * IN).tolist(), *angular.tolist()]

    def pose(self) -> list[float]:
        """The actual TCP pose: the tip's position (m) and orientation (a rotation vector,
        rad), in the base frame."""
        return list(self._pose)

    def speed(self) -> list[float]:
        """The actual TCP speed: the tip's linear (m/s) and angular (rad/s) velocity."""
        return list(self._speed)

    def _end_program(self) -> None:
        self.runtime_state = STOPPED
        self.int_out[0] = 0
        self.target = np.array(self.pose())  # the arm stops where it is
        self.watchdog = None

    # -- the register protocol of the control script --------------------------------------

    def start_program(self) -> None:
        with self.lock:
            self.runtime_state = PLAYING
            self.int_out[0] = READY
            self.int_out[2] = 0
            self.executing = False

    def stop_program(self) -> None:
        with self.lock:
            self._end_program()

    def inputs(self, names: list[str], values: list[Any]) -> None:
        """An input package: the registers it sets, then the script's answer."""
        with self.lock:
            self.last_input = self.time
            for name, value in zip(names, values, strict=True):
                kind, _, index = name.rpartition("_")
                if kind == "input_int_register":
                    self.int_in[int(index)] = int(value)
                elif kind == "input_double_register":
                    self.double_in[int(index)] = float(value)
            if self.runtime_state != PLAYING:
                return
            command = self.int_in[0]
            if command == 0:
                self.executing = False
                self.int_out[0] = READY
            elif command == SERVOL:
                self.target = np.array(self.double_in[:6])
                self.int_out[0] = READY
            elif command == STOP_SCRIPT:
                self._end_program()
            elif not self.executing:
                self.executing = True
                if command == SERVO_STOP:
                    self.target = np.array(self.pose())
                elif command == ZERO_FT:
                    R = rotvec_matrix(np.array(self._pose[3:])).T
                    self.offset = np.concatenate([R @ self.force[:3], R @ self.force[3:]])
                elif command == WATCHDOG:
                    f = self.double_in[0]
                    self.watchdog = 1.0 / f if f > 0 else None
                self.int_out[0] = DONE

    def output(self, name: str) -> Any:
        """The value of output variable ``name`` now."""
        if name == "timestamp":
            return self.time
        if name == "actual_TCP_pose":
            return self.pose()
        if name == "target_TCP_pose":
            return self.target.tolist()
        if name == "actual_TCP_speed":
            return self.speed()
        if name == "actual_TCP_force":
            o = self.offset
            if not o.any():
                return self.force.tolist()
            R = rotvec_matrix(np.array(self._pose[3:]))
            return (self.force - np.concatenate([R @ o[:3], R @ o[3:]])).tolist()
        if name == "runtime_state":
            return self.runtime_state
        if name == "robot_mode":
            return 7  # RUNNING
        if name == "safety_mode" or name == "safety_status":
            return 1  # NORMAL
        if name == "safety_status_bits" or name == "robot_status_bits":
            return 1
        if name == "speed_scaling" or name == "target_speed_fraction":
            return 1.0
        if name.startswith("output_int_register_"):
            return self.int_out[int(name.rpartition("_")[2])]
        if name.startswith("output_double_register_"):
            return self.double_out[int(name.rpartition("_")[2])]
        kind = rtde.variable_type(name)
        fmt = rtde.FORMATS[kind or "DOUBLE"]
        return [0] * int(fmt[0]) if fmt[0].isdigit() else 0


class _Connection:
    """One client's RTDE connection: its recipes and whether it streams."""

    def __init__(self, sock: socket.socket, sim: URSim) -> None:
        self.sock, self.sim = sock, sim
        self.outputs: list[str] = []
        self.output_types: list[str] = []
        self.inputs: dict[int, tuple[list[str], list[str]]] = {}
        self.streaming = False
        self.send_lock = threading.Lock()
        self.open = True

    def send(self, data: bytes) -> None:
        with self.send_lock:
            self.sock.sendall(data)

    def read(self, n: int) -> bytes:
        data = b""
        while len(data) < n:
            chunk = self.sock.recv(n - len(data))
            if not chunk:
                raise ConnectionError("closed")
            data += chunk
        return data

    def serve(self) -> None:
        try:
            while True:
                kind, payload = rtde.read_message(self.read)
                self.answer(kind, payload)
        except (ConnectionError, OSError):
            pass
        finally:
            self.open = self.streaming = False
            self.sock.close()

    def answer(self, kind: int, payload: bytes) -> None:
        sim = self.sim
        if kind == rtde.REQUEST_PROTOCOL_VERSION:
            self.send(rtde.message(kind, b"\x01"))
        elif kind == rtde.GET_URCONTROL_VERSION:
            self.send(rtde.message(kind, struct.pack(">4I", *sim.version)))
        elif kind == rtde.CONTROL_PACKAGE_SETUP_OUTPUTS:
            names = [n for n in payload[8:].decode().split(",") if n]
            types = [rtde.variable_type(n) or "NOT_FOUND" for n in names]
            if "NOT_FOUND" not in types:
                self.outputs, self.output_types = names, types
            self.send(rtde.message(kind, b"\x01" + ",".join(types).encode()))
        elif kind == rtde.CONTROL_PACKAGE_SETUP_INPUTS:
            names = [n for n in payload.decode().split(",") if n]
            types = [rtde.variable_type(n) or "NOT_FOUND" for n in names]
            recipe = len(self.inputs) + 1
            self.inputs[recipe] = (names, types)
            self.send(rtde.message(kind, bytes([recipe]) + ",".join(types).encode()))
        elif kind == rtde.CONTROL_PACKAGE_START:
            self.send(rtde.message(kind, b"\x01"))
            self.streaming = True
        elif kind == rtde.CONTROL_PACKAGE_PAUSE:
            self.streaming = False
            self.send(rtde.message(kind, b"\x01"))
        elif kind == rtde.DATA_PACKAGE and payload and payload[0] in self.inputs:
            names, types = self.inputs[payload[0]]
            sim.inputs(names, rtde.unpack(types, payload[1:]))

    def stream(self) -> None:
        """Send this period's outputs (nothing before the start, or once paused)."""
        if not (self.streaming and self.open):
            return
        sim = self.sim
        with sim.lock:
            values = [sim.output(n) for n in self.outputs]
        package = b"\x01" + rtde.pack(self.output_types, values)
        try:
            self.send(rtde.message(rtde.DATA_PACKAGE, package))
        except OSError:
            self.open = self.streaming = False


def _listen(port: int) -> socket.socket:
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    sock.bind((HOST, port))
    sock.listen()
    sock.settimeout(0.2)
    return sock


def _accept(
    sock: socket.socket, stop: threading.Event, handle: Callable[[socket.socket], None]
) -> None:
    while not stop.is_set():
        try:
            client, _ = sock.accept()
        except TimeoutError:
            continue
        except OSError:
            return
        client.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        threading.Thread(target=handle, args=(client,), daemon=True).start()


def _dashboard(sim: URSim) -> Callable[[socket.socket], None]:
    def handle(client: socket.socket) -> None:
        with client:
            client.sendall(b"Connected: Universal Robots Dashboard Server\n")
            buffer = b""
            while True:
                try:
                    chunk = client.recv(1024)
                except OSError:
                    return
                if not chunk:
                    return
                buffer += chunk
                while b"\n" in buffer:
                    line, buffer = buffer.split(b"\n", 1)
                    client.sendall((_dashboard_reply(sim, line.decode().strip()) + "\n").encode())

    return handle


def _dashboard_reply(sim: URSim, command: str) -> str:
    if command == "PolyscopeVersion":
        return sim.polyscope
    if command == "get serial number":
        return "20185500042"
    if command == "is in remote control":
        return "true"
    if command == "stop":
        sim.stop_program()
        return "Stopped"
    return f"could not understand: '{command}'"


def _script(sim: URSim) -> Callable[[socket.socket], None]:
    def handle(client: socket.socket) -> None:
        with client:
            received = b""
            while True:
                try:
                    chunk = client.recv(65536)
                except OSError:
                    return
                if not chunk:
                    return
                received += chunk
                if received.endswith(SCRIPT_END):
                    sim.start_program()
                    received = b""

    return handle


def serve(
    scenario: Any,
    *,
    stop: threading.Event,
    ready: Callable[[str], None] = print,
    freeze_wrench_after: float = math.inf,
    controller: str = "e-series",
) -> None:
    """Serve an emulated UR with ``scenario``'s surface on 127.0.0.1 until ``stop``.

    ``ready`` is told the address once clients may connect. ``freeze_wrench_after`` (s
    after the first contact): from then on the reported wrench no longer changes, a stale
    force stream, for testing a loop's watchdog. ``controller``: ``"e-series"`` (5.11, 500
    Hz) or ``"cb3"`` (3.15, 125 Hz), as :data:`CONTROLLERS`.
    """
    sim = URSim(scenario, controller=controller, freeze_wrench_after=freeze_wrench_after)
    connections: list[_Connection] = []

    def rtde_client(client: socket.socket) -> None:
        connection = _Connection(client, sim)
        connections.append(connection)
        connection.serve()

    listeners = [_listen(port) for port in (29999, 30003, 30004)]
    handlers = [_dashboard(sim), _script(sim), rtde_client]
    threads = [
        threading.Thread(target=_accept, args=(sock, stop, handle), daemon=True)
        for sock, handle in zip(listeners, handlers, strict=True)
    ]
    for thread in threads:
        thread.start()

    def period() -> None:
        sim.step()
        for connection in list(connections):
            if connection.open:
                connection.stream()
            else:
                connections.remove(connection)

    ready(HOST)
    try:
        paced(period, sim.period, stop)
    finally:
        for sock in listeners:
            sock.close()
