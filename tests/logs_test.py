"""Runs in the ecosystem's own formats: MCAP of JSON, read back with the mcap library's
reader; MCAP of ROS 2 messages, decoded by mcap-ros2-support's decoder and by rosbags; a
rosbag2 folder; a live Foxglove server, read by a WebSocket client."""

import json

import numpy as np
import pytest
from click.testing import CliRunner
from mcap.reader import make_reader

from compliant.cli import cli
from compliant.scenarios import load, validate
from compliant.sim import Result


def messages(path):
    """``{topic: [(log_time, message), ...]}`` and the metadata, by the mcap reader."""
    with open(path, "rb") as f:
        reader = make_reader(f)
        out: dict[str, list] = {}
        for schema, channel, message in reader.iter_messages():
            assert schema.encoding == "jsonschema" and channel.message_encoding == "json"
            out.setdefault(channel.topic, []).append((message.log_time, json.loads(message.data)))
        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
    return out, metadata


def invoke(*args, code=0):
    result = CliRunner().invoke(cli, [str(a) for a in args])
    assert result.exit_code == code, result.output
    return result


@pytest.mark.parametrize("name", ["paper-6.1", "paper-6.2"])
def test_a_run_writes_an_mcap_equal_to_its_csv(tmp_path, name):
    invoke("run", name, "--out", tmp_path, "--no-plot", "--mcap", "json")
    topics, metadata = messages(tmp_path / "run.mcap")
    csv = Result.read_csv(tmp_path / "timeseries.csv")
    assert {"/force", "/motion", "/law"} <= set(topics)
    for topic in ("/force", "/motion", "/law"):
        times = [t for t, _ in topics[topic]]
        assert times == sorted(times) and len(times) == len(csv.t)
    F = np.array([m["F"] for _, m in topics["/force"]])
    np.testing.assert_array_equal(F, csv["F"])  # to the last digit
    gains = {"paper-6.1": "k_p", "paper-6.2": "beta"}[name]
    np.testing.assert_array_equal([m[gains] for _, m in topics["/law"]], csv[gains])
    scenario = validate(json.loads(metadata["scenario"]["json"]), name)
    assert scenario == load(name)
    assert json.loads(metadata["summary"]["json"])["verdict"]["ok"]


def test_supervisor_faults_are_events_at_their_time(tmp_path):
    invoke("run", "fault-stiffness-jump", "--out", tmp_path, "--no-plot", "--mcap=json", code=1)
    topics, _ = messages(tmp_path / "run.mcap")
    summary = json.loads((tmp_path / "summary.json").read_text())
    faults = [m for _, m in topics["/faults"]]
    assert faults == summary["faults"] and faults[0]["kind"] == "force"
    assert topics["/faults"][0][0] == round(faults[0]["t"] * 1e9)


def test_an_old_run_folder_converts_to_mcap(tmp_path):
    invoke("run", "paper-6.1", "--out", tmp_path, "--no-plot", "--set", "duration=1.0")
    assert not (tmp_path / "run.mcap").exists()
    invoke("convert", tmp_path, "--to", "mcap-json")
    topics, metadata = messages(tmp_path / "run.mcap")
    csv = Result.read_csv(tmp_path / "timeseries.csv")
    np.testing.assert_array_equal([m["F"] for _, m in topics["/force"]], csv["F"])
    assert "summary" in metadata


@pytest.mark.parametrize("text", ["[1, 2]", "{not json", '"a string"'])
def test_a_summary_that_is_not_a_runs_is_refused_in_one_line(tmp_path, text):
    """A summary.json that is no JSON object (a list, broken JSON, a string) is refused
    naming the file, exit 2, and no run.mcap is written (was: a TypeError's traceback)."""
    invoke("run", "paper-6.1", "--out", tmp_path, "--no-plot", "--set", "duration=0.2")
    (tmp_path / "summary.json").write_text(text)
    result = CliRunner().invoke(cli, ["convert", str(tmp_path), "--to", "mcap"])
    assert result.exit_code == 2, result.output
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and "summary.json: not a run's summary" in lines[0], result.output
    assert not (tmp_path / "run.mcap").exists()


def test_view_save_writes_an_rrd_whose_force_equals_the_csv(tmp_path, monkeypatch, rrd_scalars):
    pytest.importorskip("rerun", reason="the optional extra 'view' (rerun-sdk) is not installed")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    result = invoke(
        "run", "paper-6.1-arm", "--out", tmp_path, "--no-plot", "--view", "--set", "duration=1.0"
    )
    assert "no display here: saving run.rrd" in result.output  # live asked, none here
    csv = Result.read_csv(tmp_path / "timeseries.csv")
    times, F = rrd_scalars(tmp_path / "run.rrd", "/force/F")
    np.testing.assert_array_equal(F, csv["F"])
    np.testing.assert_array_equal(times, np.round(csv.t * 1e9).astype(np.int64))
    from rerun.chunk import RrdReader

    entities = {
        chunk.to_record_batch().schema.metadata.get(b"rerun:entity_path")
        for chunk in RrdReader(str(tmp_path / "run.rrd")).store().stream().to_chunks()
    }
    assert {b"/arm/tip", b"/arm/tool"} <= entities  # the arm's pose, as a moving frame


