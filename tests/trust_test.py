"""Results that can be trusted: a verdict on every run, no silent NaN, refusals in one line."""

import json
import math
import sys

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st

from compliant import NonFiniteError
from compliant.cli import cli
from compliant.control import ControlStage, Supervisor, SupervisorParams
from compliant.control.registry import COMPENSATORS
from compliant.scenarios import load, run, simulated_builtins

DT = 1e-3
ENTRIES = sorted(COMPENSATORS)


def invoke(*args):
    return CliRunner().invoke(cli, [str(a) for a in args])


# -- a verdict on every run -------------------------------------------------------------


@pytest.mark.parametrize("name", simulated_builtins())
def test_every_builtin_run_has_a_verdict_and_passes_it(name):
    scenario = load(name)
    if scenario.sweep is not None:
        key, values = scenario.sweep
        from compliant.scenarios import with_values

        scenario = with_values(scenario, {key: values[0]})
    summary = run(scenario).summary()
    v = summary["verdict"]
    assert summary["stable"] == v["stable"] and v["sane"]
    assert v["faulted"] == (name in ("fault-stiffness-jump", "fault-nonfinite"))
    assert v["ok"] == (not v["faulted"])  # stopped: not the task done as asked
    if not v["faulted"]:  # the setpoint reached (avoidance has none: its force may vanish)
        assert v["reached"] is (None if name.startswith("proximity-avoid") else True)
    assert v["stable"] == (
        name != "fault-stiffness-jump"
    )  # unstable: why the supervisor stopped it


@pytest.mark.parametrize(
    ("k_en", "problem"),
    [(1000.0, "UNSTABLE"), (1e20, "NONSENSICAL")],  # above k_e,max = 169 lb/in; absurd numbers
)
def test_an_unstable_or_nonsensical_run_exits_1_with_its_files_written(tmp_path, k_en, problem):
    result = invoke(
        "run",
        "paper-6.1",
        "--out",
        tmp_path,
        "--no-plot",
        "--set",
        f"environment.k_en={k_en}",
        "--set",
        "environment.changes=[]",
    )
    assert result.exit_code == 1, result.output
    assert f"verdict: {problem}" in result.output
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert not summary["verdict"]["ok"] and summary["stable"] is False
    assert (tmp_path / "timeseries.csv").is_file()


# -- no non-finite output leaves without a fault ---------------------------------------

HOSTILE = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([1e104, -1e104, 1e154, 1e308, -1e308, 10**400, -(10**400), 0.0]),
    st.floats(-100.0, 100.0),
)


def _args(entry, values):
    return dict(zip(("F_r", "F", "v", "x_r"), values, strict=True))


@settings(max_examples=1000, deadline=None)  # 40 s at 2000; each up to 30 hostile samples
@given(
    st.sampled_from(ENTRIES),
    st.lists(st.tuples(HOSTILE, HOSTILE, HOSTILE, HOSTILE), min_size=1, max_size=30),
)
def test_a_supervised_law_never_lets_a_non_finite_command_out(name, samples):
    """Hostile measurements (F, v), setpoints and surface positions: every command is
    finite, and a sample the law could not turn into a finite x_f is a fault."""
    entry = COMPENSATORS[name]
    sup = Supervisor(
        entry.build(dt=DT, **entry.example),
        SupervisorParams(x_f_max=1.0, rate_max=2.0, accel_max=200.0, F_stop=1e9),
    )
    stage = ControlStage(sup)
    for F_r, F, v, x_e in samples:
        faults = len(sup.faults)
        x_c = stage.step(F, F_r=F_r, x_r=-21.9, v=v, x_e=x_e, x=-21.95)
        assert math.isfinite(x_c) and math.isfinite(stage.x_f)
        if len(sup.faults) == faults and not sup.faulted:  # stepped: the law's state is sound
            assert all(math.isfinite(float(x)) for x in sup.inner.signals.values())


def test_a_non_finite_reference_is_refused_by_the_stage():
    entry = COMPENSATORS["adaptive-pi"]
    stage = ControlStage(entry.build(dt=DT, **entry.example), SupervisorParams(x_f_max=1.0))
    with pytest.raises(NonFiniteError, match="reference x_r"):
        stage.step(5.0, F_r=10.0, x_r=math.inf)


