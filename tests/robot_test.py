"""The force loop on a simulated Franka, through the real client library (pylibfranka)
and the real protocol (franky-sim), in real time; and what `compliant robot` refuses."""

import importlib.util
import json
import re
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest
from mcap.reader import make_reader

# Against simulators served in real time: run alone, not beside other tests (README).
pytestmark = pytest.mark.robot

COMPLIANT = [sys.executable, "-m", "compliant.cli"]
EXTRAS = all(importlib.util.find_spec(m) for m in ("franky_sim", "pylibfranka"))
needs_sim = pytest.mark.skipif(
    not EXTRAS, reason="the optional extra 'franka-sim' (franky-sim, pylibfranka) is not installed"
)


class Simulator:
    """``compliant robot-sim franka SCENARIO`` in its own process, until stopped."""

    def __init__(self, *options: str, scenario: str = "franka-press") -> None:
        command = [*COMPLIANT, "robot-sim", "franka", scenario, *options]
        self.process = subprocess.Popen(command, stdout=subprocess.PIPE, text=True)
        line = self.process.stdout.readline()  # printed once clients may connect
        assert "serving a simulated Franka" in line, line

    def stop(self, kill: bool = False) -> None:
        self.process.kill() if kill else self.process.terminate()
        self.process.wait(timeout=20)
        self.process.stdout.close()


@pytest.fixture
def simulator(request):
    sim = Simulator(*getattr(request, "param", ()))
    yield sim
    sim.stop()


ROBOT = ["robot", "--robot", "franka", "--host", "127.0.0.1"]
#: The simulator shares two cores with the test run: a gap of 50 ms between two samples
#: (the scenarios' watchdog, right for hardware) can happen on a busy machine, so the tests
#: that are not about it allow half a second.
PATIENT = ("--set", "robot.max_gap=0.5")


def started(out, *options):
    """``compliant robot franka-press`` running in its own process."""
    command = [*COMPLIANT, *ROBOT, "franka-press", "--out", str(out), *options]
    return subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def pressing(client):
    """Wait until ``client`` says its force phase began (it prints each phase)."""
    for line in client.stdout:
        if line.startswith("pressing"):
            return
    pytest.fail("the client ended before pressing")


def robot(out, *options, scenario="franka-press"):
    command = [*COMPLIANT, *ROBOT, scenario, "--out", str(out), *PATIENT, *options]
    return subprocess.run(command, capture_output=True, text=True)


def read(out):
    return pd.read_csv(out / "timeseries.csv"), json.loads((out / "summary.json").read_text())


VIEW = importlib.util.find_spec("rerun") is not None  # the extra 'view'


@needs_sim
@pytest.mark.parametrize("scenario", ["franka-press", "franka-press-mrac"])
def test_a_press_reaches_the_force_recovers_after_the_drop_and_retracts(
    scenario, tmp_path, rrd_scalars
):
    """The press, its MCAP log and (with the extra 'view') its live stream to Rerun, saved."""
    sim = Simulator(scenario=scenario)
    streamed = VIEW and scenario == "franka-press"
    try:
        done = robot(
            tmp_path, "--mcap", *(("--view", "save") if streamed else ()), scenario=scenario
        )
    finally:
        sim.stop()
    assert done.returncode == 0, done.stdout + done.stderr
    data, summary = read(tmp_path)
    assert summary["ending"] == "completed" and summary["faults"] == []
    press = data[data.phase == 2]
    t = press.t - press.t.iloc[0]
    before = press.F[(t > 2.0) & (t < 2.4)]
    assert abs(before.mean() - 10.0) < 0.5  # 10 N reached before the drop
    assert press.F[t > 2.4].min() < 8.0  # the drop happened: the surface softened 4x
    assert abs(press.F.iloc[-1] - 10.0) < 0.5  # back within 5% by the end
    assert summary["verdict"]["stable"] is True
    assert summary["chatter"] <= 0.05  # the command never works its limits back and forth
    backed_off = press.x.iloc[-1] - data.x.iloc[-1]
    assert 0.025 < backed_off < 0.035 and data.F.iloc[-1] == 0.0  # retracted 3 cm, free
    assert summary["timing"]["periods"] == len(data) - 1
    with (tmp_path / "run.mcap").open("rb") as f:
        topics = {c.topic for c in make_reader(f).get_summary().channels.values()}
    assert {"/wrench", "/wrench/target", "/pose", "/signal/phase", "/tf_static"} <= topics
    if streamed:  # every sample streamed while it ran, as recorded
        times, F = rrd_scalars(tmp_path / "run.rrd", "/force/F")
        np.testing.assert_array_equal(F, data.F.to_numpy())
        np.testing.assert_array_equal(times, np.round(data.t.to_numpy() * 1e9).astype(np.int64))
        _, phase = rrd_scalars(tmp_path / "run.rrd", "/robot/phase")
        assert set(phase) == {0.0, 1.0, 2.0, 3.0}


