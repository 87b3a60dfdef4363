"""The supervisor: command limits, sensor faults, the force stop; fault injection; fuzzing."""

import contextlib
import copy
import functools
import itertools
import math
from dataclasses import fields, replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from compliant.control import AdaptivePI, AdaptivePIParams, Supervisor, SupervisorParams
from compliant.control.registry import COMPENSATORS
from compliant.control.supervisor import limit_command
from compliant.models import (
    FaultInjector,
    FaultParams,
    ServoAxis,
    Surface,
    SurfaceParams,
)
from compliant.scenarios import load, run
from compliant.sim.metrics import judge

DT = 1e-3
PI = COMPENSATORS["adaptive-pi"].example


def supervised(**limits):
    return Supervisor(AdaptivePI(AdaptivePIParams(dt=DT, **PI)), SupervisorParams(**limits))


def test_limits_hold_over_a_million_samples():
    rng = np.random.default_rng(0)
    x_max, v_max, a_max = 1.0, 2.0, 50.0
    targets = np.cumsum(rng.normal(0, 0.01, 1_000_000)) * 0.5 + rng.normal(0, 0.003, 1_000_000)
    jumps = rng.random(1_000_000) < 0.001
    targets[jumps] += rng.normal(0, 2, jumps.sum())
    rates = np.diff(targets, prepend=0.0) / DT  # each target's own rate, jumps included
    x = v = 0.0
    worst_x = worst_v = worst_a = 0.0
    for target, rate in zip(targets.tolist(), rates.tolist(), strict=True):
        x_new, v_new = limit_command(target, x, v, DT, x_max, v_max, a_max, rate)
        worst_x = max(worst_x, abs(x_new) - x_max)
        worst_v = max(worst_v, abs(v_new) - v_max)
        worst_a = max(worst_a, abs(v_new - v) / DT - a_max)
        x, v = x_new, v_new
    assert worst_x <= 0.0 and worst_v <= 1e-9 and worst_a <= 1e-6


def test_commands_within_the_limits_come_out_bit_identical():
    t = np.arange(200_000) * DT
    commands = 0.5 * np.sin(2 * np.pi * 0.5 * t) * (1 - np.exp(-t))  # |v| < 1.6, |a| < 6
    rates = np.diff(commands, prepend=0.0) / DT
    x = v = 0.0
    out = []
    for c, rate in zip(commands.tolist(), rates.tolist(), strict=True):
        x, v = limit_command(c, x, v, DT, 1.0, 2.0, 50.0, rate)
        out.append(x)
    np.testing.assert_array_equal(out, commands)


def test_a_nan_sample_is_a_fault_within_one_sample_and_the_command_is_held():
    r = run(load("fault-nonfinite"))
    faults = r.meta["faults"]
    assert [f["kind"] for f in faults] == ["non-finite"] and faults[0]["t"] == pytest.approx(3.0)
    k = faults[0]["sample"]
    held, rate = r["x_f"][k:], (r["x_f"][k - 1] - r["x_f"][k - 2]) / DT
    # from that sample on the command brakes within the acceleration limit, then holds
    assert np.max(np.abs(held - r["x_f"][k - 1])) <= rate**2 / (2 * 200.0) + abs(rate) * 2 * DT
    assert np.ptp(held[100:]) == 0.0
    assert np.all(np.isfinite(r["x_c"]))


def test_dropped_samples_are_bridged_up_to_n_then_a_fault():
    sup = supervised(max_dropped=3)
    sup.step(10.0, 0.0)
    for _ in range(3):
        assert math.isfinite(sup.step(10.0, None)) and not sup.faulted
    sup.step(10.0, None)
    assert sup.faulted and sup.faults[-1].kind == "dropout"


def test_a_stale_counter_counts_as_a_dropped_sample():
    sup = supervised(max_dropped=2)
    sup.step(10.0, 1.0, counter=5)
    sup.step(10.0, 1.0, counter=5)
    sup.step(10.0, 1.0, counter=4)
    assert not sup.faulted
    sup.step(10.0, 1.0, counter=5)
    assert sup.faulted and sup.faults[-1].kind == "stale"