def test_the_reported_cases_now_fault_and_hold():
    from compliant.control import PID, MRACompliance, MRACParams, PIDParams

    limits = SupervisorParams(x_f_max=1, rate_max=2, accel_max=200, F_stop=40)
    sup = Supervisor(PID(PIDParams(dt=0.001, k_p=0.004, k_i=0.1)), limits)
    out = [sup.step(10.0, 5.0), sup.step(1e308, 5.0), sup.step(10.0, 5.0)]
    assert all(math.isfinite(x) for x in out) and out[1] == out[0] == out[2]
    assert sup.faulted and sup.faults[0].kind == "non-finite"
    pid = COMPENSATORS["adaptive-pid"]
    sup = Supervisor(pid.build(dt=DT, **pid.example), limits)
    sup.step(10.0, 5.0), sup.step(1e154, 5.0)
    assert sup.faulted and math.isfinite(sup.step(10.0, 5.0))
    mrac = MRACompliance(MRACParams(dt=DT, **COMPENSATORS["mrac"].example))
    sup = Supervisor(mrac, limits)
    sup.step(5.0, 0.2), sup.step(5.0, 1e308)
    assert sup.faulted and math.isfinite(sup.step(5.0, 0.2))


@pytest.mark.parametrize("name", ENTRIES)
@pytest.mark.parametrize("value", [1e308, 1e101, 5e-324, 1e-200])
def test_extreme_parameters_are_refused_or_give_finite_commands(name, value):
    """Beyond the stated magnitudes (|p| < 1e100; p >= 1e-100 where it must be > 0) a
    parameter is refused; an accepted set gives finite commands on ordinary inputs."""
    entry = COMPENSATORS[name]
    for key in entry.example:
        params = {**entry.example, key: value}
        try:
            law = entry.build(dt=DT, **params)
        except (ValueError, TypeError) as exc:
            assert key in str(exc) or "non-finite" in str(exc)
            continue
        assert value < 1e100 and key not in ("dt",)
        for i in range(200):
            args = {"F_r": 10.0, "F": 5.0 + 0.05 * i, "v": 0.1, "x_r": 0.2, "x": 1e-3 * i}
            assert math.isfinite(law.step(*(args[n] for n in law.inputs)))


# -- hostile and careless input: exit 2, one line naming what is wrong ------------------

NESTED = "a = " + "[" * 5000 + "]" * 5000
CAMPAIGN = """
name = "c"
duration = 1.0
{extra}
[axes."environment.k_en"]
values = [100.0]
[[controllers]]
name = "pi"
scenario = "paper-6.1"
"""


def _file(tmp_path, name, text, encoding="utf-8"):
    path = tmp_path / name
    path.write_bytes(text.encode(encoding))
    return str(path)


