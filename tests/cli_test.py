"""The command line: files written, exit status 2 with one line for user mistakes."""

import csv
import json
import subprocess
import sys

import numpy as np
import pytest
from click.testing import CliRunner

from compliant.cli import cli
from compliant.sim import Result


def invoke(*args):
    return CliRunner().invoke(cli, list(args))


def test_list_shows_the_builtins():
    result = invoke("list")
    assert result.exit_code == 0
    for name in ("paper-6.1", "paper-6.2", "adaptive-pid"):
        assert name in result.output


def test_run_writes_timeseries_summary_and_figure(tmp_path):
    out = tmp_path / "run"
    result = invoke("run", "paper-6.2", "--out", str(out))
    assert result.exit_code == 0, result.output
    with open(out / "timeseries.csv") as f:
        rows = list(csv.DictReader(f))
    assert {"t", "F", "F_target", "alpha", "beta"} <= set(rows[0])
    assert len(rows) == 5001 and float(rows[-1]["t"]) == pytest.approx(5.0)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["scenario"] == "paper-6.2" and summary["samples"] == 5001
    assert summary["F_final"] == pytest.approx(float(rows[-1]["F"]))
    assert (out / "figure.png").stat().st_size > 10_000


def test_run_admittance_records_k_p(tmp_path):
    result = invoke(
        "run", "paper-6.1", "--out", str(tmp_path), "--no-plot", "--set", "duration=0.5"
    )
    assert result.exit_code == 0, result.output
    header = (tmp_path / "timeseries.csv").read_text().splitlines()[0].split(",")
    assert {"t", "F", "F_target", "F_r", "k_p"} <= set(header)
    assert not (tmp_path / "figure.png").exists()


def test_run_a_sweep_writes_long_form(tmp_path):
    result = invoke("run", "adaptive-pid", "--out", str(tmp_path), "--no-plot")
    assert result.exit_code == 0, result.output
    with open(tmp_path / "timeseries.csv") as f:
        rows = list(csv.DictReader(f))
    assert next(iter(rows[0])) == "environment.k_en"
    assert {r["environment.k_en"] for r in rows} == {"10.0", "100.0", "1000.0"}
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert [c["environment.k_en"] for c in summary["cases"]] == [10.0, 100.0, 1000.0]


def test_run_a_scenario_file(tmp_path):
    text = tmp_path / "s.toml"
    text.write_text(
        "duration = 0.3\ndt = 0.001\n[axis]\na = 10.0\nb = 25.0\nK_m = 1e4\n"
        "[environment]\nk_en = 100.0\n[reference]\nx_r = 0.2\n"
        "[target]\ntau_m = 0.2\nk_m = 50.0\n"
        '[controller]\ntype = "lag"\nk_d = 0.05\nk_s = 1.0\n'
    )
    result = invoke("run", str(text), "--out", str(tmp_path / "o"), "--no-plot")
    assert result.exit_code == 0, result.output
    assert (tmp_path / "o" / "timeseries.csv").exists()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["run", "no-such"], "unknown scenario 'no-such'"),
        (["run", "paper-6.1", "--set", "controller.k_i"], "malformed --set"),
        (["run", "paper-6.1", "--set", "controller.k_z=1"], "controller.k_z: unknown key"),
        (["run", "paper-6.1", "--set", "controller.k_i='x'"], "controller.k_i: expected a number"),
    ],
)
def test_user_errors_exit_2_with_one_line(tmp_path, args, message):
    proc = subprocess.run(
        [sys.executable, "-m", "compliant.cli", *args, "--out", str(tmp_path / "o")],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0] and "Traceback" not in proc.stderr
    assert not (tmp_path / "o").exists()  # nothing written for a bad scenario


def test_out_that_is_a_file_is_refused_and_kept(tmp_path):
    target = tmp_path / "taken"
    target.write_text("keep me")
    result = invoke("run", "paper-6.1", "--out", str(target), "--set", "duration=0.1")
    assert result.exit_code == 2 and "not a directory" in result.output
    assert target.read_text() == "keep me"


def test_a_diverging_loop_is_reported_without_traceback_and_kept(tmp_path):
    """beta = -1: strong positive force feedback, the force grows without bound: exit 1,
    one verdict line, and what the loop computed up to the divergence written with that
    verdict (issue 28: nothing was written before; a run without a supervisor that
    diverges, paper-6.2 with gamma1 = 1e90, too)."""
    result = invoke(
        "run",
        "paper-6.2",
        "--out",
        str(tmp_path),
        "--no-plot",
        "--set",
        "controller={type='lag-feedforward', k_d=0.05, k_s=1.0, alpha=0.0, beta=-1.0}",
        "--set",
        "target.tau_m=0.2",
        "--set",
        "target.k_m=50",
        "--set",
        "duration=15",
    )
    assert result.exit_code == 1
    assert "verdict: UNSTABLE, diverged: the loop diverged at t =" in result.output
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["verdict"]["stable"] is False and not summary["verdict"]["ok"]
    recorded = Result.read_csv(tmp_path / "timeseries.csv")
    assert len(recorded.t) == summary["samples"] > 2 and np.all(np.isfinite(recorded["F"]))
    t = float(summary["diverged"].split("t = ")[1].split(" s")[0])
    assert recorded.t[-1] == pytest.approx(t - 0.001)  # every sample before it
    out = tmp_path / "g"
    result = CliRunner().invoke(
        cli, ["run", "paper-6.2", "--out", str(out), "--set", "controller.gamma1=1e90"]
    )
    assert result.exit_code == 1 and (out / "timeseries.csv").is_file()
    assert (out / "figure.png").is_file() and "diverged" in result.output


