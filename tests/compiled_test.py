"""The compiled engine against the scalar loop, and its streaming metrics against metrics()."""

import itertools
import math
import os
import subprocess
import sys

import numpy as np
import pytest

from compliant.campaign.runner import compiled, loops_of, stacked
from compliant.control.registry import COMPENSATORS
from compliant.control.supervisor import KINDS
from compliant.scenarios import builtin_names, load, run, with_values
from compliant.sim.compiled import run_loops
from compliant.sim.metrics import Streaming, metrics

RECORDED = ("F", "x_f", "x_c")
#: The uniform law's estimator shrinks its covariance from k_max^2 to the data's (eight
#: orders or more): the last digits of XLA's and Python's arithmetic differ there.
#: fault-stiffness-jump ends on 10,000 lb/in: a position 1e-13 in apart (the same last
#: digits) is a force 1e-9 lb apart (its forces agree to 2.6e-9 lb, 1.5e-10 of them, and
#: the fault is raised at the same sample; unsupervised, 5.3e-9).
#: The uniform law's estimator carries the last-bit differences between numpy's vectorised
#: and Python's scalar arithmetic (present from the first samples) through its covariance:
#: up to 1.1e-8 lb (4e-9 of the signal) after 2 s on a slow case, late and filtered.
TOLERANCE = {"uniform": 1e-7, "fault-stiffness-jump": 1e-8}


def cases_of(name):
    scenario = load(name)
    if scenario.sweep is None:
        return [scenario]
    key, values = scenario.sweep
    return [with_values(scenario, {key: v}) for v in values]


def one_axis_compiled():
    return [name for name in builtin_names() if compiled(load(name))]


def assert_same_runs(scenarios, atol=1e-9):
    out = run_loops(loops_of(stacked(scenarios), len(scenarios)), record=RECORDED)
    for i, scenario in enumerate(scenarios):
        scalar = run(scenario)
        faults = scalar.meta.get("faults", [])
        assert out["faults"][i] == len(faults), scenario.name
        if faults:  # the same fault, at the same sample
            assert KINDS[out["fault_kind"][i] - 1] == faults[0]["kind"], scenario.name
            assert out["fault_sample"][i] == faults[0]["sample"], scenario.name
        for name in RECORDED:
            np.testing.assert_allclose(out[name][:, i], scalar[name], rtol=0, atol=atol)
        jump = scalar.meta["force_jump"]
        expected = metrics(scalar["t"], scalar["F"], scalar["F_target"], jump=jump)
        for name, value in expected.items():
            got = out[name][i]
            if isinstance(value, bool):
                assert bool(got) == value, f"{scenario.name}: {name}"
            else:
                assert got == pytest.approx(value, rel=atol, abs=atol, nan_ok=True), name
    return out


def test_the_built_in_scenarios_it_takes_are_those_it_should():
    expected = {"paper-6.1", "paper-6.2", "adaptive-pid", "uniform"}
    expected |= {"fault-stiffness-jump", "fault-contact-loss"}  # supervised
    expected |= {"fault-dropout", "fault-nonfinite"}  # supervised, with injected faults
    assert set(one_axis_compiled()) == expected


@pytest.mark.parametrize("name", sorted(set(one_axis_compiled()) - {"fault-dropout"}))
def test_built_in_scenarios_equal_the_scalar_loop(name):
    """(fault-dropout: to the bit, without fused multiply-add, in the test below; with it,
    0.13 lb apart: its bridged samples near the limits make the last digits grow.)"""
    assert_same_runs(cases_of(name), TOLERANCE.get(name, 1e-9))


