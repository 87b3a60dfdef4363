"""Compliant motion on the project's 7-DOF arm model, in process (the UR emulator's arm):
a wipe across strips 10 times stiffer each, against friction, on a tilted plane; what it
must show (issue 25), the frame and signs under tilts, the friction the wrist sensor
reads, and the path stopped by a lateral fault and by a force stop."""

import subprocess
import sys

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from compliant.control import ControlStage
from compliant.robot.arm_robot import ArmRobot
from compliant.robot.loop import run_robot
from compliant.scenarios import build_compensator, load

COMPLIANT = [sys.executable, "-m", "compliant.cli"]


class Recording(ArmRobot):
    """The arm model, keeping every sample's pose and wrench (base frame)."""

    def __init__(self, scenario):
        super().__init__(scenario)
        self.samples = []

    def _sample(self):
        sample = super()._sample()
        self.samples.append(sample)
        return sample


def wipe(name="wipe-arm", *sets):
    scenario = load(name, list(sets))
    robot = Recording(scenario)
    result = run_robot(
        scenario, robot, ControlStage(build_compensator(scenario), scenario.supervisor)
    )
    return scenario, robot, result


@pytest.fixture(scope="module")
def wiped():
    """wipe-arm as the scenario says, run once for the tests that read it."""
    return wipe()


def test_the_wipe_holds_its_force_across_the_strips_and_completes(wiped):
    """wipe-arm: 10 cm at up to 2 cm/s across 2,000, 20,000 and 200,000 N/m, friction 0.3,
    a 20-degree plane, the uniform law on the normal: the whole path, no fault, the force
    within 10% over at least 80% of it, a peak under 25 N, the tool within 1 mm of the
    path; the override cut the speed at the transitions and never let it exceed 2 cm/s."""
    scenario, _, r = wiped
    m = r.meta
    assert m["ending"] == "completed" and m["faults"] == []
    assert m["path_done"] == 1.0 and m["path_length_m"] == pytest.approx(0.1)
    assert m["force_in_band"] >= 0.8 and m["F_n_peak"] <= 25.0 and m["d_lat_max"] <= 1e-3
    c = r.columns
    moving = (c["phase"] == 2) & (c["s"] > 0)
    speed = np.diff(c["s"]) / scenario.dt
    assert speed.max() <= 0.02 * (1 + 1e-9) and speed.min() >= -1e-12
    assert c["feed"][moving].min() == pytest.approx(scenario.path.min_feed)  # slowed
    assert np.all(c["F_n"] == c["F"])
    rest = (c["phase"] == 2) & (c["s"] == 0)
    settle = scenario.path.settle_band * 10.0
    assert np.all(np.abs(c["F"][rest][-int(0.3 / scenario.dt) :] - 10.0) <= settle)  # settled


@pytest.mark.slow
def test_tilting_the_task_frame_changes_no_figure():
    """The same wipe (4.5 cm, across the first strip's edge) on planes tilted 0, 20 and 45
    degrees about the base x and y axes:
    the frame is right and so are the signs (the emulator's arm sees the task frame, so
    a wrong turn or sign anywhere between the base frame and it would show here)."""
    figures = ("path_done", "force_in_band", "F_n_peak", "d_lat_max")
    short = "path.waypoints=[[0.0, 0.0], [0.045, 0.0]]"  # across the first strip's edge
    base = {k: wipe("ur-wipe", short, "robot.tilt=[0.0, 0.0, 0.0]")[2].meta[k] for k in figures}
    for tilt in ("[20.0, 0.0, 0.0]", "[45.0, 0.0, 0.0]", "[0.0, 20.0, 0.0]", "[0.0, 45.0, 0.0]"):
        m = wipe("ur-wipe", short, f"robot.tilt={tilt}")[2].meta
        assert m["faults"] == [] and m["path_done"] == 1.0
        assert abs(m["force_in_band"] - base["force_in_band"]) <= 0.01, tilt
        assert abs(m["F_n_peak"] - base["F_n_peak"]) <= 0.1, tilt  # N, of a 1 N band
        assert abs(m["d_lat_max"] - base["d_lat_max"]) <= 1e-5, tilt