LBF, INCH = 4.4482216152605, 0.0254


def ros2(path):
    """``{topic: [(log_time, decoded), ...]}``, the schemas' encodings and the metadata,
    by mcap-ros2-support's decoder."""
    from mcap_ros2.decoder import DecoderFactory

    out: dict[str, list] = {}
    encodings = set()
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            encodings.add((schema.encoding, channel.message_encoding))
            out.setdefault(channel.topic, []).append((message.log_time, decoded))
        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
    return out, encodings, metadata


def test_a_run_writes_ros2_messages_in_si_units(tmp_path):
    """compliant run paper-6.1 --mcap: every /wrench decodes to a WrenchStamped whose force
    along the normal is the CSV's F in newtons (lbf x 4.4482216152605) to 1e-9, stamped
    with t; the pose in metres; the law's gain k_p (in/lb) in m/N."""
    invoke("run", "paper-6.1", "--out", tmp_path, "--no-plot", "--mcap")
    topics, encodings, metadata = ros2(tmp_path / "run.mcap")
    csv = Result.read_csv(tmp_path / "timeseries.csv")
    assert encodings == {("ros2msg", "cdr")}
    wrench = topics["/wrench"]
    assert len(wrench) == len(csv.t)
    force = np.array([m.wrench.force.z for _, m in wrench])
    np.testing.assert_allclose(force, csv["F"] * LBF, rtol=1e-9, atol=0.0)
    stamps = np.array([m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 for _, m in wrench])
    np.testing.assert_allclose(stamps, csv.t, rtol=0.0, atol=1e-9)
    assert [t for t, _ in wrench] == np.round(csv.t * 1e9).astype(np.int64).tolist()
    assert {m.header.frame_id for _, m in wrench} == {"task"}
    target = np.array([m.wrench.force.z for _, m in topics["/wrench/target"]])
    np.testing.assert_allclose(target, csv["F_target"] * LBF, rtol=1e-9)
    z = np.array([m.pose.position.z for _, m in topics["/pose"]])
    np.testing.assert_allclose(z, csv["x"] * INCH, rtol=1e-12)
    k_p = np.array([m.data for _, m in topics["/signal/k_p"]])
    np.testing.assert_allclose(k_p, csv["k_p"] * INCH / LBF, rtol=1e-12)
    units = metadata["units"]
    assert units["/signal/k_p"] == "m/N" and units["/wrench"] == "N (F)"
    assert json.loads(metadata["summary"]["json"])["verdict"]["ok"]


def test_rosbags_reads_the_file_and_its_rosbag2_conversion(tmp_path):
    from rosbags.highlevel import AnyReader
    from rosbags.rosbag2 import Reader

    invoke("run", "paper-6.2-arm", "--out", tmp_path, "--no-plot", "--set", "duration=0.5")
    invoke("convert", tmp_path, "--to", "mcap")
    invoke("convert", tmp_path, "--to", "rosbag2")
    csv = Result.read_csv(tmp_path / "timeseries.csv")
    listed = {}
    for path in (tmp_path / "run.mcap", tmp_path / "rosbag2"):
        with Reader(path) as reader:
            listed[path.name] = {(c.topic, c.msgtype, c.msgcount) for c in reader.connections}
    assert listed["run.mcap"] == listed["rosbag2"]
    types = {topic: kind for topic, kind, _ in listed["rosbag2"]}
    assert types["/wrench"] == "geometry_msgs/msg/WrenchStamped"
    assert types["/pose"] == "geometry_msgs/msg/PoseStamped"
    assert types["/tf_static"] == "tf2_msgs/msg/TFMessage"
    assert types["/joint_states"] == "sensor_msgs/msg/JointState"
    assert types["/signal/beta"] == "std_msgs/msg/Float64"
    assert ("/wrench", types["/wrench"], len(csv.t)) in listed["rosbag2"]
    with AnyReader([tmp_path / "rosbag2"]) as reader:  # rosbags' own deserialiser
        joints = [c for c in reader.connections if c.topic == "/joint_states"]
        efforts = [
            reader.deserialize(raw, c.msgtype).effort for c, _, raw in reader.messages(joints)
        ]
    np.testing.assert_allclose(np.array(efforts)[:, 0], csv["tau_1"], rtol=1e-12)
    again = CliRunner().invoke(cli, ["convert", str(tmp_path), "--to", "rosbag2"])
    assert again.exit_code == 2 and "rosbag2 exists" in again.output