HOSTILE_CLI = [
    # (id, args builder, message)
    (
        "nested TOML",
        lambda p: ["run", _file(p, "n.toml", NESTED), "--out", p / "o"],
        "nested too deeply",
    ),
    (
        "400-digit number",
        lambda p: ["run", "paper-6.1", "--out", p / "o", "--set", "controller.k_i=" + "9" * 400],
        "controller.k_i",
    ),
    (
        "5000-digit --set",
        lambda p: ["run", "paper-6.1", "--out", p / "o", "--set", "controller.k_i=" + "9" * 5000],
        "controller.k_i",
    ),
    (
        "not UTF-8",
        lambda p: ["run", _file(p, "latin.toml", 'name = "é"', "latin-1"), "--out", p / "o"],
        "latin.toml: not UTF-8",
    ),
    (
        "design = 5",
        lambda p: [
            "campaign",
            _file(p, "c.toml", CAMPAIGN.format(extra="design = 5")),
            "--out",
            p / "o",
        ],
        "design: expected a table",
    ),
    (
        "design.seed",
        lambda p: [
            "campaign",
            _file(p, "c.toml", CAMPAIGN.format(extra='[design]\nseed = "x"')),
            "--out",
            p / "o",
        ],
        "design.seed",
    ),
    (
        "controllers = 5",
        lambda p: [
            "campaign",
            _file(
                p, "c.toml", "name='c'\ncontrollers = 5\n[axes.\"environment.k_en\"]\nvalues=[1.0]"
            ),
            "--out",
            p / "o",
        ],
        "controllers: expected",
    ),
    (
        "chunk_size = true",
        lambda p: [
            "campaign",
            _file(p, "c.toml", CAMPAIGN.format(extra="chunk_size = true")),
            "--out",
            p / "o",
        ],
        "chunk_size",
    ),
    (
        "campaign duration = true",
        lambda p: [
            "campaign",
            _file(
                p, "c.toml", CAMPAIGN.replace("duration = 1.0", "duration = true").format(extra="")
            ),
            "--out",
            p / "o",
        ],
        "duration",
    ),
    (
        "gain bound on __class__",
        lambda p: [
            "run",
            "fault-stiffness-jump",
            "--out",
            p / "o",
            "--set",
            "supervisor.gain_bounds=[['__class__', 0, 1]]",
        ],
        "not an adapted gain",
    ),
    (
        "gain bound on the counter",
        lambda p: [
            "run",
            "fault-stiffness-jump",
            "--out",
            p / "o",
            "--set",
            "supervisor.gain_bounds=[['steps', 0, 1]]",
        ],
        "not an adapted gain",
    ),
    (
        "supervisor = 5",
        lambda p: ["run", "paper-6.1", "--out", p / "o", "--set", "supervisor=5"],
        "supervisor: expected a table",
    ),
    (
        "supervisor = false",
        lambda p: ["run", "paper-6.1", "--out", p / "o", "--set", "supervisor=false"],
        "supervisor: expected a table",
    ),
    (
        "supervisor = on",
        lambda p: ["run", "paper-6.1", "--out", p / "o", "--set", 'supervisor="on"'],
        "supervisor: expected a table",
    ),
    (
        "supervisor = []",
        lambda p: ["run", "paper-6.1", "--out", p / "o", "--set", "supervisor=[]"],
        "supervisor: expected a table",
    ),
    (
        "scenario duration = true",
        lambda p: ["run", "paper-6.1", "--out", p / "o", "--set", "duration=true"],
        "duration: expected a number",
    ),
    ("--out empty", lambda p: ["run", "paper-6.1", "--out", ""], "'--out': give a folder"),
    (
        "--scheduler empty",
        lambda p: [
            "campaign",
            _file(p, "c.toml", CAMPAIGN.format(extra="")),
            "--out",
            p / "o",
            "--scheduler",
            "",
        ],
        "--scheduler: give",
    ),
    (
        "--scheduler inproc",
        lambda p: [
            "campaign",
            _file(p, "c.toml", CAMPAIGN.format(extra="")),
            "--out",
            p / "o",
            "--scheduler",
            "inproc://nope",
        ],
        "no Dask scheduler there",
    ),
    (
        "dt = 1e-7",
        lambda p: ["run", "paper-6.1", "--out", p / "o", "--set", "dt=1e-9"],
        "GiB of memory",
    ),
    (
        "duration = 1e9",
        lambda p: ["run", "paper-6.1", "--out", p / "o", "--set", "duration=1e9"],
        "GiB of memory",
    ),
    (
        "dt = 1e-12",
        lambda p: ["run", "paper-6.1", "--out", p / "o", "--set", "dt=1e-12"],
        "GiB of memory",
    ),
    (
        "analyze --delay 1000000",
        lambda p: ["analyze", "paper-6.1", "--delay", "1000000"],
        "delay: at most",
    ),
    (
        "analyze k_en = 1e300",
        lambda p: ["analyze", "paper-6.1", "--set", "environment.k_en=1e300"],
        "environment",
    ),
    ("analyze proximity", lambda p: ["analyze", "proximity-avoid"], "no contact surface"),
    (
        "analyze --plot FILE",
        lambda p: ["analyze", "paper-6.1", "--plot", _file(p, "f.txt", "x")],
        "--plot",
    ),
    (
        "jump_ratio alone",
        lambda p: ["run", "paper-6.1", "--out", p / "o", "--set", "environment.jump_ratio=10.0"],
        "jump_time",
    ),
    (
        "target on MRAC",
        lambda p: ["run", "paper-6.2", "--out", p / "o", "--set", "target={tau_m=0.2, k_m=50.0}"],
        "own target model",
    ),
    (
        "unquoted sweep key",
        lambda p: [
            "run",
            "paper-6.1",
            "--out",
            p / "o",
            "--set",
            "sweep={environment={k_en=[1.0, 2.0]}}",
        ],
        "dotted key in quotes",
    ),
    (
        "missing controller fields",
        lambda p: [
            "run",
            "paper-6.1",
            "--out",
            p / "o",
            "--set",
            "controller={type='adaptive-pid'}",
        ],
        "controller: missing alpha1",
    ),
    (
        "SI arm",
        lambda p: ["run", "paper-6.1-arm", "--out", p / "o", "--set", "units='m, s, N'"],
        "arm scenarios run in inch",
    ),
    (
        "unknown units",
        lambda p: ["run", "paper-6.1", "--out", p / "o", "--set", "units='furlong'"],
        "units",
    ),
    ("closed-loop identify", lambda p: ["identify", _closed_loop_csv(p)], "closed-loop run"),
    # issue 28, each a traceback, a hang or a silent acceptance before
    (
        "duration 1e300, dt 1e-10",
        lambda p: [
            "run",
            "paper-6.1",
            "--out",
            p / "o",
            "--set",
            "duration=1e300",
            "--set",
            "dt=1e-10",
        ],
        "samples: more than a run can hold",
    ),
    (
        "campaign duration 1e308",
        lambda p: [
            "campaign",
            _file(
                p, "c.toml", CAMPAIGN.replace("duration = 1.0", "duration = 1e308").format(extra="")
            ),
            "--out",
            p / "o",
        ],
        "samples: more than a run can hold",
    ),
    (
        "campaign axis named run",
        lambda p: [
            "campaign",
            _file(p, "c.toml", CAMPAIGN.replace('"environment.k_en"', "run").format(extra="")),
            "--out",
            p / "o",
        ],
        "axes.run: run and controller name the results' own columns",
    ),
    (
        "campaign axis named controller",
        lambda p: [
            "campaign",
            _file(
                p, "c.toml", CAMPAIGN.replace('"environment.k_en"', "controller").format(extra="")
            ),
            "--out",
            p / "o",
        ],
        "axes.controller: run and controller",
    ),
    (
        "campaign of 1e12 random draws",
        lambda p: [
            "campaign",
            _file(
                p,
                "c.toml",
                CAMPAIGN.format(extra="[design]\nkind = 'random'\nsamples = 1000000000000"),
            ),
            "--out",
            p / "o",
        ],
        "design.samples: 1,000,000,000,000 draws: more than a campaign holds",
    ),
    (
        "campaign grid of 1e15 points",
        lambda p: [
            "campaign",
            _file(
                p,
                "c.toml",
                CAMPAIGN.replace("values = [100.0]", "log = [1.0, 1e5, 1000000000000000]").format(
                    extra=""
                ),
            ),
            "--out",
            p / "o",
        ],
        "1,000,000,000,000,000 values: more than a campaign holds",
    ),
    (
        "drops without a supervisor",
        lambda p: ["run", "paper-6.1", "--out", p / "o", "--set", "faults={drop_rate=0.01}"],
        "dropped samples need a [supervisor]",
    ),
    (
        "a NaN sample before the run",
        lambda p: ["run", "fault-nonfinite", "--out", p / "o", "--set", "faults.nonfinite=[-1.0]"],
        "faults.nonfinite: t = -1.0 s is outside the run",
    ),
    (
        "a NaN sample after the run",
        lambda p: ["run", "fault-nonfinite", "--out", p / "o", "--set", "faults.nonfinite=[99.0]"],
        "outside the run",
    ),
    (
        "a delay of 1e8 samples",
        lambda p: ["run", "fault-dropout", "--out", p / "o", "--set", "faults.delay=100000000"],
        "faults.delay: 100000000 samples, longer than the run",
    ),
    (
        "a jitter of 1e6 samples",
        lambda p: ["run", "fault-dropout", "--out", p / "o", "--set", "faults.jitter=1000000"],
        "faults.jitter",
    ),
    (
        "analyze --delay 1000",
        lambda p: ["analyze", "paper-6.1", "--delay", "1000"],
        "delay: at most 100",
    ),
    (
        "analyze --period 1e-300",
        lambda p: ["analyze", "paper-6.1", "--period", "1e-300"],
        "--period",
    ),
    ("analyze --period 1e-15", lambda p: ["analyze", "paper-6.1", "--period", "1e-15"], "--period"),
]