@pytest.mark.parametrize("stop", ["hold", "retract"])
def test_force_stop(stop):
    sup = supervised(F_stop=20.0, stop=stop, retract_speed=0.5, rate_max=2.0)
    for _ in range(50):
        sup.step(10.0, 5.0)
    before = sup.supervision.x_f
    sup.step(10.0, 25.0)
    assert sup.faulted and sup.faults[-1].kind == "force"
    after = [sup.step(10.0, 5.0) for _ in range(2000)]
    if stop == "hold":
        assert np.ptp(after) < 0.02  # brakes within the acceleration limit, then holds
    else:  # admittance: x_c = x_r + x_f, away from the surface is negative
        assert after[-1] < before - 0.9 and np.max(np.abs(np.diff(after))) <= 0.5 * DT + 1e-12


@pytest.mark.slow
def test_one_hour_with_one_percent_dropped_has_no_limit_violation():
    surface = Surface(SurfaceParams(x_e=0.0, k_en=100.0, c_e=10.0))
    axis = ServoAxis(load("paper-6.1").axis, surface, DT)
    limits = dict(x_f_max=1.0, rate_max=2.0, accel_max=200.0, F_stop=40.0)
    sup = supervised(**limits)
    faults = FaultInjector(FaultParams(drop_rate=0.01, seed=5), DT)
    x, v, x_prev, v_prev = 0.0, 0.0, 0.0, 0.0
    worst = 0.0
    for k in range(3_600_000):
        F_meas, counter = faults.apply(k, surface.force(x, v, 100.0))
        x_f = sup.step(10.0, F_meas, counter=counter)
        rate = (x_f - x_prev) / DT
        worst = max(worst, abs(x_f) - 1.0, abs(rate) - 2.0, abs(rate - v_prev) / DT - 200.0 - 1e-6)
        x_prev, v_prev = x_f, rate
        x, v = axis.advance(x, v, 0.2 + x_f, 100.0)
    assert worst <= 1e-9
    assert not sup.faults  # 1% at random never makes 20 in a row here
    assert abs(surface.force(x, v, 100.0) - 10.0) < 0.5


def test_replay_is_bit_identical():
    a, b = run(load("fault-dropout")), run(load("fault-dropout"))
    np.testing.assert_array_equal(a["x_c"], b["x_c"])
    assert a.meta["faults"] == b.meta["faults"] == []


@settings(max_examples=2000, deadline=None)
@given(
    st.dictionaries(
        st.sampled_from(
            [
                "x_f_max",
                "rate_max",
                "accel_max",
                "F_stop",
                "retract_speed",
                "max_dropped",
                "stop",
                "dt",
            ]
        ),
        st.one_of(
            st.floats(allow_nan=True, allow_infinity=True),
            st.integers(-5, 50),
            st.text(max_size=3),
            st.none(),
        ),
    )
)
def test_supervisor_params_refuse_bad_values_cleanly(values):
    with contextlib.suppress(ValueError, TypeError):
        SupervisorParams(**values)


FINITE = st.floats(-1e3, 1e3, allow_nan=False)
ANY = st.one_of(FINITE, st.just(math.nan), st.just(math.inf), st.just(-math.inf), st.none())


@settings(max_examples=3000, deadline=None)
@given(st.lists(st.tuples(FINITE, ANY), min_size=1, max_size=40))
def test_supervised_output_is_always_finite(samples):
    sup = supervised(x_f_max=1.0, rate_max=2.0, accel_max=200.0, F_stop=500.0)
    for F_r, F in samples:
        assert math.isfinite(sup.step(F_r, F))


ENTRIES = sorted(COMPENSATORS)


@functools.cache
def built(name):
    """The registry's example of ``name``, built once (the uniform law computes its
    sampled-loop bound at construction, 20 ms a build)."""
    entry = COMPENSATORS[name]
    return entry.build(dt=DT, **entry.example)


@settings(max_examples=3000, deadline=None)
@given(st.sampled_from(ENTRIES), st.data())
def test_every_constructor_refuses_bad_values_cleanly(name, data):
    entry = COMPENSATORS[name]
    params = dict(entry.example)
    key = data.draw(st.sampled_from(sorted(params)))
    params[key] = data.draw(
        st.one_of(st.floats(), st.integers(-3, 3), st.text(max_size=2), st.none())
    )
    with contextlib.suppress(ValueError, TypeError):
        entry.build(dt=data.draw(st.sampled_from([DT, 0.0, -1.0, math.nan])), **params)


@settings(max_examples=3000, deadline=None)
@given(st.sampled_from(ENTRIES), st.lists(st.floats(-100, 100), min_size=3, max_size=60))
def test_every_step_gives_finite_outputs_on_finite_inputs(name, values):
    c = copy.deepcopy(built(name))  # a fresh law: a copy of one never stepped
    for i in range(0, len(values) - 2, 3):
        args = {
            "F_r": values[i],
            "F": values[i + 1],
            "v": values[i + 2] / 100,
            "x_r": values[i + 2] / 100,
            "x": values[i] / 100,
        }
        out = c.step(*(args[n] for n in c.inputs))
        assert math.isfinite(out)
    with pytest.raises(ValueError):
        c.step(*(math.nan for _ in c.inputs))