@needs_sim
def test_a_lost_connection_is_a_fault_and_the_run_is_kept(tmp_path):
    sim = Simulator()
    client = started(tmp_path, *PATIENT)
    pressing(client)
    time.sleep(1.0)
    sim.stop(kill=True)
    stopped = time.perf_counter()
    out, err = client.communicate(timeout=30)
    assert time.perf_counter() - stopped < 10.0  # noticed within seconds
    assert client.returncode == 1, out + err
    data, summary = read(tmp_path)
    assert summary["faults"][0]["kind"] == "connection" and summary["ending"] == "fault"
    assert len(data) > 1000  # what was recorded before is written


@needs_sim
@pytest.mark.parametrize("simulator", [("--freeze-wrench-after", "1.0")], indirect=True)
def test_a_stale_force_stream_faults_and_retracts(simulator, tmp_path):
    done = robot(tmp_path)
    assert done.returncode == 1, done.stdout + done.stderr
    data, summary = read(tmp_path)
    kinds = [f["kind"] for f in summary["faults"]]
    assert "dropout" in kinds, kinds
    press = data[data.phase == 2]
    faulted = press.t > press.t.iloc[0] + 1.5
    assert np.all(np.diff(press.x_c[faulted]) <= 1e-12)  # the supervisor retracts: never in


@needs_sim
def test_a_dry_run_reads_and_computes_but_moves_nothing(simulator, tmp_path):
    done = robot(tmp_path, "--dry-run")
    assert done.returncode == 1, done.stdout + done.stderr  # no motion: no contact found
    data, summary = read(tmp_path)
    assert summary["dry_run"] is True
    assert [f["kind"] for f in summary["faults"]] == ["no contact"]
    assert data.x.abs().max() < 1e-3 and data.x_c.max() > 0.07  # commanded 8 cm, never sent
    assert summary["timing"]["period_median_ms"] == pytest.approx(1.0)  # read every period


@needs_sim
def test_a_late_period_is_a_fault(simulator, tmp_path):
    client = started(tmp_path)
    pressing(client)
    time.sleep(1.0)
    client.send_signal(signal.SIGSTOP)  # the client misses 300 ms of the robot's periods
    time.sleep(0.3)
    client.send_signal(signal.SIGCONT)
    out, err = client.communicate(timeout=30)
    assert client.returncode == 1, out + err
    data, summary = read(tmp_path)
    assert summary["faults"][0]["kind"] == "late" and summary["ending"] == "fault"
    assert data.t.iloc[-1] < 5.0  # the task ended there, holding: not pressed on late


@needs_sim
def test_ctrl_c_ends_the_task_holding_and_keeps_the_run(simulator, tmp_path):
    client = started(tmp_path, *PATIENT)
    pressing(client)
    time.sleep(1.0)
    client.send_signal(signal.SIGINT)
    out, err = client.communicate(timeout=30)
    assert client.returncode == 1 and "Traceback" not in err, out + err
    data, summary = read(tmp_path)
    assert summary["ending"] == "interrupted" and summary["faults"] == []
    assert (data.phase == 2).any() and data.t.iloc[-1] < 6.0  # stopped where it was


