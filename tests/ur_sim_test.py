"""The UR emulator's arm, stepped in process through its register protocol (no client, no
sockets): the project's 7-DOF arm behind RTDE's pose, speed and wrench, checked against
the servo model's closed form and the surface's spring."""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from compliant.robot import ur_sim
from compliant.robot.params import NORMALS
from compliant.scenarios import load, with_values

SERVOL = ur_sim.SERVOL
COMMAND = ["input_int_register_0", *(f"input_double_register_{i}" for i in range(6))]


def emulator(**values):
    sim = ur_sim.URSim(with_values(load("ur-press"), values))
    sim.start_program()
    return sim


def hold(sim, offset, seconds):
    """servoL to the start pose moved by ``offset`` (m, base frame) every period."""
    target = [*(sim.start[:3] + offset), *sim.start[3:]]
    rows = []
    for _ in range(round(seconds / sim.period)):
        sim.inputs(COMMAND, [SERVOL, *target])
        sim.step()
        rows.append((sim.time, sim.pose(), sim.output("actual_TCP_force"), sim.F, sim.speed()))
    return rows


@pytest.mark.parametrize("normal", ["-z", "+x"])
def test_free_space_motion_along_the_normal_is_the_servo_model(normal):
    """A 5 mm step of the target along the normal, off the surface: the tool follows (1)'s
    critically damped response at 20 rad/s, ``d (1 - (1 + w t) e^(-w t))``, the stiff
    joint servo behind it adding under 0.1 mm; nothing moves across the normal."""
    sim = emulator(**{"robot.normal": normal})
    n = np.array(NORMALS[normal], dtype=float)
    d, w = 0.005, math.sqrt(ur_sim.ARM.normal_b)
    for t, pose, _, spring, _ in hold(sim, d * n, 0.4):
        moved = np.asarray(pose[:3]) - sim.start[:3]
        expected = d * (1 - (1 + w * t) * math.exp(-w * t))
        assert moved @ n == pytest.approx(expected, abs=1e-4)
        assert np.linalg.norm(moved - (moved @ n) * n) < 5e-5
        assert spring == 0.0


@pytest.mark.parametrize("normal", ["-z", "+y"])
def test_the_tool_goes_where_servoL_sends_it(normal):
    """A target moved smoothly across the normal as well as along it, off the surface
    (a half cosine over 0.5 s): the tool arrives there (base frame, within 0.1 mm), and
    the reported speed is the rate of the reported position (central differences,
    within 1% of the peak speed)."""
    sim = emulator(**{"robot.normal": normal})
    offset = np.array([0.003, -0.002, 0.004])
    p, v = [], []
    for k in range(500):
        share = (1 - math.cos(math.pi * min(k * sim.period / 0.5, 1.0))) / 2
        target = [*(sim.start[:3] + share * offset), *sim.start[3:]]
        sim.inputs(COMMAND, [SERVOL, *target])
        sim.step()
        p.append(sim.pose()[:3])
        v.append(sim.speed()[:3])
    p, v = np.array(p), np.array(v)
    assert p[-1] - sim.start[:3] == pytest.approx(offset, abs=1e-4)
    rate = (p[2:] - p[:-2]) / (2 * sim.period)
    peak = np.abs(v).max()
    assert peak > 0.005  # it moved: a speed that is always 0 fails here
    assert np.abs(v[1:-1] - rate).max() < 0.01 * peak


@pytest.mark.parametrize("normal", ["-z", "+y", "+x", "+z"])
def test_the_tool_starts_pointing_along_the_normal(normal):
    """The reported start pose has the tool's z axis along the normal (pointing down, a
    half turn about x, for "-z"), and the arm reports it unchanged before it moves."""
    sim = emulator(**{"robot.normal": normal})
    pose = Rotation.from_rotvec(sim.pose()[3:])
    assert pose.apply([0.0, 0.0, 1.0]) == pytest.approx(NORMALS[normal], abs=1e-9)
    if normal == "-z":
        down = Rotation.from_rotvec([math.pi, 0.0, 0.0])
        assert (pose * down.inv()).magnitude() < 1e-9