def test_contact_loss_approach_speed_and_bounded_re_contact():
    scenario = load("fault-contact-loss")
    r = run(scenario)
    absent = (r.t >= 2.0) & (r.t < 3.0)
    rate = np.abs(np.diff(r["x_f"])) / DT
    approach = scenario.supervisor.approach_speed
    assert np.max(rate[absent[1:]][1:]) <= approach * (1 + 1e-9)  # the defined approach speed
    assert np.max(r.window("F", 3.0, 5.0)) <= 1.5 * 10.0  # re-contact peak
    assert abs(r.at("F", 5.0) - 10.0) < 0.5 and r.meta["faults"] == []
    windup = run(load("fault-contact-loss", ["supervisor.contact_force=0.0"]))
    assert np.max(windup.window("F", 3.0, 5.0)) > 2.0 * 10.0  # what the freeze prevents


@pytest.mark.parametrize("k_e", [100.0, 1e4])
def test_the_hand_over_from_an_approach_is_bumpless(k_e):
    """Out of contact (the force at most ``contact_force``) the supervisor moves ``x_f``
    toward the surface and the compensator is not stepped; in contact the compensator's
    command was taken as it stood, so the approach's progress was undone at every sample
    the sensor's noise put above the threshold. The uniform law starts at its worst-case
    gains, whose command hardly moves: on 100 lb/in with 1 lb as the threshold it never
    pressed beyond 1.0 lb in 10 s, x_f a sawtooth below the surface's 0.01 in (steps of
    0.017 in; on 1e4 lb/in, 0.0023 in). The distance the approaches moved is now added to
    the compensator's command: 10 lb held, x_f's steps no larger than the law's own
    without the supervisor."""
    sets = ["environment.changes=[]", f"environment.k_en={k_e}"]
    alone = run(load("uniform", sets))
    r = run(
        load("uniform", [*sets, "supervisor.contact_force=1.0", "supervisor.approach_speed=0.02"])
    )
    verdict = r.summary()["verdict"]
    assert verdict["stable"] and verdict["reached"], verdict["problems"]
    assert np.all(np.abs(r.window("F", 8.0, 10.0) - 10.0) < 0.5)
    assert np.max(np.abs(np.diff(r["x_f"]))) <= np.max(np.abs(np.diff(alone["x_f"])))


def windup_run(anti_windup):
    """60 lb for 10 s while x_f may not exceed 0.2 in (about 40 lb), then 10 lb; adaptive PI
    with the gains `compliant identify` designs for 25-400 lb/in (k_p0 0.004, k_i 0.0455)."""
    surface = Surface(SurfaceParams(x_e=0.0, k_en=100.0))
    axis = ServoAxis(load("paper-6.1").axis, surface, DT)
    pi = AdaptivePI(AdaptivePIParams(dt=DT, k_p0=0.004, k_i=0.0455, alpha=1e-4))
    if not anti_windup:
        pi.integrals = ()  # nothing for the supervisor to hold
    sup = Supervisor(pi, SupervisorParams(x_f_max=0.2, rate_max=2.0, accel_max=200.0))
    x = v = 0.0
    forces = []
    for k in range(16000):
        F = surface.force(x, v, 100.0)
        forces.append(F)
        x, v = axis.advance(x, v, 0.2 + sup.step(60.0 if k < 10000 else 10.0, F), 100.0)
    return np.array(forces)


def test_no_windup_after_an_unreachable_setpoint():
    forces = windup_run(anti_windup=True)
    assert forces[9999] < 45.0  # the setpoint was out of reach
    after = forces[10000:]
    assert np.min(after) >= 9.0  # overshoot past the new setpoint at most 10%
    assert abs(after[-1] - 10.0) < 0.1
    assert windup_run(anti_windup=False)[-1] > 30.0  # held integrals are what prevent it