def test_the_wrist_sensor_reads_coulombs_friction_along_the_path(wiped):
    """On the softest strip at full speed the tool drags the surface along the path with
    0.3 times the normal force: the wrist F/T sensor's reading (MuJoCo's, with the tool's
    inertia in it) along the path's direction, against 0.3 F_n within 5%; none without
    friction."""
    scenario, robot, r = wiped
    c = r.columns
    frame = scenario.robot.frame
    cruise = (c["phase"] == 2) & (c["s"] > 0.005) & (c["s"] < 0.025) & (c["feed"] == 1.0)
    wrench = np.array([s.wrench[:3] for s in robot.samples[: len(c["t"])]])
    along, normal = wrench @ frame[:, 0], wrench @ frame[:, 2]
    np.testing.assert_allclose(along[cruise], 0.3 * normal[cruise], rtol=0.05)
    scenario, robot, r = wipe(
        "wipe-arm", "environment.friction=0.0", "path.waypoints=[[0.0, 0.0], [0.025, 0.0]]"
    )
    c = r.columns
    cruise = (c["phase"] == 2) & (c["s"] > 0.005) & (c["s"] < 0.02) & (c["feed"] == 1.0)
    wrench = np.array([s.wrench[:3] for s in robot.samples[: len(c["t"])]])
    assert np.abs(wrench[cruise] @ frame[:, 0]).max() < 0.01 * 10.0  # the tool's inertia only


def test_the_garbage_collector_never_traverses_the_startup_objects_in_the_loop():
    """A full collection of this process (MuJoCo, scipy imported) takes some 50 ms, 50
    periods of a 1 kHz robot: the loop freezes what exists when the task starts (the
    samples see it frozen) and unfreezes it at the end."""
    import gc

    frozen = []

    class Watching(Recording):
        def _sample(self):
            if len(self.samples) % 500 == 0:  # the count walks the frozen objects: seldom
                frozen.append(gc.get_freeze_count())
            return super()._sample()

    scenario = load("wipe-arm", ["path.waypoints=[[0.0, 0.0], [0.005, 0.0]]"])
    stage = ControlStage(build_compensator(scenario), scenario.supervisor)
    run_robot(scenario, Watching(scenario), stage)
    assert len(frozen) > 5 and min(frozen) > 10_000  # at each sample looked at: the imports
    assert gc.get_freeze_count() == 0


def test_a_lateral_fault_stops_the_path_and_retracts():
    _, _, r = wipe("wipe-arm", "path.max_lateral=5e-6")
    m = r.meta
    assert m["ending"] == "fault" and m["faults"][0]["kind"] == "lateral"
    assert "mm from the path" in m["faults"][0]["detail"]
    assert m["path_done"] < 1.0 and r.columns["phase"][-1] == 3
    assert abs(r.columns["F"][-1]) < 0.5  # off the surface: the wrist sensor's free reading


def test_a_fault_before_the_path_ends_the_task_at_once():
    """A force stop during the press, before the path starts: the task ends there and
    retracts (it waited for the whole duration, holding the setpoint, before)."""
    _, _, r = wipe("wipe-arm", "supervisor.F_stop=9.0")
    c, m = r.columns, r.meta
    assert [f["kind"] for f in m["faults"]] == ["force"] and m["ending"] == "fault"
    assert m["path_done"] == 0.0 and m["dwell_from"] is not None
    retract = c["t"][np.argmax(c["phase"] == 3)]
    assert retract - m["faults"][0]["t"] < 0.1  # s: the retraction begins at once
    assert abs(c["F"][-1]) < 0.5 and c["phase"][-1] == 3


def test_a_force_stop_on_the_path_halts_it_and_retracts():
    """A force stop at 12 N: the first stiffer strip trips it, the supervisor retracts
    along the normal, the path brakes to rest where it is and the run ends off the
    surface."""
    _, _, r = wipe("wipe-arm", "supervisor.F_stop=12.0")
    c, m = r.columns, r.meta
    assert [f["kind"] for f in m["faults"]] == ["force"] and m["ending"] == "fault"
    assert m["F_n_peak"] == pytest.approx(np.max(c["F"][c["phase"] >= 2]))  # retract's too
    stopped = c["t"] >= m["faults"][0]["t"]
    assert 0.2 < m["path_done"] < 0.5  # on the transition to 20,000 N/m
    assert np.ptp(c["s"][stopped]) < 0.02**2 / (2 * 0.1) + 0.02 * (0.1 / 2.0) + 1e-9
    assert abs(c["F"][-1]) < 0.5 and c["phase"][-1] == 3