def _closed_loop_csv(path):
    scenario = load("paper-6.1", ["duration=1.0"])
    run(scenario).to_csv(path / "closed.csv")
    return str(path / "closed.csv")


@pytest.mark.parametrize(
    ("args", "message"), [(a, m) for _, a, m in HOSTILE_CLI], ids=[i for i, _, _ in HOSTILE_CLI]
)
def test_bad_input_exits_2_with_one_line_naming_it(tmp_path, capsys, args, message):
    """The console entry point in process (``compliant ...``), its stderr captured."""
    from compliant.cli import main

    argv = [str(a) for a in args(tmp_path)]
    capsys.readouterr()
    with pytest.raises(SystemExit) as exit_:
        main(argv)
    stderr = capsys.readouterr().err
    lines = stderr.strip().splitlines()
    assert exit_.value.code == 2, stderr[-2000:]
    assert len(lines) == 1 and message in lines[0], stderr[-2000:]
    assert not (tmp_path / "o").exists()  # nothing half-made


def test_view_without_its_extra_is_refused_before_the_run(tmp_path, capsys, monkeypatch):
    """Without rerun-sdk, --view is refused in one line before anything is simulated or
    written (it simulated and wrote the whole run first)."""
    from compliant.cli import main

    monkeypatch.setitem(sys.modules, "rerun", None)  # import rerun: ImportError
    with pytest.raises(SystemExit) as exit_:
        main(["run", "paper-6.1-arm", "--out", str(tmp_path / "o"), "--view"])
    lines = capsys.readouterr().err.strip().splitlines()
    assert exit_.value.code == 2 and len(lines) == 1 and "compliant[view]" in lines[0]
    assert not (tmp_path / "o").exists()