def test_retune_is_bumpless():
    sup = supervised(rate_max=1e6, accel_max=1e9)
    out = [sup.step(10.0, 6.0 + 0.001 * k) for k in range(500)]
    sup.retune(AdaptivePIParams(dt=DT, k_p0=0.01, k_i=0.3, alpha=0.0), blend_time=0.2)
    out += [sup.step(10.0, 6.5) for _ in range(500)]
    steps = np.abs(np.diff(out))
    assert steps[499] < 10 * np.median(steps[400:499]) + 1e-6  # no jump at the change
    fresh = AdaptivePI(AdaptivePIParams(dt=DT, k_p0=0.01, k_i=0.3, alpha=0.0))
    assert sup.inner.params.k_i == 0.3 and type(sup.inner) is type(fresh)


def test_bias_is_tared_from_free_space_samples():
    sup = supervised(tare_samples=100)
    for _ in range(100):
        assert sup.step(10.0, 0.7) == 0.0  # taring: x_f holds
    twin = AdaptivePI(AdaptivePIParams(dt=DT, **PI))
    assert sup.step(10.0, 5.7) == pytest.approx(twin.step(10.0, 5.0))  # 0.7 lb of bias removed


def test_stiffness_jump_is_stopped_near_the_threshold_in_a_safe_state():
    scenario = load("fault-stiffness-jump")
    r = run(scenario)
    F_stop = scenario.supervisor.F_stop
    faults = r.meta["faults"]
    assert faults and faults[0]["kind"] == "force" and faults[0]["t"] > 2.5
    assert np.max(r["F"]) <= 1.1 * F_stop  # the peak force within 10% of the threshold
    end = r.window("x_f", 4.5, 5.0)
    # retracted to the bound, at rest (the braking approaches it geometrically)
    assert np.ptp(end) < 1e-6 and abs(end[-1] + scenario.supervisor.x_f_max) < 1e-6
    assert np.max(r.window("F", 4.5, 5.0)) == 0.0  # off the surface
    unsupervised = run(load("fault-stiffness-jump", ["supervisor.F_stop=1e9"]))
    # the paper's gains are unstable there: the limits bound the oscillation, no more
    assert judge(unsupervised["F"], unsupervised["F_target"]) is False
    assert np.max(unsupervised["F"]) > 5 * F_stop


def test_adaptive_gains_are_kept_within_bounds_by_projection():
    """MRAC on the soft surface drives beta to -0.02; bounded at -0.01, it stops there."""
    bounded = run(load("paper-6.2", ["supervisor.gain_bounds=[['beta', -0.01, 0.05]]"]))
    free = run(load("paper-6.2"))
    assert np.min(free["beta"]) < -0.019
    step = np.max(np.abs(np.diff(free["beta"])))  # one sample's adaptation at most
    assert np.min(bounded["beta"]) >= -0.01 - step
    assert np.max(bounded["beta"]) <= 0.05
    assert bounded.at("beta", 5.0) == pytest.approx(-0.01, abs=step)
    with pytest.raises(ValueError, match="no gain 'gamma'"):
        Supervisor(free_mrac(), SupervisorParams(gain_bounds=(("gamma", 0.0, 1.0),)))


def free_mrac():
    return COMPENSATORS["mrac"].build(dt=DT, **COMPENSATORS["mrac"].example)


@pytest.mark.parametrize(
    "name", ["fault-stiffness-jump", "fault-contact-loss", "fault-dropout", "fault-nonfinite"]
)
def test_fault_scenarios_record_faults_peak_force_and_rate(tmp_path, name):
    from click.testing import CliRunner

    from compliant.cli import cli

    result = CliRunner().invoke(cli, ["run", name, "--out", str(tmp_path), "--no-plot"])
    stopped = name in ("fault-stiffness-jump", "fault-nonfinite")
    assert result.exit_code == (1 if stopped else 0), result.output  # stopped: not done
    import json

    summary = json.loads((tmp_path / "summary.json").read_text())
    assert isinstance(summary["faults"], list)
    assert summary["peak_force"] > 0 and 0 < summary["peak_x_f_rate"] <= 2.0 + 1e-9
    assert bool(summary["faults"]) == stopped
    assert summary["verdict"]["ok"] is not stopped


def model_classes():
    from compliant.arm import ArmParams
    from compliant.models import (
        FaultParams,
        ForceSensorParams,
        ProfileParams,
        ProximitySensorParams,
        ServoAxisParams,
        SurfaceParams,
        VirtualSurfaceParams,
    )

    return {
        ServoAxisParams: dict(J_m=400.0, B_m=4000.0, K_m=1e4),
        SurfaceParams: {},
        ForceSensorParams: {},
        ProximitySensorParams: {},
        ProfileParams: {},
        VirtualSurfaceParams: {},
        FaultParams: {},
        ArmParams: {},
        SupervisorParams: dict(),
    }