def test_faults_are_diagnostics_at_their_time(tmp_path):
    invoke("run", "fault-stiffness-jump", "--out", tmp_path, "--no-plot", "--mcap", code=1)
    topics, _, _ = ros2(tmp_path / "run.mcap")
    summary = json.loads((tmp_path / "summary.json").read_text())
    diagnostics = topics["/diagnostics"]
    assert len(diagnostics) == len(summary["faults"])
    for (ns, message), fault in zip(diagnostics, summary["faults"], strict=True):
        (status,) = message.status
        assert ns == round(fault["t"] * 1e9) and status.level == 2
        assert status.name == f"compliant/{fault['kind']}" and status.message == fault["detail"]


def test_the_arm_s_task_frame_turns_its_y_normal_to_z(tmp_path):
    """On the arm the normal is the world's y: /tf_static turns it to the task's z, and the
    tool's orientation in the task frame starts as the identity (the tool along z)."""
    invoke(
        "run", "paper-6.1-arm", "--out", tmp_path, "--no-plot", "--mcap", "--set", "duration=0.1"
    )
    topics, _, _ = ros2(tmp_path / "run.mcap")
    ((_, tf),) = topics["/tf_static"]
    t = tf.transforms[0]
    assert (t.header.frame_id, t.child_frame_id) == ("world", "task")
    from scipy.spatial.transform import Rotation

    q = t.transform.rotation
    R = Rotation.from_quat([q.x, q.y, q.z, q.w]).as_matrix()
    assert pytest.approx([0.0, 1.0, 0.0], abs=1e-12) == R @ [0.0, 0.0, 1.0]  # z: the world's y
    o = topics["/pose"][0][1].pose.orientation
    assert (o.w, o.x, o.y, o.z) == pytest.approx((1.0, 0.0, 0.0, 0.0), abs=1e-6)


def test_view_foxglove_serves_the_run_to_a_websocket_client(tmp_path):
    """compliant run --view foxglove: a WebSocket client (websockets) on the Foxglove
    protocol sees /wrench advertised as a ROS 2 WrenchStamped, subscribes, and receives
    every sample, which rosbags decodes to the CSV's force in newtons."""
    pytest.importorskip(
        "foxglove", reason="the optional extra 'view' (foxglove-sdk) is not installed"
    )
    import struct
    import subprocess
    import sys

    from rosbags.typesys import Stores, get_typestore
    from websockets.sync.client import connect

    command = [sys.executable, "-m", "compliant.cli", "run", "paper-6.1", "--out", str(tmp_path)]
    options = ["--no-plot", "--set", "duration=1.0", "--view", "foxglove", "--port", "0"]
    server = subprocess.Popen([*command, *options], stdout=subprocess.PIPE, text=True)
    try:
        for line in server.stdout:
            if line.startswith("Foxglove: ws://127.0.0.1:"):
                break
        url = line.split()[1]
        received = []
        with connect(url, subprotocols=["foxglove.sdk.v1"], open_timeout=10) as ws:
            channels = {}
            while "/wrench" not in channels:
                frame = json.loads(ws.recv(timeout=10))
                if frame["op"] == "advertise":
                    channels.update({c["topic"]: c for c in frame["channels"]})
            wrench = channels["/wrench"]
            assert (wrench["schemaName"], wrench["encoding"]) == (
                "geometry_msgs/msg/WrenchStamped",
                "cdr",
            )
            ws.send(
                json.dumps(
                    {"op": "subscribe", "subscriptions": [{"id": 1, "channelId": wrench["id"]}]}
                )
            )
            while len(received) < 1001:
                frame = ws.recv(timeout=10)
                if isinstance(frame, bytes) and frame[0] == 1:  # message data
                    subscription, ns = struct.unpack_from("<IQ", frame, 1)
                    received.append((subscription, ns, frame[13:]))
    finally:
        server.terminate()
        assert server.wait(20) == 0
        server.stdout.close()
    csv = Result.read_csv(tmp_path / "timeseries.csv")
    store = get_typestore(Stores.ROS2_HUMBLE)
    force = [
        store.deserialize_cdr(data, "geometry_msgs/msg/WrenchStamped").wrench.force.z
        for _, _, data in received
    ]
    assert {s for s, _, _ in received} == {1}
    assert [ns for _, ns, _ in received] == np.round(csv.t * 1e9).astype(np.int64).tolist()
    np.testing.assert_allclose(force, csv["F"] * LBF, rtol=1e-9)