def refused(*args):
    command = [*COMPLIANT, *(str(a) for a in args)]
    done = subprocess.run(command, capture_output=True, text=True, timeout=60)
    assert done.returncode == 2 and "Traceback" not in done.stderr, done.stderr
    assert len(done.stderr.strip().splitlines()) == 1, done.stderr
    return done.stderr


def test_a_robot_scenario_without_limits_is_refused_naming_the_field(tmp_path):
    message = refused(*ROBOT, "franka-press", "--out", tmp_path, "--set", "supervisor.F_stop=inf")
    assert "supervisor.F_stop" in message


def test_a_surface_the_simulators_do_not_model_is_refused(tmp_path):
    message = refused(*ROBOT, "ur-press", "--out", tmp_path, "--set", "environment.absent=[[1, 2]]")
    assert "environment.absent" in message and "x_e, k_en, c_e, changes" in message


def test_a_robot_scenario_not_in_si_is_refused(tmp_path):
    message = refused(*ROBOT, "franka-press", "--out", tmp_path, "--set", "units='in, s, lbf'")
    assert "units" in message and "m, s, N" in message


@needs_sim
def test_an_unreachable_host_is_refused_within_seconds(tmp_path):
    start = time.perf_counter()
    message = refused(*ROBOT, "franka-press", "--out", tmp_path)
    assert time.perf_counter() - start < 15.0
    assert "no robot answers" in message


@needs_sim
@pytest.mark.parametrize(
    ("how", "said"),
    [
        ("silent", "sends no answer within 3 s"),
        ("close", "closes the connection without answering"),
        ("garbage", "answers, but not in the robot's protocol"),
    ],
)
def test_a_host_that_is_not_a_robot_is_refused_within_seconds(how, said, tmp_path, silent_host):
    """libfranka alone waits about 60 s on a silent host or one that closes, and hangs on
    one that answers something else."""
    with silent_host(1337, how):
        start = time.perf_counter()
        message = refused(*ROBOT, "franka-press", "--out", tmp_path)
        assert time.perf_counter() - start < 15.0
    assert f"port 1337 accepts a connection but {said}" in message
    assert not list(tmp_path.iterdir())


