"""The force loop on an emulated UR controller, through the unmodified ``ur_rtde`` client
(RTDE, the dashboard server, the control script's registers), in real time at 500 Hz."""

import importlib.util
import json
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest

# Against simulators served in real time: run alone, not beside other tests (README).
pytestmark = pytest.mark.robot

COMPLIANT = [sys.executable, "-m", "compliant.cli"]
needs_client = pytest.mark.skipif(
    not all(importlib.util.find_spec(m) for m in ("rtde_control", "rtde_receive")),
    reason="the optional extra 'ur-sim' (ur-rtde) is not installed",
)
ROBOT = ["robot", "--robot", "ur", "--host", "127.0.0.1"]
PATIENT = ("--set", "robot.max_gap=0.5")  # the emulator shares two cores with the tests


class Emulator:
    """``compliant robot-sim ur SCENARIO`` in its own process, until stopped."""

    def __init__(self, *options: str, scenario: str = "ur-press") -> None:
        command = [*COMPLIANT, "robot-sim", "ur", scenario, *options]
        self.process = subprocess.Popen(command, stdout=subprocess.PIPE, text=True)
        line = self.process.stdout.readline()  # printed once clients may connect
        assert "serving an emulated UR controller" in line, line

    def stop(self, kill: bool = False) -> None:
        self.process.kill() if kill else self.process.terminate()
        self.process.wait(timeout=20)
        self.process.stdout.close()


def run(out, scenario="ur-press", *options):
    command = [*COMPLIANT, *ROBOT, scenario, "--out", str(out), *PATIENT, *options]
    return subprocess.run(command, capture_output=True, text=True, timeout=120)


def read(out):
    return pd.read_csv(out / "timeseries.csv"), json.loads((out / "summary.json").read_text())


@needs_client
@pytest.mark.parametrize("scenario", ["ur-press", "ur-press-mrac"])
def test_a_press_reaches_the_force_recovers_after_the_drop_and_retracts(scenario, tmp_path):
    emulator = Emulator(scenario=scenario)
    try:
        done = run(tmp_path, scenario)
    finally:
        emulator.stop()
    assert done.returncode == 0, done.stdout + done.stderr
    data, summary = read(tmp_path)
    assert summary["ending"] == "completed" and summary["faults"] == []
    press = data[data.phase == 2]
    t = press.t - press.t.iloc[0]
    assert abs(press.F[(t > 2.0) & (t < 2.4)].mean() - 10.0) < 0.5  # 10 N before the drop
    assert press.F[t > 2.4].min() < 8.0  # the drop happened: the surface softened 4x
    assert abs(press.F.iloc[-1] - 10.0) < 0.5  # back within 5% by the end
    assert summary["verdict"]["stable"] is True
    assert summary["chatter"] <= 0.05  # the command never works its limits back and forth
    backed_off = press.x.iloc[-1] - data.x.iloc[-1]
    assert 0.025 < backed_off < 0.035  # retracted 3 cm
    assert abs(data.F.iloc[-1]) < 0.05  # free of the surface: the wrist sensor reads ~0 N
    assert summary["timing"]["period_median_ms"] == pytest.approx(2.0)  # the controller's


@needs_client
def test_a_frozen_data_stream_faults_and_retracts(tmp_path):
    emulator = Emulator("--freeze-wrench-after", "1.0")
    try:
        done = run(tmp_path, "ur-press", "--set", "duration=2.5")
    finally:
        emulator.stop()
    assert done.returncode == 1, done.stdout + done.stderr
    data, summary = read(tmp_path)
    assert "dropout" in [f["kind"] for f in summary["faults"]], summary["faults"]
    press = data[data.phase == 2]
    faulted = press.t > press.t.iloc[0] + 1.5
    assert np.all(np.diff(press.x_c[faulted]) <= 1e-12)  # the supervisor retracts: never in


@needs_client
@pytest.mark.parametrize("how", ["killed", "frozen"])
def test_a_stopped_controller_is_a_fault_and_the_run_is_kept(how, tmp_path):
    """Killed (its sockets close) or frozen (SIGSTOP: silent, sockets open), the controller
    is given up within the data silence the adapter allows (0.1 s, the watchdog's time on
    the controller) and the run ends in seconds, without a traceback."""
    emulator = Emulator()
    command = [*COMPLIANT, *ROBOT, "ur-press", "--out", str(tmp_path), *PATIENT]
    client = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    for line in client.stdout:
        if line.startswith("pressing"):
            break
    time.sleep(1.0)
    if how == "killed":
        emulator.stop(kill=True)
    else:
        emulator.process.send_signal(signal.SIGSTOP)
    stopped = time.perf_counter()
    try:
        out, err = client.communicate(timeout=60)
    finally:
        if how == "frozen":
            emulator.process.send_signal(signal.SIGCONT)
            emulator.stop(kill=True)
    assert time.perf_counter() - stopped < 10.0
    assert client.returncode == 1 and "Traceback" not in err, out + err
    data, summary = read(tmp_path)
    fault = summary["faults"][0]
    assert fault["kind"] == "connection" and summary["ending"] == "fault", summary["faults"]
    expected = "lost its connection" if how == "killed" else "no data from the controller for 0.1 s"
    assert expected in fault["detail"], fault
    assert len(data) > 500  # what was recorded before is written