def test_a_server_that_is_not_a_scheduler_fails_within_seconds(monkeypatch):
    """An HTTP server where a Dask scheduler should be: one line, within the connect limit."""
    import http.server
    import threading
    import time

    from compliant.campaign import runner

    monkeypatch.setattr(runner, "CONNECT_SECONDS", 2.0)

    class Quiet(http.server.BaseHTTPRequestHandler):
        def log_message(self, *args):  # the 400 it answers Dask with is expected
            pass

    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Quiet)
    server.daemon_threads = True
    threading.Thread(target=server.serve_forever, daemon=True).start()
    start = time.monotonic()
    with pytest.raises(ValueError, match="no Dask scheduler there"):
        runner._connect(f"tcp://127.0.0.1:{server.server_address[1]}")
    assert time.monotonic() - start < 2.0 + 3.0
    server.shutdown()


def test_files_are_written_with_the_umask_not_0600(tmp_path):
    import os
    import stat

    result = invoke("run", "paper-6.1", "--out", tmp_path, "--no-plot", "--set", "duration=2.0")
    assert result.exit_code == 0, result.output
    mode = stat.S_IMODE(os.stat(tmp_path / "summary.json").st_mode)
    mask = os.umask(0)
    os.umask(mask)
    assert mode == 0o666 & ~mask


def test_library_errors_are_value_or_type_errors():
    from compliant.control import ImpedanceParams, StabilityBeta, StabilityBetaParams

    for dt in (1e-308, 1e308):
        with pytest.raises(ValueError, match=r"ImpedanceParams\.dt"):
            ImpedanceParams(dt=dt, m=0.01, d=0.5, k=20.0)
    beta = StabilityBeta(
        StabilityBetaParams(**{"dt": DT, **COMPENSATORS["stability-beta"].example})
    )
    with pytest.raises(ValueError):
        beta.step(-1e110)
    pi = COMPENSATORS["pi"].build(dt=DT, **COMPENSATORS["pi"].example)
    with pytest.raises(ValueError, match="not finite"):
        pi.step(10**400, 1.0)


def test_a_float32_force_is_a_measurement_and_a_wrapping_counter_is_not_stale():
    entry = COMPENSATORS["adaptive-pi"]
    sup = Supervisor(entry.build(dt=DT, **entry.example), SupervisorParams(x_f_max=1.0))
    for counter in (65534, 65535, 0, 1):  # a 16-bit counter wraps
        sup.step(10.0, np.float32(5.0), counter=counter)
    assert not sup.faulted and sup.supervision.dropped == 0
    sup.step(10.0, 5.0, counter=1)  # the same counter again: stale, bridged
    assert sup.supervision.dropped == 1


def test_show_prints_a_builtin_that_runs_back_unchanged(tmp_path, capsys):
    from compliant.cli import main
    from compliant.scenarios.source import builtin_text

    for name, package in (
        ("paper-6.1", "compliant.scenarios"),
        ("paper-uniformity", "compliant.campaign"),
    ):
        capsys.readouterr()
        main(["show", name])
        text = capsys.readouterr().out
        assert text == builtin_text(name, package)
    path = tmp_path / "mine.toml"
    path.write_text(builtin_text("paper-6.1"))
    assert load(str(path)).data == load("paper-6.1").data


def test_list_shows_the_campaigns_too():
    result = invoke("list")
    assert result.exit_code == 0 and "paper-uniformity" in result.output