MODEL_CLASSES = model_classes()
JUNK = st.one_of(
    st.floats(),
    st.integers(-3, 3),
    st.text(max_size=2),
    st.none(),
    st.booleans(),
    st.lists(st.floats(), max_size=3),
)


@settings(max_examples=3000, deadline=None)
@given(st.sampled_from(sorted(MODEL_CLASSES, key=lambda c: c.__name__)), st.data())
def test_every_model_constructor_refuses_bad_values_cleanly(cls, data):
    from dataclasses import fields

    base = MODEL_CLASSES[cls]
    name = data.draw(st.sampled_from([f.name for f in fields(cls)]))
    with contextlib.suppress(ValueError, TypeError):
        cls(**{**base, name: data.draw(JUNK)})


def test_the_supervisor_wraps_proximity_and_cartesian_compensators():
    from compliant.control import PID, CartesianCompliance, CollisionAvoidance, PIDParams

    avoid = Supervisor(
        CollisionAvoidance(PID(PIDParams(DT, 4.0, 0.0, 0.1)), F_T=5.0),
        SupervisorParams(rate_max=2.0),
    )
    assert avoid.step(3.0) == 0.0 and avoid.step(9.0) < 0.0 and avoid.step(float("nan")) < 0.0
    assert avoid.faulted
    cart = CartesianCompliance({"y": supervised(rate_max=1.0), "x": supervised(rate_max=0.5)})
    for _ in range(100):
        offset = cart.step(np.zeros(3), np.zeros(3), F_r=np.array([10.0, 10.0, 0.0]))
    assert offset[1] == pytest.approx(0.1) and offset[0] == pytest.approx(0.05)  # rate-limited


def test_fault_injector_delay_jitter_drift_bursts_and_windows():
    delayed = FaultInjector(FaultParams(delay=3), DT)
    out = [delayed.apply(k, float(k)) for k in range(10)]
    assert out[:3] == [(None, -1)] * 3 and out[5] == (2.0, 2)  # 3 samples late, old counter
    jittery = FaultInjector(FaultParams(jitter=4, seed=2), DT)
    counters = [jittery.apply(k, float(k))[1] for k in range(500)]
    assert any(b <= a for a, b in itertools.pairwise(counters))  # stale ones occur
    drift = FaultInjector(FaultParams(drift=2.0), DT)
    last = [drift.apply(k, 5.0) for k in range(1001)][-1]
    assert last == (pytest.approx(7.0), 1000)  # 2 lb/s for 1 s
    burst = FaultInjector(FaultParams(bursts=((0.1, 0.2, 1.0),), seed=1), DT)
    values = [burst.apply(k, 0.0)[0] for k in range(300)]
    assert np.std(values[100:200]) > 0.5 and np.all(np.array(values[:100]) == 0.0)
    window = FaultInjector(FaultParams(drop_windows=((0.01, 0.02),)), DT)
    assert [window.apply(k, 1.0)[0] for k in range(9, 12)] == [1.0, None, None]
    with pytest.raises(ValueError, match="drop_rate"):
        FaultParams(drop_rate=1.5)


def test_clear_resumes_the_compensator_after_a_fault():
    sup = supervised(rate_max=10.0)
    sup.step(10.0, 5.0)
    sup.step(10.0, float("nan"))
    held = [sup.step(10.0, 5.0) for _ in range(3)]
    assert sup.faulted and held[0] == held[-1]
    sup.clear()
    moving = [sup.step(10.0, 5.0) for _ in range(3)]
    assert not sup.faulted and moving[-1] > moving[0]  # the integral acts again
    assert [f.kind for f in sup.faults] == ["non-finite"]  # the record stays


#: Supervisors of arrays of loops, each rule in play: hold and retract, a lead on the
#: force stop, no acceleration limit, gain bounds.
LOOP_SUPERVISORS = [
    SupervisorParams(x_f_max=0.05, rate_max=0.2, accel_max=20.0, F_stop=14.0),
    SupervisorParams(x_f_max=0.08, rate_max=0.5, F_stop=12.0, F_stop_lead=0.005, stop="retract"),
    SupervisorParams(x_f_max=0.1, rate_max=1.0, accel_max=100.0, F_stop=13.0, stop="retract"),
    SupervisorParams(  # each loop's first step at its own sample, after the taring
        x_f_max=0.1, F_stop=13.0, contact_force=1.0, approach_speed=0.05, tare_samples=20
    ),
    SupervisorParams(x_f_max=0.1, rate_max=0.5, F_stop=13.0, contact_force=2.0),  # holds
]