def random_case(name, rng):
    """A scenario of compensator ``name`` with a perturbed example, a random surface with a
    force-continuous stiffness change, and, half the time, a noisy, filtered, late sensor."""
    entry = COMPENSATORS[name]
    admittance = entry.compensator.mode == "admittance"
    base = load("paper-6.1" if admittance else "paper-6.2")
    example = {
        k: v * rng.uniform(0.8, 1.2) if isinstance(v, float) else v
        for k, v in entry.example.items()
    }
    k_en = float(10 ** rng.uniform(0.5, 1.5))  # where every example is stable
    values = {
        "duration": 2.0,
        "controller": {"type": name, **example},
        "environment.k_en": k_en,
        "environment.c_e": float(rng.choice([0.0, 2.0])),
        "environment.jump_time": float(rng.uniform(0.5, 1.5)),
        "environment.jump_ratio": float(rng.uniform(0.5, 2.0)),
        "environment.keep_force": bool(rng.random() < 0.7),
    }
    if rng.random() < 0.5:
        values["sensor"] = {
            "noise_std": 0.05,
            "seed": int(rng.integers(100)),
            "omega_c": 300.0,
            "delay": int(rng.integers(0, 3)),
        }
    if not admittance and "F_m" not in entry.compensator.signal_names:
        values["target"] = {"tau_m": 0.2, "k_m": 50.0, "k_d": 0.05}
    return with_values(base, values)


@pytest.mark.parametrize("name", sorted(COMPENSATORS))
def test_every_compensator_equals_the_scalar_loop_on_random_loops(name):
    rng = np.random.default_rng(sum(map(ord, name)))
    assert_same_runs([random_case(name, rng) for _ in range(4)], TOLERANCE.get(name, 1e-9))


@pytest.mark.parametrize("name", ["paper-6.1", "paper-6.2"])
def test_a_surface_that_never_changes_equals_the_scalar_loop(name):
    """No change, jump or strip: the compiled loop keeps the first period's stiffness and
    regime maps (they are not recomputed); the runs are still the scalar loop's."""
    base = with_values(load(name), {"duration": 2.0, "environment.changes": []})
    cases = [with_values(base, {"environment.k_en": k}) for k in (5.0, 40.0, 140.0)]
    assert_same_runs(cases)


def traces(rng):
    """Force traces that exercise every branch of the metrics."""
    t = np.arange(2001) * 1e-3
    target = np.full_like(t, 10.0)
    settle = 10 * (1 - np.exp(-t / 0.2) * np.cos(9 * t))
    grow = 10 + 0.2 * np.exp(t) * np.sin(60 * t)
    lost = settle.copy()
    lost[1900] = 0.0
    nan = settle.copy()
    nan[700] = math.nan
    steady = 10 * (1 - np.exp(-t / 0.1)) + 0.5
    noisy = settle + rng.normal(0, 0.3, t.size)
    ramp = np.minimum(t, 1) * 10
    yield t, settle, target
    yield t, grow, target
    yield t, lost, target
    yield t, nan, target
    yield t, steady, target
    yield t, noisy, target
    yield t, settle * 0, np.zeros_like(t)
    yield t, ramp, 10 * (1 - np.cos(np.pi * np.minimum(t, 1))) / 2
    yield t, settle * 30, target
    # a target still rising over the last 10% (6 -> 10 lb), the force on its final value
    # throughout: not reached (a target not yet at its end is nothing to have reached)
    yield t, np.full_like(t, 10.0), np.clip(6 + 4 * (t - 1.8) / 0.2, 6, 10)


@pytest.mark.parametrize("blocks", ["samples", "random", "whole"])
def test_streaming_metrics_equal_metrics_on_whole_traces(blocks):
    """Folded in a sample at a time, in blocks of random sizes (the windows' edges fall
    inside blocks) or all at once, the metrics are those of metrics() on the traces."""
    rng = np.random.default_rng(0)
    cases = list(traces(rng))
    t = cases[0][0]
    F = np.stack([c[1] for c in cases], 1)
    target = np.stack([c[2] for c in cases], 1)
    streaming = Streaming(len(t), 1e-3, target[-1])
    sizes = {"samples": [1], "random": rng.integers(1, 90, len(t)), "whole": [len(t)]}[blocks]
    starts = np.cumsum(np.resize(sizes, len(t)))
    starts = [0, *starts[starts < len(t)].tolist(), len(t)]
    acc = streaming.start()
    for i, end in itertools.pairwise(starts):
        acc = streaming.fold(acc, i, F[i:end], target[i:end])
    got = streaming.finish(acc)
    for j in range(F.shape[1]):
        expected = metrics(t, F[:, j], target[:, j])
        for name, value in expected.items():
            same = pytest.approx(value, rel=1e-12, abs=1e-12, nan_ok=True)
            assert got[name][j] == same, (j, name)
    # noise of 0.3 lb is more than the 5% the criterion allows: judged unstable; the force
    # flat under a target still rising is the error's ramp at the end: unsettled too
    stable = [True, False, False, False, True, False, True, True, False, False]
    assert got["stable"].tolist() == stable
    assert not got["reached"][-1]


