"""Results that can be trusted: a verdict on every run, no silent NaN, refusals in one line."""

import json
import math

import pytest
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st

from compliant import NonFiniteError
from compliant.cli import cli
from compliant.control import ControlStage, Supervisor, SupervisorParams
from compliant.control.registry import COMPENSATORS
from compliant.scenarios import builtin_names, load, run

DT = 1e-3
ENTRIES = sorted(COMPENSATORS)


def invoke(*args):
    return CliRunner().invoke(cli, [str(a) for a in args])


# -- a verdict on every run -------------------------------------------------------------


@pytest.mark.parametrize("name", builtin_names())
def test_every_builtin_run_has_a_verdict_and_passes_it(name):
    summary = (
        run(load(name) if load(name).sweep is None else load(name, ["sweep={}"])) if False else None
    )
    scenario = load(name)
    if scenario.sweep is not None:
        key, values = scenario.sweep
        from compliant.scenarios import with_values

        scenario = with_values(scenario, {key: values[0]})
    summary = run(scenario).summary()
    v = summary["verdict"]
    assert summary["stable"] == v["stable"] and v["ok"] and v["sane"]
    assert v["faulted"] == (name in ("fault-stiffness-jump", "fault-nonfinite"))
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


@settings(max_examples=2000, deadline=None)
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
        x_c = stage.step(F, F_r=F_r, x_r=-21.9, v=v, x_e=x_e)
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
            args = {"F_r": 10.0, "F": 5.0 + 0.05 * i, "v": 0.1, "x_r": 0.2}
            assert math.isfinite(law.step(*(args[n] for n in law.inputs)))