def test_a_figures_title_says_the_scenario_as_run():
    from compliant.report.labels import describe

    text = describe(load("paper-6.1", ["environment.k_en=50.0"]))
    assert "k_en = 50 lb/in" in text and "25 from 2.5 s" in text and "100" not in text


def test_a_folder_holds_one_run_never_two_mixed(tmp_path):
    """paper-6.1 with its figure and mcap, then paper-6.2 without either into the same
    folder: the folder holds paper-6.2's run alone (paper-6.1's figure and run.mcap
    stayed beside it before)."""
    out = tmp_path / "m"
    assert CliRunner().invoke(cli, ["run", "paper-6.1", "--out", str(out), "--mcap"]).exit_code == 0
    assert {"figure.png", "run.mcap"} <= {p.name for p in out.iterdir()}
    result = CliRunner().invoke(cli, ["run", "paper-6.2", "--out", str(out), "--no-plot"])
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in out.iterdir()) == ["summary.json", "timeseries.csv"]
    assert json.loads((out / "summary.json").read_text())["scenario"] == "paper-6.2"


def test_a_campaign_and_a_run_never_share_a_folder(tmp_path):
    """A campaign over a run's folder, and a run over a campaign's, are refused in one line
    before anything is computed; nothing of the other is touched (a campaign replaced the
    run's summary.json before)."""
    run_dir, campaign_dir = tmp_path / "r", tmp_path / "c"
    CliRunner().invoke(cli, ["run", "paper-6.1", "--out", str(run_dir), "--no-plot"])
    before = (run_dir / "summary.json").read_bytes()
    spec = _file(tmp_path, "c.toml", CAMPAIGN.format(extra=""))
    result = CliRunner().invoke(cli, ["campaign", str(spec), "--out", str(run_dir)])
    assert result.exit_code == 2 and "holds a run's outputs" in result.output
    assert (run_dir / "summary.json").read_bytes() == before
    assert not (run_dir / "chunks").exists()
    CliRunner().invoke(cli, ["campaign", str(spec), "--out", str(campaign_dir)])
    listing = sorted(p.name for p in campaign_dir.iterdir())
    result = CliRunner().invoke(cli, ["run", "paper-6.1", "--out", str(campaign_dir)])
    assert result.exit_code == 2 and "holds a campaign's outputs" in result.output
    assert sorted(p.name for p in campaign_dir.iterdir()) == listing


def test_sweep_values_that_print_alike_get_a_file_each(tmp_path):
    out = tmp_path / "s"
    sweep = 'sweep={"controller.k_i"=[0.1, 0.1000001]}'
    args = [
        "run",
        "paper-6.1",
        "--out",
        str(out),
        "--mcap",
        "--set",
        sweep,
        "--set",
        "duration=1.0",
    ]
    assert CliRunner().invoke(cli, args).exit_code in (0, 1)
    names = {p.name for p in out.iterdir()}
    assert {"figure-k_i=0.1.png", "figure-k_i=0.1000001.png"} <= names
    assert {"run-k_i=0.1.mcap", "run-k_i=0.1000001.mcap"} <= names


def test_string_axes_draw_their_figures(tmp_path):
    """A sweep over a string field, and a campaign whose axis is a string field, write
    their figures (one tick a name) and exit as their verdicts say, not 2 ("Unknown format
    code 'g'", "Data cannot be log-scaled")."""
    sweep = "sweep={\"controller.alpha_form\"=['by-parts', 'integral']}"
    out = tmp_path / "s"
    result = CliRunner().invoke(cli, ["run", "paper-6.2", "--out", str(out), "--set", sweep])
    assert result.exit_code == 0, result.output
    assert {"figure-alpha_form=by-parts.png", "figure-alpha_form=integral.png"} <= {
        p.name for p in out.iterdir()
    }
    text = CAMPAIGN.replace('"environment.k_en"', '"controller.alpha_form"')
    text = text.replace("values = [100.0]", 'values = ["by-parts", "integral"]')
    text = text.replace("paper-6.1", "paper-6.2").replace('name = "pi"', 'name = "mrac"')
    spec = _file(tmp_path, "s.toml", text.format(extra=""))
    result = CliRunner().invoke(cli, ["campaign", str(spec), "--out", str(tmp_path / "c")])
    assert result.exit_code == 0, result.output
    from compliant.report import anatomy

    drawn = anatomy.read(tmp_path / "c" / "stability.png")
    assert drawn["axes"][0]["xscale"] == "linear" and drawn["axes"][0]["markers"]