def test_view_foxglove_streams_a_robot_run_while_it_runs(tmp_path):
    """compliant robot --view foxglove (the arm model in process): a client that
    subscribes while the task runs receives /wrench as it is recorded, each message
    the CSV's row of its time."""
    pytest.importorskip(
        "foxglove", reason="the optional extra 'view' (foxglove-sdk) is not installed"
    )
    import struct
    import subprocess
    import sys

    from rosbags.typesys import Stores, get_typestore
    from websockets.exceptions import ConnectionClosed
    from websockets.sync.client import connect

    command = [sys.executable, "-m", "compliant.cli", "robot", "ur-press", "--robot", "arm"]
    options = ["--out", str(tmp_path), "--view", "foxglove", "--port", "0"]
    client = subprocess.Popen([*command, *options], stdout=subprocess.PIPE, text=True)
    received = []
    try:
        for line in client.stdout:
            if line.startswith("Foxglove: ws://127.0.0.1:"):
                break
        with connect(line.split()[1], subprotocols=["foxglove.sdk.v1"], open_timeout=10) as ws:
            try:
                while True:
                    frame = ws.recv(timeout=30)
                    if isinstance(frame, str):
                        frame = json.loads(frame)
                        for c in frame.get("channels", []) if frame["op"] == "advertise" else []:
                            if c["topic"] == "/wrench":
                                subscribe = [{"id": 3, "channelId": c["id"]}]
                                ws.send(json.dumps({"op": "subscribe", "subscriptions": subscribe}))
                    elif frame[0] == 1:
                        received.append((*struct.unpack_from("<IQ", frame, 1), frame[13:]))
            except ConnectionClosed:  # the task ended: the server stopped
                pass
    finally:
        assert client.wait(120) == 0
        client.stdout.close()
    csv = Result.read_csv(tmp_path / "timeseries.csv")
    store = get_typestore(Stores.ROS2_HUMBLE)
    rows = {ns: i for i, ns in enumerate(np.round(csv.t * 1e9).astype(np.int64).tolist())}
    assert len(received) > len(csv.t) / 2  # subscribed early in the run
    for _, ns, data in received:
        force = store.deserialize_cdr(data, "geometry_msgs/msg/WrenchStamped").wrench.force.z
        assert force == csv["F"][rows[ns]]  # newtons already: a robot scenario is SI


def test_the_foxglove_layout_names_topics_the_runs_have():
    """docs/foxglove-layout.json plots and shows only topics that runs publish (the
    uniform law's estimate, the adaptive PI's gain, the force, the pose, the faults)."""
    from pathlib import Path

    from compliant.report.ros2_log import ros2_messages
    from compliant.scenarios import run_cases

    layout = json.loads((Path(__file__).parents[1] / "docs" / "foxglove-layout.json").read_text())
    named = set()
    for config in layout["configById"].values():
        named |= {p["value"].split(".")[0] for p in config.get("paths", [])}
        named |= set(config.get("topics", {}))
        named |= {config["topicPath"]} if "topicPath" in config else set()
    published = set()
    for name in ("paper-6.1", "uniform", "fault-stiffness-jump"):
        (case,) = run_cases(load(name, ["duration=0.2"]))
        topics, _ = ros2_messages(case.result)
        published |= {topic for topic, _, messages in topics if messages}
    assert named <= published | {"/diagnostics"}, named - published
    assert {"/wrench", "/wrench/target", "/signal/k_e_hat", "/signal/k_p", "/pose"} <= named


def test_the_packed_encoders_are_mcap_ros2_s_byte_for_byte():
    """The struct-packed CDR of Float64, WrenchStamped and PoseStamped (any frame name's
    length, the padding after it) equals mcap-ros2-support's dynamic encoder's."""
    from compliant.report.ros2_log import Encoders

    encoders = Encoders()
    rng = np.random.default_rng(5)
    for frame in ("", "t", "task", "world_frame", "a" * 8):
        header = {"stamp": {"sec": 12, "nanosec": 345_678_901}, "frame_id": frame}
        v = rng.normal(size=7).tolist()
        messages = {
            "std_msgs/msg/Float64": {"data": v[0]},
            "geometry_msgs/msg/WrenchStamped": {
                "header": header,
                "wrench": {
                    "force": dict(zip("xyz", v[:3], strict=True)),
                    "torque": dict(zip("xyz", v[3:6], strict=True)),
                },
            },
            "geometry_msgs/msg/PoseStamped": {
                "header": header,
                "pose": {
                    "position": dict(zip("xyz", v[:3], strict=True)),
                    "orientation": dict(zip("xyzw", v[3:], strict=True)),
                },
            },
        }
        for kind, message in messages.items():
            assert encoders.encode(kind, message) == encoders.dynamic(kind, message), (kind, frame)