def test_analyze_json_has_the_contract_keys():
    result = invoke("analyze", "paper-6.1", "--json")
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    for key in (
        "k_e_max_continuous",
        "k_e_max_sampled",
        "poles_continuous",
        "poles_sampled",
        "conditions",
        "stable_continuous",
        "stable_sampled",
    ):
        assert key in data
    assert data["k_e_max_continuous"] == pytest.approx(169.49, abs=0.01)
    assert data["period"] == 0.001 and data["k_e_max_sampled"] < data["k_e_max_continuous"]
    assert {c["equation"] for c in data["conditions"]} == {"(29)", "(26)"}
    slower = json.loads(
        invoke("analyze", "paper-6.1", "--json", "--period", "0.01", "--delay", "1").output
    )
    assert slower["k_e_max_sampled"] < data["k_e_max_sampled"]


def test_analyze_no_finite_limit_is_null():
    result = invoke(
        "analyze",
        "paper-6.2",
        "--json",
        "--set",
        "controller={type='lag-feedforward', k_d=0.05, k_s=1.0, alpha=0.002, beta=0.01}",
        "--set",
        "target.tau_m=0.2",
        "--set",
        "target.k_m=50",
    )
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    assert data["k_e_max_continuous"] is None and data["k_e_max_sampled"] > 1e4


def test_analyze_writes_figures(tmp_path):
    result = invoke("analyze", "paper-6.1", "--plot", str(tmp_path))
    assert result.exit_code == 0, result.output
    assert "169.492" in result.output
    for name in ("rlocus.png", "sampled-limit.png"):
        assert (tmp_path / name).stat().st_size > 10_000


def test_identify_reads_a_run_and_designs(tmp_path):
    out = tmp_path / "step"
    result = invoke(
        "run",
        "paper-6.1",
        "--out",
        str(out),
        "--no-plot",
        "--set",
        "controller={type='pi', k_p=0.0, k_i=0.0}",
        "--set",
        "environment.changes=[]",
        "--set",
        "sensor.noise_std=0.1",
        "--set",
        "duration=3",
    )
    # an open-loop step (no control): stable, and short of the setpoint by design
    assert result.exit_code == 1 and "NOT REACHED" in result.output, result.output
    result = invoke("identify", str(out / "timeseries.csv"), "--k-m", "50", "--json")
    assert result.exit_code == 0, result.output
    report = json.loads(result.output)
    assert report["fit"]["a"] == pytest.approx(10.0, rel=0.02)
    assert report["fit"]["forward_gain"] == pytest.approx(99.0, rel=0.02)
    design = report["adaptive_pi"]
    assert design["k_i"] < 10.0 * (design["k_p0"] + 1 / design["k_e_range"][1])
    assert report["predicted_k_e_max_continuous"] is None or (
        report["predicted_k_e_max_continuous"] > design["k_e_range"][1]
    )
    assert report["compliance"]["beta"] == pytest.approx(0.0099, abs=3e-4)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["analyze", "paper-6.1", "--period", "-1"], "--period: -1.0 s; at least 1e-09 s"),
        (["analyze", "paper-6.1", "--period", "abc"], "'abc' is not a valid float"),
        (
            [
                "analyze",
                "paper-6.1",
                "--set",
                "controller={type='adaptive-pid-velocity', w_p=0.5, w_v=1.0, alpha1=1.0, "
                "alpha2=0.1, beta1=0.1, beta2=0.0, lambda1=0.0, lambda2=0.0}",
            ],
            "no constant-gain analysis",
        ),
        (["identify", "/no/such.csv"], "No such file"),
    ],
)
def test_analysis_user_errors_exit_2_with_one_line(args, message):
    proc = subprocess.run(
        [sys.executable, "-m", "compliant.cli", *args], capture_output=True, text=True, check=False
    )
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], proc.stderr


def test_reproduce_writes_every_figure_and_the_claims(tmp_path):
    result = invoke("reproduce", "--out", str(tmp_path))
    assert result.exit_code == 0, result.output
    for name in ("fig16a", "fig16b", "fig17a", "fig17b"):
        for suffix in ("", "-arm"):
            assert (tmp_path / f"{name}{suffix}.png").stat().st_size > 10_000
    for name in (
        "adaptive-pid.png",
        "arm-tracking.png",
        "paper-6.1-arm-torques.png",
        "paper-6.2-arm-torques.png",
    ):
        assert (tmp_path / name).stat().st_size > 10_000
    report = json.loads((tmp_path / "claims.json").read_text())
    assert len(report["claims"]) == 24
    assert {c["section"] for c in report["claims"]} == {"6.1", "6.2", "6.1 arm", "6.2 arm"}
    failing = {
        "F reaches the 10 lb setpoint by about 1 s",
        "F tracks F_m after 5 tau_m = 1 s",
        "alpha barely moves",
    }  # docs/reproduction.md says why, on both plants
    for c in report["claims"]:
        assert c["holds"] == (c["claim"] not in failing), c
    for plant in ("one-axis", "arm"):
        fit = report["identification"][plant]
        assert fit["a"] == pytest.approx(10.0, rel=0.05)
        assert fit["forward_gain"] == pytest.approx(100.0, rel=0.02)
    if report["picture"] == "arm.png rendered":
        assert (tmp_path / "arm.png").stat().st_size > 10_000
    else:
        assert report["picture"].startswith("arm.png not rendered:")