def test_more_workers_than_cores_are_capped_and_said(tmp_path):
    """--workers 64 on this machine: one worker a core, said in one line (64 processes
    pinned onto 2 cores ran a 15 s campaign past 120 s)."""
    import os

    spec = _file(tmp_path, "c.toml", CAMPAIGN.format(extra=""))
    args = ["campaign", str(spec), "--out", str(tmp_path / "o"), "--workers", "64"]
    result = CliRunner().invoke(cli, args)
    assert result.exit_code == 0, result.output
    cores = os.cpu_count() or 1
    assert f"--workers 64: this machine has {cores} cores; using {cores}" in result.output


def test_compare_draws_each_case_of_a_sweep_in_newtons(tmp_path):
    """A sweep folder: one curve a case, in N from its lbf (it joined the cases into one
    line and drew lbf as N before)."""
    from compliant.report import anatomy

    out = tmp_path / "s"
    sweep = 'sweep={"controller.k_i"=[0.05, 0.1]}'
    CliRunner().invoke(cli, ["run", "paper-6.1", "--out", str(out), "--no-plot", "--set", sweep])
    result = CliRunner().invoke(cli, ["compare", str(out), "--out", str(tmp_path / "c.png")])
    assert result.exit_code == 0, result.output
    lines = anatomy.read(tmp_path / "c.png")["axes"][0]["lines"]
    forces = [line for line in lines if line["label"].endswith(": F")]
    assert [line["label"] for line in forces] == ["s, k_i = 0.05: F", "s, k_i = 0.1: F"]
    assert all(line["points"] == 5001 for line in forces)
    target = next(line for line in lines if line["label"].endswith(": target"))
    assert target["y"][1] == pytest.approx(10.0 * 4.4482216, rel=1e-6)  # 10 lbf in N


def test_a_campaign_not_on_a_terminal_says_how_far_it_is(tmp_path, monkeypatch):
    """Not on a terminal (a log, CI), a campaign writes a line of progress every few
    seconds (nothing was shown before; here every chunk, the interval set to 0)."""
    import compliant.report.progress

    monkeypatch.setattr(compliant.report.progress, "SECONDS", 0.0)
    text = CAMPAIGN.replace("values = [100.0]", "values = [100.0, 50.0]")
    spec = _file(tmp_path, "c.toml", text.format(extra="chunk_size = 1"))
    result = CliRunner().invoke(cli, ["campaign", str(spec), "--out", str(tmp_path / "o")])
    assert result.exit_code == 0, result.output
    assert "c: 1 of 2 chunks" in result.output and "c: 2 of 2 chunks" in result.output


def test_a_long_run_not_on_a_terminal_says_how_far_it_is(tmp_path, monkeypatch):
    """A run (each case of a sweep in turn) says how many seconds it has simulated, every
    few seconds (here at every report: every 4096 samples, 4.096 s at dt = 1 ms)."""
    import compliant.report.progress

    monkeypatch.setattr(compliant.report.progress, "SECONDS", 0.0)
    sweep = 'sweep={"controller.k_i"=[0.1, 0.15]}'
    args = ["run", "paper-6.1", "--out", str(tmp_path / "o"), "--no-plot", "--set", sweep]
    result = CliRunner().invoke(cli, args)
    assert result.exit_code == 0, result.output
    said = [line for line in result.output.splitlines() if "s simulated" in line]
    assert said == [f"paper-6.1: {t} of 10.0 s simulated" for t in ("0.0", "4.1", "5.0", "9.1")]
    sweep = 'sweep={"duration"=[1.0, 2.0]}'  # cases of their own lengths
    args = ["run", "paper-6.1", "--out", str(tmp_path / "d"), "--no-plot", "--set", sweep]
    result = CliRunner().invoke(cli, args)
    said = [line for line in result.output.splitlines() if "s simulated" in line]
    assert said == [f"paper-6.1: {t} of 3.0 s simulated" for t in ("0.0", "1.0")]


def test_a_value_bad_only_in_a_later_chunk_is_refused_before_any_runs(tmp_path):
    text = CAMPAIGN.replace("values = [100.0]", "values = [100.0, 50.0, -1.0]")
    spec = _file(tmp_path, "c.toml", text.format(extra="chunk_size = 1"))
    result = CliRunner().invoke(cli, ["campaign", str(spec), "--out", str(tmp_path / "o")])
    assert result.exit_code == 2 and "k_en" in result.output, result.output
    assert not list((tmp_path / "o").glob("chunks/*.parquet"))  # no chunk ran