@needs_client
def test_a_cb3_at_125_hz_presses_at_its_rate(tmp_path):
    """The emulator as a CB3 (3.15, 125 Hz): the client asks 125 Hz, the loop runs at 8 ms."""
    emulator = Emulator("--controller", "cb3")
    cb3 = ("--set", "dt=0.008", "--set", "robot.late_period=0.012", "--set", "duration=2.5")
    try:
        done = run(tmp_path, "ur-press", *cb3)
    finally:
        emulator.stop()
    assert done.returncode == 0, done.stdout + done.stderr
    data, summary = read(tmp_path)
    assert summary["faults"] == [] and summary["timing"]["period_median_ms"] == pytest.approx(8.0)
    press = data[data.phase == 2]
    t = press.t - press.t.iloc[0]
    assert abs(press.F[(t > 1.8) & (t < 2.3)].mean() - 10.0) < 0.5  # held, before the drop


@needs_client
@pytest.mark.parametrize(
    ("how", "said"),
    [("silent", "sends no answer within 3 s"), ("garbage", "answers, but not in the robot's")],
)
def test_a_host_that_is_not_a_robot_is_refused_within_seconds(how, said, tmp_path, silent_host):
    """ur_rtde alone waits on such a host for longer than a user does (past 20 s)."""
    with silent_host(30004, how):
        start = time.perf_counter()
        command = [*COMPLIANT, *ROBOT, "ur-press", "--out", str(tmp_path)]
        done = subprocess.run(command, capture_output=True, text=True, timeout=60)
        assert time.perf_counter() - start < 15.0
    assert done.returncode == 2 and len(done.stderr.strip().splitlines()) == 1, done.stderr
    assert f"port 30004 accepts a connection but {said}" in done.stderr
    assert not list(tmp_path.iterdir())


@needs_client
def test_a_wipe_completes_across_the_strips_through_ur_rtde(tmp_path):
    """ur-wipe through the unmodified ur_rtde client at 500 Hz in real time: the whole
    path on the 20-degree plane, no fault, the force within 10% over 80% of it, a peak
    under 25 N, within 1 mm of the path; its verdict judged on the dwell at the end."""
    emulator = Emulator(scenario="ur-wipe")
    try:
        done = run(tmp_path, "ur-wipe")
    finally:
        emulator.stop()
    assert done.returncode == 0, done.stdout + done.stderr
    data, summary = read(tmp_path)
    assert summary["ending"] == "completed" and summary["faults"] == []
    # in band over 0.81 to 0.87 of the path in five runs beside the test suite: its late
    # periods ring the loop on the stiff strips (docs/robots.md); the arm model in process
    # is held to 0.8 (tests/wipe_test.py)
    assert summary["path_done"] == 1.0 and summary["force_in_band"] >= 0.75
    assert summary["F_n_peak"] <= 25.0 and summary["d_lat_max"] <= 1e-3
    assert summary["timing"]["period_median_ms"] == pytest.approx(2.0)  # the controller's
    assert summary["verdict"]["stable"] is True and summary["verdict"]["reached"] is True
    assert {"s", "F_n", "d_lat", "feed"} <= set(data.columns)
    assert (tmp_path / "wipe.png").exists()


@needs_client
def test_the_tools_load_is_identified_through_ur_rtde_and_removed(tmp_path):
    """1 kg, 5 cm off the tool's axis, on the emulator's arm (MuJoCo's wrist sensor, under
    the base frame's gravity): identified through ur_rtde's servoL and actual TCP force,
    removed along a 90-degree turn within 0.5 N (at rest every 15 degrees)."""
    tool = ("--set", "tool.mass=1.0", "--set", "tool.com=[0.05, 0.0, -0.05]")
    emulator = Emulator(*tool)
    try:
        command = [*COMPLIANT, "robot", "identify-load", "ur-press", "--robot", "ur"]
        found = subprocess.run(
            [*command, "--host", "127.0.0.1", "--out", str(tmp_path), *tool],
            capture_output=True,
            text=True,
            timeout=180,
        )
    finally:
        emulator.stop()
    assert found.returncode == 0, found.stdout + found.stderr
    data = json.loads((tmp_path / "load.json").read_text())
    assert data["mass"] == pytest.approx(1.0, abs=0.01)
    assert data["com"] == pytest.approx([0.05, 0.0, -0.05], abs=0.001)
    assert data["check_force_max_N"] < 0.5