@pytest.mark.parametrize("name", ["adaptive-pi", "pid", "mrac", "adaptive-pid-velocity"])
@pytest.mark.parametrize(
    "limits", LOOP_SUPERVISORS, ids=["hold", "lead-retract", "retract", "approach", "contact"]
)
def test_a_supervisor_of_arrays_of_loops_is_each_loop_s_own_to_the_bit(name, limits):
    """24 loops (their own gains) through one supervisor of arrays, fed the same random
    streams as 24 scalar supervisors: force spikes that trip the stop at different
    samples, non-finite forces and setpoints, a setpoint the law's output overflows on,
    limits that act, taring, forces that reach the contact force at each loop's own
    sample (admittance), dropped samples (bridged, and too many in a row) and stale
    counters. Every command, every
    state field at the end and every fault (kind and sample) bit for bit the scalar
    supervisor's (numpy's arithmetic is Python's)."""
    from compliant.control.supervisor import KINDS, SupervisorState
    from compliant.sim.compiled import stack_params

    entry, n, samples = COMPENSATORS[name], 24, 300
    rng = np.random.default_rng(sum(map(ord, name)) + int(limits.F_stop))
    params = [
        entry.params(
            dt=0.001,
            **{
                k: v * rng.uniform(0.7, 1.3) if isinstance(v, float) else v
                for k, v in {**entry.example, **entry.fixed}.items()
            },
        )
        for _ in range(n)
    ]
    bounds = [
        (g, -1.0, 2.0 * getattr(params[0], "k_p0", 1.0))
        for g in entry.compensator.gains
        if g == "k_p"
    ]
    limits = replace(limits, gain_bounds=tuple(bounds))
    ramp = np.minimum(np.arange(samples) / 100.0, 1.0)[:, None]
    streams = {
        "F_r": 10.0 * ramp * rng.uniform(0.8, 1.2, n),
        "F": 11.0 * ramp * rng.uniform(0.5, 1.3, n) + rng.normal(0, 0.05, (samples, n)),
        "v": rng.normal(0, 0.01, (samples, n)),
        "x_r": 0.1 * ramp + rng.normal(0, 1e-3, (samples, n)),
    }
    spikes = rng.integers(50, samples, 6)
    streams["F"][spikes, rng.integers(0, n, 6)] += 20.0  # force stops
    streams["F"][rng.integers(0, samples, 3), rng.integers(0, n, 3)] = np.nan
    streams["F_r"][rng.integers(0, samples), rng.integers(0, n)] = np.inf
    streams["F_r"][rng.integers(20, samples), rng.integers(0, n)] = 1e200  # the law diverges
    streams["x_r"][rng.integers(20, samples), rng.integers(0, n)] = 1e300
    inputs = entry.compensator.inputs
    one = [Supervisor(entry.compensator(p), limits) for p in params]
    loops = Supervisor(entry.compensator(stack_params(params)), limits)
    loops.supervision = state = SupervisorState.of_loops(n)
    counter = np.repeat(np.arange(samples)[:, None], n, 1)
    dropped = rng.random((samples, n)) < 0.03  # bridged
    dropped[100:125, 3] = True  # more than max_dropped in a row: a fault
    stale = rng.random((samples, n)) < 0.01
    stale[:2] = False  # a counter is a sample's index: never below 0
    counter[stale] -= 2  # an old sample again: dropped, as stale
    with np.errstate(all="ignore"):
        for t in range(samples):
            got = loops.step(
                *(streams[k][t] for k in inputs), counter=counter[t] - 10**6 * dropped[t]
            )
            want = [
                s.step(
                    *(
                        None if k == "F" and dropped[t, i] else float(streams[k][t, i])
                        for k in inputs
                    ),
                    counter=int(counter[t, i]),
                )
                for i, s in enumerate(one)
            ]
            assert np.array_equal(got, want), t
    for i, s in enumerate(one):
        for f in fields(s.inner.state):
            if f.name != "steps":
                assert np.array_equal(
                    getattr(loops.inner.state, f.name)[i], getattr(s.inner.state, f.name)
                ), f.name
        kind = KINDS[state.kind[i] - 1] if state.kind[i] else None
        assert (kind, state.since[i]) == (
            (s.faults[0].kind, s.faults[0].sample) if s.faults else (None, -1)
        )
    assert 0 < np.count_nonzero(state.faulted) < n  # some stopped, some not