#: A loop whose command is rate-limited amplifies the last digits (XLA fuses a * b + c into
#: one rounding, Python rounds twice): forces of about 10 lb agree to 2e-9 lb (2e-10 of
#: them). Tighter limits can make the limited loop unstable, and then any two
#: arithmetics part; tests/supervisor_test.py holds the supervisor of arrays of loops to
#: the scalar one bit for bit on the same inputs.
SUPERVISED = 1e-8
#: The supervisors of the random supervised loops: each way to stop, with and without a
#: lead on the force stop, an acceleration limit or none, gain bounds that bite.
SUPERVISORS = {
    "adaptive-pi": {"stop": "retract", "F_stop_lead": 0.02, "gain_bounds": [["k_p", -1.0, 0.006]]},
    "pid": {"stop": "hold", "accel_max": math.inf},
    "mrac": {"stop": "retract", "accel_max": 50.0},
    "uniform": {"stop": "hold", "F_stop_lead": 0.02, "accel_max": math.inf},
}


@pytest.mark.parametrize("name", sorted(SUPERVISORS))
def test_supervised_random_loops_equal_the_scalar_loop(name):
    """Random loops under one supervisor (a chunk's runs share it): command limits that
    act, a force stop about the runs' median peak (some fault, at different samples,
    some not), hold or retract: each run's command, force, metrics and fault (kind and
    sample) those of the scalar loop."""
    rng = np.random.default_rng(sum(map(ord, name)) + 1)
    limits = {  # of the built-in supervisors' size: they act in the transients
        "x_f_max": float(rng.uniform(0.3, 1.0)),
        "rate_max": float(rng.uniform(1.0, 3.0)),
        "accel_max": float(rng.uniform(150.0, 500.0)),
        **SUPERVISORS[name],
    }
    cases = [with_values(random_case(name, rng), {"supervisor": limits}) for _ in range(6)]
    peaks = [float(np.max(np.abs(run(c)["F"]))) for c in cases]  # limited, never stopped
    cases = [with_values(c, {"supervisor.F_stop": float(np.median(peaks))}) for c in cases]
    faulted = [bool(run(c).meta["faults"]) for c in cases]
    assert any(faulted) and not all(faulted)
    assert_same_runs(cases, max(TOLERANCE.get(name, 0.0), SUPERVISED))


def test_streaming_metrics_take_one_target_for_all_runs():
    """A target the same for every run (one a sample) gives what a target per run does."""
    rng = np.random.default_rng(1)
    t, F, target = next(traces(rng))
    F = np.stack([F, 0.5 * F, F + 1.0], 1)
    streaming = Streaming(len(t), 1e-3, np.full(3, target[-1]))
    one = streaming.fold(streaming.start(), 0, F, target)
    each = streaming.fold(streaming.start(), 0, F, np.repeat(target[:, None], 3, 1))
    assert all(np.array_equal(one[k], each[k]) for k in each)
    assert one["peak_abs_target"].shape == (3,)


def test_a_run_in_several_blocks_equals_one_run(monkeypatch):
    """A noisy sensor's noise drawn ahead a block at a time: blocks of periods not a
    multiple of ROWS, and a last block of another length (a second compiled loop), give
    the runs of one block, to the bit."""
    from compliant.scenarios import with_arrays
    from compliant.sim import compiled

    scenario = with_values(load("uniform"), {"duration": 0.3})
    chunk = with_arrays(scenario, {"environment.k_en": np.geomspace(1.0, 150.0, 5)})
    whole = run_loops(loops_of(chunk, 5), record=("F", "x_c"))
    monkeypatch.setattr(compiled, "NOISE", 5 * 37)  # 300 periods: 8 blocks of 37, one of 4
    parts = run_loops(loops_of(chunk, 5), record=("F", "x_c"))
    for name, value in whole.items():
        if name != "final":
            np.testing.assert_array_equal(parts[name], value, err_msg=name)