@pytest.mark.parametrize("normal", ["-z", "+y"])
def test_a_turn_of_the_tool_about_its_axis_is_reported_about_the_normal(normal):
    """The arm's last joint turns the tool about its own axis, the surface normal: the
    reported orientation is the start pose turned 0.1 rad about the normal (base frame),
    and that joint at 1 rad/s is an angular speed of 1 rad/s about the normal."""
    sim = emulator(**{"robot.normal": normal})
    n = np.array(NORMALS[normal], dtype=float)
    d = sim.arm.data
    d.qpos[-1] += 0.1
    d.qvel[:] = 0.0
    d.qvel[-1] = 1.0
    sim._observe()
    turn = Rotation.from_rotvec(sim.pose()[3:]) * sim.start_rotation.inv()
    assert turn.as_rotvec() == pytest.approx(0.1 * n, abs=1e-9)
    assert np.asarray(sim.speed()[3:]) == pytest.approx(n, abs=1e-9)


def test_a_press_is_the_surface_spring_and_softens_on_schedule():
    """Held 1 cm beyond the surface (0.02 m from the start, 5000 N/m): the wrist sensor's
    force, base frame, is the spring's 50 N against the normal, less the arm's own give;
    2.5 s after the first contact the surface softens 4x (``environment.changes``)."""
    sim = emulator()
    n = np.array([0.0, 0.0, -1.0])
    rows = hold(sim, 0.03 * n, 2.0)
    _, pose, wrench, spring, _ = rows[-1]
    depth = (np.asarray(pose[:3]) - sim.start[:3]) @ n - 0.02
    assert spring == pytest.approx(5000.0 * depth, rel=1e-3)
    assert 0.0098 < depth <= 0.01  # the arm gives a little under the load
    assert np.asarray(wrench[:3]) == pytest.approx(-spring * n, abs=0.05)
    contact = sim.contact_time
    rows = hold(sim, 0.03 * n, contact + 2.6 - sim.time)
    assert rows[-1][3] == pytest.approx(1250.0 * 0.01, rel=0.01)


def test_the_watchdog_stops_the_program_and_the_arm_holds():
    """setWatchdog(10), then servoL toward 15 mm along the normal for 0.04 s, then
    silence: 0.1 s after the last input package the program stops, the target becomes
    the pose the arm has, and the arm stays there, short of where it was sent (the servo
    (1) would have taken it past 11 mm by then, and to 15 mm)."""
    sim = emulator()
    n = np.array([0.0, 0.0, -1.0])
    sim.inputs(["input_int_register_0", "input_double_register_0"], [ur_sim.WATCHDOG, 10.0])
    sim.inputs(["input_int_register_0"], [0])  # the client's clear
    target = [*(sim.start[:3] + 0.015 * n), *sim.start[3:]]
    for _ in range(20):
        sim.inputs(COMMAND, [SERVOL, *target])
        sim.step()
    last_input, stopped = sim.time, None
    path = []
    for _ in range(round(0.6 / sim.period)):
        sim.step()
        if stopped is None and sim.runtime_state == ur_sim.STOPPED:
            stopped, held = sim.time, (sim.target[:3] - sim.start[:3]) @ n
        path.append((np.asarray(sim.pose()[:3]) - sim.start[:3]) @ n)
    assert stopped - last_input == pytest.approx(0.1, abs=1.5 * sim.period)
    assert sim.output("output_int_register_0") == 0
    assert held < 0.012  # where the arm was when the program stopped, short of 15 mm
    assert max(path) < 0.0135  # its momentum carried it about 1 mm on
    assert path[-1] == pytest.approx(held, abs=1e-4)  # and it came back to hold there