def test_a_chunk_computed_under_other_xla_flags_is_not_reused(monkeypatch):
    from compliant.campaign import chunks_of, load_campaign
    from compliant.campaign.runner import chunk_identity

    spec = load_campaign("paper-uniformity")
    runs = next(iter(chunks_of(spec).values()))
    base = spec.base(runs["controller"].iloc[0])
    monkeypatch.delenv("XLA_FLAGS", raising=False)
    default = chunk_identity(base, runs)
    monkeypatch.setenv("XLA_FLAGS", "--xla_cpu_max_isa=AVX")
    assert chunk_identity(base, runs) != default


def test_a_campaign_controller_whose_scenario_sweeps_is_refused(tmp_path):
    """A sweep in a controller's scenario (or its set) was dropped silently."""
    sweep = 'set = ["sweep={{\\"controller.k_i\\"=[0.1, 0.2]}}"]'
    text = CAMPAIGN.replace('scenario = "paper-6.1"', f'scenario = "paper-6.1"\n{sweep}')
    spec = _file(tmp_path, "c.toml", text.format(extra=""))
    result = CliRunner().invoke(cli, ["campaign", str(spec), "--out", str(tmp_path / "o")])
    assert result.exit_code == 2 and "make the sweep an axis" in result.output, result.output


def test_a_figure_that_fails_to_draw_is_said_and_the_run_is_kept(tmp_path, monkeypatch):
    """A figure's failure (the program's, never the input's) is a one-line warning and
    exit 1, the run's other files written, not exit 2 as a bad input."""
    import compliant.report.figures

    def broken(*args, **kwargs):
        raise ValueError("Data cannot be log-scaled because all values are <= 0")

    monkeypatch.setattr(compliant.report.figures, "plot_run", broken)
    out = tmp_path / "r"
    result = CliRunner().invoke(cli, ["run", "paper-6.1", "--out", str(out)])
    assert result.exit_code == 1, result.output
    assert "warning: figure.png not drawn (ValueError: Data cannot be log-scaled" in result.output
    assert {"timeseries.csv", "summary.json"} <= {p.name for p in out.iterdir()}
    assert not (out / "figure.png").exists()


def test_a_stable_run_that_never_reaches_its_setpoint_exits_1_and_says_so(tmp_path):
    """The adaptive PI of paper-6.1 with half its integral gain is stable and short of its
    setpoint when the run ends; the verdict said stable and the run exited 0 (issue 26:
    its example, the uniform law on 1 lb/in without noise, now reaches)."""
    args = ["run", "paper-6.1", "--out", str(tmp_path / "u"), "--no-plot"]
    result = CliRunner().invoke(cli, [*args, "--set", "controller.k_i=0.05"])
    assert result.exit_code == 1, result.output
    assert "verdict: stable, but NOT REACHED" in result.output
    v = json.loads((tmp_path / "u" / "summary.json").read_text())["verdict"]
    assert v["stable"] is True and v["reached"] is False and not v["ok"]
    result = CliRunner().invoke(
        cli, ["run", "paper-6.1", "--out", str(tmp_path / "p"), "--no-plot"]
    )
    assert result.exit_code == 0 and "verdict: stable, reached" in result.output


def test_a_robot_run_that_ends_at_its_first_sample_is_summarised():
    """A controller that refuses the first command (its script stopped by its watchdog,
    say) ends the run at its first sample: the run is kept, its summary made (it raised
    "zero-size array to reduction operation maximum" in one line, and wrote nothing)."""
    from compliant.robot.arm_robot import ArmRobot
    from compliant.robot.loop import RobotError, run_robot
    from compliant.scenarios import build_compensator

    class Refusing(ArmRobot):
        def command(self, pose):
            raise RobotError("servoL was refused (the control script is not running)")

    scenario = load("ur-press")
    stage = ControlStage(build_compensator(scenario), scenario.supervisor)
    result = run_robot(scenario, Refusing(scenario), stage)
    assert len(result.columns["t"]) == 1 and result.meta["ending"] == "fault"
    assert [f["kind"] for f in result.meta["faults"]] == ["connection"]
    summary = result.summary()
    assert summary["samples"] == 1 and summary["peak_x_f_rate"] == 0.0
    json.dumps(summary)  # written as summary.json