def test_many_loops_run_in_equal_batches_as_one(monkeypatch):
    """More loops than a batch: equal batches of a multiple of ALIGN, the last padded;
    every run's metrics and final state as when all run in one batch."""
    from compliant.scenarios import with_arrays
    from compliant.sim import compiled

    scenario = with_values(load("paper-6.1"), {"duration": 0.3})
    k_e = np.geomspace(10.0, 150.0, 300)
    chunk = with_arrays(scenario, {"environment.k_en": k_e})
    whole = run_loops(loops_of(chunk, len(k_e)))
    monkeypatch.setattr(compiled, "BATCH", 128)
    monkeypatch.setattr(compiled, "ALIGN", 16)
    sizes = []
    original = compiled._run
    monkeypatch.setattr(
        compiled, "_run", lambda loops, rec: sizes.append(len(loops.x0)) or original(loops, rec)
    )
    batched = run_loops(loops_of(chunk, len(k_e)))
    assert sizes == [112, 112, 112]  # three batches of 100 runs, rounded up to 16
    for name, value in whole.items():
        if name == "final":
            for gain, v in value.items():
                np.testing.assert_array_equal(batched["final"][gain], v)
        elif name != "rk4_periods":
            np.testing.assert_array_equal(batched[name], value, err_msg=name)


EXACT = """
import numpy as np
from compliant.campaign.runner import loops_of, stacked
from compliant.scenarios import load, run, with_values
from compliant.sim.compiled import run_loops
cases = [with_values(load("fault-stiffness-jump"), {"environment.k_en": 500.0})]
cases += [load("fault-dropout"), load("fault-nonfinite")]
for case in cases:
    out = run_loops(loops_of(stacked([case]), 1), record=("F", "x_c"))
    alone = run(case)
    difference = max(float(np.max(np.abs(out[k][:, 0] - alone[k]))) for k in ("F", "x_c"))
    faults = [f["sample"] for f in alone.meta["faults"]] or [-1]
    print(difference, int(out["fault_sample"][0]), faults[0])
"""


def test_without_fused_multiply_add_the_engine_is_the_scalar_loop_to_the_bit():
    """Where the last digits grow: fault-stiffness-jump on 500 lb/in (the paper's gains
    unstable, the rate limit acting) and fault-dropout (dropped samples bridged near its
    limits), where XLA's fused a * b + c alone parts the two engines (by 0.1 to 2 lb, and
    a sample in a fault); and fault-nonfinite. Without it (docs/campaigns.md) every trace
    and fault is the scalar loop's, to the bit."""
    env = {**os.environ, "XLA_FLAGS": "--xla_cpu_max_isa=AVX"}
    result = subprocess.run(
        [sys.executable, "-c", EXACT], env=env, capture_output=True, text=True, check=True
    )
    lines = result.stdout.split("\n")[:3]
    assert len(lines) == 3
    for line in lines:
        difference, compiled, scalar = line.split()
        assert float(difference) == 0.0
        assert compiled == scalar


def test_a_jump_that_does_not_keep_the_force_is_judged_alike_by_both():
    """The uniform law on 100 lb/in turning 100 times stiffer at the same depth: the
    streaming metrics allow the surface's own jump (force_jump) as metrics() does, so the
    run the scalar loop calls stable the engine does too (999.9 lb at the jump, beyond 10
    times the setpoint). The estimator's covariance reset at the jump takes it back to
    k_max^2, from which the data shrink it again by ten orders: the engines' last digits
    differ by up to 1.02e-7 lb after it (1e-10 of the 999.9 lb peak)."""
    values = {"duration": 6.0, "environment.changes": [], "environment.jump_time": 2.0}
    values |= {"environment.jump_ratio": 100.0, "environment.keep_force": False}
    out = assert_same_runs([with_values(load("uniform"), values)], 1e-6)
    assert bool(out["stable"][0]) and out["peak_force"][0] > 100.0
