"""The tool's load: least squares (P3), (P4) against loads built by hand, the wrist
sensor of the MuJoCo arm against the closed form of a point mass's wrench, the load
identified on the arm model (MuJoCo's gravity) and removed through turns it never saw,
and taring refused under load."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from compliant.robot.payload import LoadMotion, Payload, fit, identify_load
from compliant.scenarios import ScenarioError, load

G = np.array([0.0, 0.0, -9.81])
COMPLIANT = [sys.executable, "-m", "compliant.cli"]
TOOL = ("tool.mass=1.0", "tool.com=[0.05, 0.0, -0.05]")  # 1 kg, 5 cm off the tool's axis


def point_mass_reading(R, mass, com, bias):
    """The wrench the tool applies (base frame, moments about the TCP) at rest under a
    point mass at ``com`` (tool frame), by the lever rule, plus a bias in the tool frame."""
    weight = mass * G  # the load's weight pulls on the tool: the tool "applies" -weight
    lever = R @ np.asarray(com)
    tau = -np.cross(lever, weight)
    return np.concatenate([-weight + R @ bias[:3], tau + R @ bias[3:]])


def test_the_fit_recovers_a_load_and_bias_from_five_poses():
    truth = (1.3, np.array([0.02, -0.03, 0.08]), np.array([0.4, -0.2, 1.1, 0.03, -0.01, 0.02]))
    start = Rotation.from_rotvec([math.pi, 0.0, 0.0])  # the tool pointing down
    rotations = [(start * t).as_matrix() for t in LoadMotion().poses()]
    readings = [point_mass_reading(R, *truth) for R in rotations]
    payload, figures = fit(rotations, readings, G)
    assert payload.mass == pytest.approx(truth[0], rel=1e-9)
    assert payload.com == pytest.approx(tuple(truth[1]), abs=1e-9)
    assert payload.bias == pytest.approx(tuple(truth[2]), abs=1e-9)
    assert figures["rms_force_N"] < 1e-9 and figures["rms_moment_Nm"] < 1e-9
    for turn in ([0.9, 0.4, 0.0], [0.0, -1.2, 0.7]):  # orientations the fit never saw
        R = (start * Rotation.from_rotvec(turn)).as_matrix()
        assert payload.reading(R) == pytest.approx(point_mass_reading(R, *truth), abs=1e-9)


def test_the_fit_averages_out_the_sensors_noise():
    rng = np.random.default_rng(3)
    truth = (0.8, np.array([0.0, 0.04, 0.1]), np.zeros(6))
    rotations = [Rotation.random(random_state=k).as_matrix() for k in range(30)]
    readings = [point_mass_reading(R, *truth) + rng.normal(0, 0.05, 6) for R in rotations]
    payload, figures = fit(rotations, readings, G)
    assert payload.mass == pytest.approx(0.8, abs=0.01)
    assert payload.com == pytest.approx(tuple(truth[1]), abs=0.01)
    assert figures["rms_force_N"] == pytest.approx(0.05, rel=0.3)


def test_poses_that_do_not_turn_the_tool_are_refused():
    R = np.eye(3)
    with pytest.raises(ValueError, match="too little to tell its load from the sensor's bias"):
        fit([R, R, R], [np.zeros(6)] * 3, G)


@pytest.mark.parametrize(
    "scenario, tilt",
    [("ur-press", "[0.0, 0.0, 0.0]"), ("wipe-arm", "[20.0, 30.0, 40.0]")],  # any task frame
)
def test_the_arms_wrist_sensor_reads_a_point_mass_as_the_lever_rule_says(scenario, tilt):
    """MuJoCo's force and torque sensors (the simulator's dynamics, not the project's)
    against the closed form, at rest, at the start and turned as commanded."""
    from compliant.robot.arm_robot import ArmRobot

    robot = ArmRobot(load(scenario, [*TOOL, f"robot.tilt={tilt}"]))
    first = robot.start()
    start = first.pose.copy()
    for turn in ([0.0, 0.0, 0.0], [0.4, 0.0, 0.0], [0.0, -0.4, 0.0]):
        pose = start.copy()
        pose[:3, :3] = start[:3, :3] @ Rotation.from_rotvec(turn).as_matrix()
        for _ in range(round(3.0 / robot.period)):  # 3 s: the arm at rest there
            robot.command(pose)
            sample = robot.read()
        reached = Rotation.from_matrix(start[:3, :3].T @ sample.pose[:3, :3]).as_rotvec()
        assert reached == pytest.approx(turn, abs=2e-3)
        expected = point_mass_reading(sample.pose[:3, :3], 1.0, [0.05, 0.0, -0.05], np.zeros(6))
        assert sample.wrench[:3] == pytest.approx(expected[:3], abs=0.02)
        assert sample.wrench[3:] == pytest.approx(expected[3:], abs=0.002)
        assert np.linalg.norm(sample.wrench[3:]) > 0.3  # the moment is there to be read


@pytest.fixture(scope="module")
def identified(tmp_path_factory):
    """``compliant robot identify-load`` on the arm model with 1 kg, 5 cm off the axis."""
    out = tmp_path_factory.mktemp("load")
    sets = [arg for key in TOOL for arg in ("--set", key)]
    command = [*COMPLIANT, "robot", "identify-load", "ur-press", "--robot", "arm"]
    done = subprocess.run(
        [*command, "--out", str(out), *sets], capture_output=True, text=True, timeout=300
    )
    return out, done


def test_identify_load_finds_the_arms_load_and_its_check_holds(identified):
    out, done = identified
    assert done.returncode == 0, done.stdout + done.stderr
    assert "load: 1.000 kg at (50.0, 0.0, -50.0) mm" in done.stdout
    data = json.loads((out / "load.json").read_text())
    assert data["mass"] == pytest.approx(1.0, abs=0.01)
    assert data["com"] == pytest.approx([0.05, 0.0, -0.05], abs=0.001)
    assert data["check_force_max_N"] < 0.5  # at rest along a 90-degree turn
    assert data["fit"]["check_moving_max_N"] < 2.0  # its inertia, while turning


def test_the_identified_load_removed_holds_the_force_through_a_turn_it_never_saw(identified):
    """The tool turned 90 degrees about its y (the check turned about its x; the poses
    30 degrees): the force read with the identified load removed stays within 0.5 N,
    against about 10 N without."""
    from compliant.robot.arm_robot import ArmRobot

    out, _ = identified
    payload = Payload.load(out / "load.json")
    robot = ArmRobot(load("ur-press", TOOL))
    start = robot.start().pose.copy()
    left, raw = [], []
    steps = 4000  # 8 s to turn 90 degrees (0.3 rad/s at most), on a cosine profile
    for k in range(steps + 500):
        share = 0.5 * (1.0 - math.cos(math.pi * min(k, steps) / steps))
        pose = start.copy()
        turn = Rotation.from_rotvec([0.0, share * math.pi / 2, 0.0]).as_matrix()
        pose[:3, :3] = start[:3, :3] @ turn
        robot.command(pose)
        s = robot.read()
        R = s.pose[:3, :3]
        left.append(np.linalg.norm(s.wrench[:3] - payload.reading(R)[:3]))
        raw.append(np.linalg.norm(s.wrench[:3]))
    reached = Rotation.from_matrix(start[:3, :3].T @ s.pose[:3, :3]).as_rotvec()
    assert reached == pytest.approx([0.0, math.pi / 2, 0.0], abs=0.01)
    assert max(left) < 0.5
    assert min(raw) > 9.0


def test_a_press_with_the_identified_load_matches_one_without_any(identified, tmp_path):
    out, _ = identified
    sets = [arg for key in TOOL for arg in ("--set", key)]
    payload = ("--set", f'robot.payload="{out / "load.json"}"')
    runs = {}
    for name, options in (("bare", ()), ("loaded", (*sets, *payload))):
        folder = tmp_path / name
        command = [*COMPLIANT, "robot", "ur-press", "--robot", "arm", "--out", str(folder)]
        done = subprocess.run([*command, *options], capture_output=True, text=True, timeout=300)
        assert done.returncode == 0, done.stdout + done.stderr
        runs[name] = json.loads((folder / "summary.json").read_text())
    assert runs["loaded"]["peak_force"] == pytest.approx(runs["bare"]["peak_force"], abs=0.05)
    assert runs["loaded"]["rms_error"] == pytest.approx(runs["bare"]["rms_error"], rel=0.02)
    assert abs(runs["loaded"]["bias_N"]) < 0.05  # the load is removed, not tared


@pytest.mark.parametrize("mass", [0.51, 1.0])  # 5 N and 9.8 N on the sensor at rest
def test_taring_under_load_is_refused_and_the_arm_never_moves(mass, tmp_path):
    command = [*COMPLIANT, "robot", "ur-press", "--robot", "arm", "--out", str(tmp_path)]
    done = subprocess.run(
        [*command, "--set", f"tool.mass={mass}"], capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 1
    assert f"tare: {mass * 9.81:.3g} N on the sensor at rest" in done.stdout
    assert "under load" in done.stdout and "NOT PRESSED" in done.stdout
    assert "Traceback" not in done.stderr
    import pandas as pd

    data = pd.read_csv(tmp_path / "timeseries.csv")
    assert set(data.phase) == {0}  # tared, refused: never approached
    assert np.abs(data.x_c).max() == 0.0


def test_a_load_file_that_is_missing_or_wrong_is_refused_in_one_line(tmp_path):
    with pytest.raises(ValueError, match=r"robot.payload = .*No such file"):
        Payload.load(tmp_path / "none.json")
    bad = tmp_path / "bad.json"
    for text, says in (
        ("{", "not a load file"),
        ('{"mass": 1.0}', "not a load file"),
        ('{"mass": 1, "com": [0, 0], "bias": [0,0,0,0,0,0], "gravity": [0,0,-9.81]}', "com"),
        ('{"mass": -1, "com": [0,0,0], "bias": [0,0,0,0,0,0], "gravity": [0,0,-9.81]}', "neg"),
        ('{"mass": NaN, "com": [0,0,0], "bias": [0,0,0,0,0,0], "gravity": [0,0,-9.81]}', "fin"),
    ):
        bad.write_text(text)
        with pytest.raises(ValueError, match=says):
            Payload.load(bad)


def test_a_tool_load_is_for_robot_scenarios_and_must_be_physical():
    with pytest.raises(ScenarioError, match="tool: only the robot simulators"):
        load("paper-6.1", ["tool.mass=1.0"])
    with pytest.raises(ScenarioError, match="mass"):
        load("ur-press", ["tool.mass=-1.0"])
    with pytest.raises(ScenarioError, match="com"):
        load("ur-press", ["tool.com=[0.0, 0.0]"])
    with pytest.raises(ScenarioError, match="gravity"):
        load("ur-press", ["robot.gravity=[0.0, 0.0, nan]"])


def test_identify_load_takes_a_scenario_and_moves_the_tool(tmp_path):
    base = [*COMPLIANT, "robot", "identify-load"]
    for extra, says in (
        (["ur-press", "--robot", "arm", "--dry-run"], "identify-load: moves the tool"),
        (["ur-press", "extra", "--robot", "arm"], "give SCENARIO, or identify-load SCENARIO"),
    ):
        done = subprocess.run(
            [*base, *extra, "--out", str(tmp_path)], capture_output=True, text=True
        )
        assert done.returncode != 0 and says in done.stdout + done.stderr
        assert "Traceback" not in done.stderr


def test_identify_load_with_a_robot_that_stops_answering_holds_and_says_so():
    from compliant.robot.loop import RobotError

    class Failing:
        period = 0.002
        stopped = 0

        def __init__(self):
            from compliant.robot.arm_robot import ArmRobot

            self.arm = ArmRobot(load("ur-press"))
            self.reads = 0

        def start(self):
            return self.arm.start()

        def read(self):
            self.reads += 1
            if self.reads > 100:
                raise RobotError("the receive interface lost its connection")
            return self.arm.read()

        def command(self, pose):
            self.arm.command(pose)

        def stop(self):
            self.stopped += 1

    robot = Failing()
    with pytest.raises(RobotError, match="lost its connection"):
        identify_load(robot, LoadMotion(), G)
    assert robot.stopped == 1


def test_identify_load_on_a_robot_that_fails_says_so_in_one_line(tmp_path, monkeypatch):
    from click.testing import CliRunner

    import compliant.robot.payload as payload
    from compliant.cli import cli
    from compliant.robot.loop import RobotError

    def failing(robot, motion, gravity):
        raise RobotError("no data from the controller for 0.1 s")

    monkeypatch.setattr(payload, "identify_load", failing)
    command = ["robot", "identify-load", "ur-press", "--robot", "arm", "--out", str(tmp_path)]
    done = CliRunner().invoke(cli, command)
    assert done.exit_code == 1, done.output
    assert "identify-load: the robot failed: no data from the controller" in done.output
    assert done.exception is None or isinstance(done.exception, SystemExit)
    assert not (tmp_path / "load.json").exists()
