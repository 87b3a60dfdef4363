"""The UR emulator's arm, stepped in process through its register protocol (no client, no
sockets): the project's 7-DOF arm behind RTDE's pose, speed and wrench, checked against
the servo model's closed form and the surface's spring."""

import math

import numpy as np
import pytest

from compliant.robot import ur_sim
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
        rows.append((sim.time, sim.pose(), sim.output("actual_TCP_force"), sim.F))
    return rows


@pytest.mark.parametrize("normal", ["-z", "+x"])
def test_free_space_motion_along_the_normal_is_the_servo_model(normal):
    """A 5 mm step of the target along the normal, off the surface: the tool follows (1)'s
    critically damped response at 20 rad/s, ``d (1 - (1 + w t) e^(-w t))``, the stiff
    joint servo behind it adding under 0.1 mm; nothing moves across the normal."""
    sim = emulator(**{"robot.normal": normal})
    n = np.array({"-z": (0, 0, -1), "+x": (1, 0, 0)}[normal], dtype=float)
    d, w = 0.005, math.sqrt(ur_sim.ARM.normal_b)
    for t, pose, _, spring in hold(sim, d * n, 0.4):
        moved = np.asarray(pose[:3]) - sim.start[:3]
        expected = d * (1 - (1 + w * t) * math.exp(-w * t))
        assert moved @ n == pytest.approx(expected, abs=1e-4)
        assert np.linalg.norm(moved - (moved @ n) * n) < 5e-5
        assert spring == 0.0


@pytest.mark.parametrize("normal", ["-z", "+y"])
def test_the_tool_goes_where_servoL_sends_it(normal):
    """A target moved across the normal as well as along it, off the surface: the tool
    arrives there (base frame, within 0.1 mm), its orientation held to 0.01 rad."""
    sim = emulator(**{"robot.normal": normal})
    offset = np.array([0.003, -0.002, 0.004])
    _, pose, _, _ = hold(sim, offset, 1.0)[-1]
    assert np.asarray(pose[:3]) - sim.start[:3] == pytest.approx(offset, abs=1e-4)
    drift = ur_sim.Rotation.from_rotvec(pose[3:]) * sim.start_rotation.inv()
    assert drift.magnitude() < 0.01


def test_a_press_is_the_surface_spring_and_softens_on_schedule():
    """Held 1 cm beyond the surface (0.02 m from the start, 5000 N/m): the wrist sensor's
    force, base frame, is the spring's 50 N against the normal, less the arm's own give;
    2.5 s after the first contact the surface softens 4x (``environment.changes``)."""
    sim = emulator()
    n = np.array([0.0, 0.0, -1.0])
    rows = hold(sim, 0.03 * n, 2.0)
    _, pose, wrench, spring = rows[-1]
    depth = (np.asarray(pose[:3]) - sim.start[:3]) @ n - 0.02
    assert spring == pytest.approx(5000.0 * depth, rel=1e-3)
    assert 0.0098 < depth <= 0.01  # the arm gives a little under the load
    assert np.asarray(wrench[:3]) == pytest.approx(-spring * n, abs=0.05)
    contact = sim.contact_time
    rows = hold(sim, 0.03 * n, contact + 2.6 - sim.time)
    assert rows[-1][3] == pytest.approx(1250.0 * 0.01, rel=0.01)


def test_the_watchdog_stops_the_program_and_the_arm_holds():
    """setWatchdog(10): no input package for 0.1 s stops the program; the target becomes
    the pose the arm has, and the arm stays there."""
    sim = emulator()
    n = np.array([0.0, 0.0, -1.0])
    hold(sim, 0.004 * n, 0.3)
    sim.inputs(["input_int_register_0", "input_double_register_0"], [ur_sim.WATCHDOG, 10.0])
    for _ in range(round(0.2 / sim.period)):
        sim.step()
    assert sim.runtime_state == ur_sim.STOPPED and sim.output("output_int_register_0") == 0
    held = np.asarray(sim.pose()[:3])
    for _ in range(100):
        sim.step()
    assert np.linalg.norm(np.asarray(sim.pose()[:3]) - held) < 2e-5
