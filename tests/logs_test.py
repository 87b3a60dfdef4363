"""Runs in the ecosystem's own formats: MCAP, read back with the mcap library's reader."""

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
    invoke("run", name, "--out", tmp_path, "--no-plot", "--mcap")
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
    invoke("run", "fault-stiffness-jump", "--out", tmp_path, "--no-plot", "--mcap", code=1)
    topics, _ = messages(tmp_path / "run.mcap")
    summary = json.loads((tmp_path / "summary.json").read_text())
    faults = [m for _, m in topics["/faults"]]
    assert faults == summary["faults"] and faults[0]["kind"] == "force"
    assert topics["/faults"][0][0] == round(faults[0]["t"] * 1e9)


def test_an_old_run_folder_converts_to_mcap(tmp_path):
    invoke("run", "paper-6.1", "--out", tmp_path, "--no-plot", "--set", "duration=1.0")
    assert not (tmp_path / "run.mcap").exists()
    invoke("convert", tmp_path, "--to", "mcap")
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