def test_compliant_run_on_a_robot_scenario_runs_the_arm_model(tmp_path):
    done = subprocess.run(
        [
            *COMPLIANT,
            "run",
            "wipe-arm",
            "--out",
            str(tmp_path / "w"),
            "--mcap",
            "--set",
            "path.waypoints=[[0.0, 0.0], [0.02, 0.0]]",
        ],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    assert "path: 100% done" in done.stdout
    assert (tmp_path / "w" / "wipe.png").stat().st_size > 10_000
    with (tmp_path / "w" / "run.mcap").open("rb") as f:  # ROS 2 messages (mcap-ros2-support)
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        channels = {c.topic: c for c in reader.get_summary().channels.values()}
        last, tf = {}, None
        for _, channel, _, decoded in reader.iter_decoded_messages():
            if channel.topic.startswith("/signal/"):
                last[channel.topic] = decoded.data
            elif channel.topic == "/tf_static":
                tf = decoded.transforms[0]
    assert {"/signal/s", "/signal/d_lat", "/signal/feed"} <= set(channels)
    assert "/joint_states" not in channels  # a robot's run: no arm's joints
    assert last["/signal/s"] == pytest.approx(0.02)  # m of path
    assert (tf.header.frame_id, tf.child_frame_id) == ("base", "task")
    q = tf.transform.rotation
    from scipy.spatial.transform import Rotation

    frame = load("wipe-arm").robot.frame  # the task frame of the 20-degree plane
    assert Rotation.from_quat([q.x, q.y, q.z, q.w]).as_matrix() == pytest.approx(frame, abs=1e-12)
    for args, said in (
        (
            ["robot", "wipe-arm", "--robot", "arm", "--host", "127.0.0.1"],
            "--robot arm runs in process and takes no --host",
        ),
        (["robot", "wipe-arm", "--robot", "ur"], "--robot ur needs --host"),
        (["run", "wipe-arm", "--check-conditioning"], "--check-conditioning: wipe-arm is a robot"),
    ):
        refused = subprocess.run(
            [*COMPLIANT, *args, "--out", str(tmp_path / "x")],
            capture_output=True,
            text=True,
        )
        assert refused.returncode == 2 and said in refused.stderr, refused.stderr


def test_a_raster_is_wiped_through_its_half_circles_without_a_rest():
    """Two passes of 5 mm, 5 mm apart, joined by a half circle (radius 2.5 mm): the path's
    length is the closed form's, the tool keeps within 1 mm of the arc and never rests
    before the end (a corner would stop it)."""
    scenario, _, r = wipe(
        "wipe-arm",
        "path.waypoints=[]",
        "path.raster=[0.005, 0.005, 2]",
        "path.speed=0.01",
        "path.dwell=0.2",
    )
    m = r.meta
    assert m["ending"] == "completed" and m["faults"] == []
    assert m["path_length_m"] == pytest.approx(0.01 + np.pi * 0.0025)
    assert m["path_done"] == 1.0 and m["d_lat_max"] <= 1e-3
    c = r.columns
    s = c["s"][c["phase"] == 2]
    speed = np.diff(s) / scenario.dt
    inside = (s[1:] > 0.001) & (s[1:] < m["path_length_m"] - 0.001)
    assert speed[inside].min() > 0.2 * 0.01 * 0.9  # the feed's floor, never a rest


def test_a_path_the_duration_does_not_finish_is_not_completed(tmp_path):
    """A wipe whose duration runs out before its path's end ends ``incomplete`` (its
    figures say how far it got) and the command exits 1: a path not done is not done."""
    _, _, r = wipe("wipe-arm", "duration=3.0")
    assert r.meta["ending"] == "incomplete" and 0.0 < r.meta["path_done"] < 1.0
    done = subprocess.run(
        [*COMPLIANT, "run", "wipe-arm", "--set", "duration=3.0", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 1 and "(incomplete)" in done.stdout