def test_a_robot_scenario_runs_on_the_arm_model_not_on_the_one_axis_plant(tmp_path):
    """compliant run on a robot scenario: the arm model in process (its phases, its files);
    the one-axis simulation refuses it, saying where it runs."""
    from compliant.scenarios import ScenarioError, load, run

    done = subprocess.run(
        [*COMPLIANT, "run", "franka-press", "--out", str(tmp_path / "p")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert "pressing at" in done.stdout and (tmp_path / "p" / "summary.json").exists()
    with pytest.raises(ScenarioError, match="compliant run franka-press"):
        run(load("franka-press"))


@needs_sim
@pytest.mark.parametrize("tilt", ["[20.0, 0.0, 0.0]", "[0.0, 45.0, 0.0]"])
def test_a_wipe_completes_across_the_strips_on_a_tilted_plane(tilt, tmp_path):
    """franka-wipe on the simulated Franka through pylibfranka at 1 kHz in real time, the
    plane tilted 20 degrees about x (the scenario's) and 45 about y: the whole path, no
    fault, the force within 10% over 80% of it, a peak under 25 N, within 1 mm of it."""
    tilted = ("--set", f"robot.tilt={tilt}")
    sim = Simulator(*tilted, scenario="franka-wipe")
    try:
        done = robot(tmp_path, *tilted, scenario="franka-wipe")
    finally:
        sim.stop()
    assert done.returncode == 0, done.stdout + done.stderr
    data, summary = read(tmp_path)
    assert summary["ending"] == "completed" and summary["faults"] == []
    assert summary["path_done"] == 1.0 and summary["force_in_band"] >= 0.8
    assert summary["F_n_peak"] <= 25.0 and summary["d_lat_max"] <= 1e-3
    assert summary["timing"]["period_median_ms"] == pytest.approx(1.0)  # the robot's clock
    assert summary["verdict"]["stable"] is True and summary["verdict"]["reached"] is True
    assert data.s.iloc[-1] == pytest.approx(0.1)  # m of path, from the contact point


@needs_sim
def test_a_flat_tool_turns_onto_the_surface_on_the_simulated_franka(tmp_path):
    """franka-wipe-flat: the hand starts pointing down, its flat face 23 degrees off a
    plane (the 20-degree task frame turned 3 degrees about each tangent axis); with the
    moments held at zero the tool turns, franky-sim's dynamics turning the hand, until
    its axis lies along the plane's normal (the turn solved from the geometry here,
    within 1 degree, when the path starts: it waits for the moments), then wipes the whole
    path, stable and reached."""
    from scipy.spatial.transform import Rotation

    from compliant.scenarios import load

    from .face_test import aligned

    sim = Simulator(scenario="franka-wipe-flat")
    try:
        done = robot(tmp_path, scenario="franka-wipe-flat")
    finally:
        sim.stop()
    assert done.returncode == 0, done.stdout + done.stderr
    data, summary = read(tmp_path)
    assert summary["ending"] == "completed" and summary["faults"] == []
    assert summary["verdict"]["stable"] is True and summary["verdict"]["reached"] is True
    assert summary["path_done"] == 1.0 and summary["force_in_band"] >= 0.8
    assert summary["F_n_peak"] <= 25.0 and summary["d_lat_max"] <= 1e-3
    scenario = load("franka-wipe-flat")
    frame = scenario.robot.frame
    turn = Rotation.from_rotvec(np.radians(frame[:, :2] @ np.array(scenario.surface.misalign)))
    expected = aligned(frame, np.array([0.0, 0.0, -1.0]), turn.apply(frame[:, 2]))
    start = (data.s > 0).idxmax()  # the path's first step
    turned = np.array([data.theta_t1[start], data.theta_t2[start]])
    assert np.degrees(np.abs(turned - expected)).max() < 1.0
    assert np.degrees(expected[0]) > 20.0  # it did turn: 23 degrees


TOOL = ("--set", "tool.mass=1.0", "--set", "tool.com=[0.05, 0.0, -0.05]")  # 5 cm off axis


@needs_sim
def test_the_tools_load_is_identified_on_the_simulated_franka_and_removed(tmp_path):
    """1 kg with its centre 5 cm off the tool's axis on franky-sim's hand (MuJoCo's
    dynamics and sensors, a load franky-sim's controller is not told of): identified
    through pylibfranka, then removed along a 90-degree turn within 0.5 N; a press
    with it removed completes as one without; unidentified, taring it is refused."""
    sim = Simulator(*TOOL)
    try:
        command = [*COMPLIANT, "robot", "identify-load", "franka-press", "--robot", "franka"]
        found = subprocess.run(
            [*command, "--host", "127.0.0.1", "--out", str(tmp_path / "load"), *TOOL],
            capture_output=True,
            text=True,
        )
        load_file = tmp_path / "load" / "load.json"
        payload = ("--set", f'robot.payload="{load_file}"')
        pressed = robot(tmp_path / "press", *TOOL, *payload)
        refused = robot(tmp_path / "refused", *TOOL)
    finally:
        sim.stop()
    assert found.returncode == 0, found.stdout + found.stderr
    data = json.loads(load_file.read_text())
    assert data["mass"] == pytest.approx(1.0, abs=0.01)
    assert data["com"] == pytest.approx([0.05, 0.0, -0.05], abs=0.001)
    assert data["check_force_max_N"] < 0.5
    assert pressed.returncode == 0, pressed.stdout + pressed.stderr
    press, summary = read(tmp_path / "press")
    assert abs(press.F[press.phase == 2].iloc[-1] - 10.0) < 0.5
    assert abs(summary["bias_N"]) < 0.5  # the load removed, not tared
    said = re.search(r"tare: ([0-9.]+) N on the sensor at rest", refused.stdout)
    assert refused.returncode == 1 and said, refused.stdout
    assert float(said.group(1)) == pytest.approx(9.81, abs=0.2)  # franky-sim's arm sags


def _impact(out, null_space):
    sim = Simulator(scenario="franka-impact")
    try:
        return robot(out, "--set", f'robot.null_space="{null_space}"', scenario="franka-impact")
    finally:
        sim.stop()


@needs_sim
def test_the_elbow_of_least_mass_lowers_the_first_contact_peak_on_the_simulated_franka(tmp_path):
    """franka-impact: the same tool pose and approach onto 1e5 N/m, the elbow as the arm
    stands or swivelled first (joint position control, the tool held) to the least
    effective mass along the normal by the robot's own model (libfranka's, with the motors'
    inertia the scenario states: 8.20 -> 5.39 kg). In franky-sim's dynamics the
    first-contact peak falls as (R3) predicts on a stiff surface, by sqrt(m_n): 0.811
    predicted, 48.7 -> 38.6 N (0.793) measured."""
    runs = {}
    for null_space in ("posture", "min-impact"):
        out = tmp_path / null_space
        done = _impact(out, null_space)
        assert done.returncode == 0, done.stdout + done.stderr
        runs[null_space] = read(out)
    for data, summary in runs.values():
        assert summary["ending"] == "completed" and summary["faults"] == []
        assert summary["verdict"]["stable"] is True and summary["verdict"]["reached"] is True
        assert data.x[data.phase == 2].iloc[0] == pytest.approx(0.01, abs=5e-4)  # contact
    light = runs["min-impact"][1]
    assert "swivel_rad" not in runs["posture"][1]
    assert light["swivel_moved"] and light["swivel_rad"] > 1.0
    assert light["swivel_tool_moved_m"] < 1e-3 and light["swivel_tool_turned_rad"] < 0.01
    predicted = (light["effective_mass"] / light["effective_mass_start"]) ** 0.5
    assert predicted < 0.85
    ratio = light["F_contact_peak"] / runs["posture"][1]["F_contact_peak"]
    assert ratio == pytest.approx(predicted, abs=0.04)
    assert f"first contact peak {light['F_contact_peak']:.3g} N" in done.stdout


@needs_sim
def test_the_elbow_is_planned_not_moved_in_a_dry_run_and_a_robot_elsewhere_is_refused(
    tmp_path,
):
    sim = Simulator(scenario="franka-impact")
    try:
        dry = robot(
            tmp_path / "dry",
            "--dry-run",
            "--set",
            'robot.null_space="min-impact"',
            scenario="franka-impact",
        )
        elsewhere = robot(
            tmp_path / "off",
            "--set",
            "robot.start_joints=[1.41, 0.5, -1.197, -2.556, 0.737, 2.591, -0.517]",
            scenario="franka-impact",
        )
    finally:
        sim.stop()
    data, summary = read(tmp_path / "dry")
    assert (
        dry.returncode == 1 and "elbow (min-impact): planned (not moved)" in dry.stdout
    )  # none sent
    assert summary["swivel_rad"] > 1.0 and not summary["swivel_moved"]
    assert "swivel_tool_moved_m" not in summary
    assert summary["effective_mass"] < summary["effective_mass_start"]
    assert np.ptp(data.x) < 1e-4  # nothing moved
    assert elsewhere.returncode == 2
    assert elsewhere.stderr.startswith("error: robot.start_joints: the robot stands at (")
    assert "joint 2 0.111 rad from the task's" in elsewhere.stderr
    assert not (tmp_path / "off" / "summary.json").exists()
    short = robot(tmp_path / "short", "--set", "robot.armature=[0.1]", scenario="franka-impact")
    assert short.returncode == 2
    assert "robot.armature: a Franka has 7 joints, and 1 are given" in short.stderr
