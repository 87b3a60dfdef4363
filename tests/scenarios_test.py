"""The paper's Section 6 on the one-axis model, and the scenario files' contract."""

import numpy as np
import pytest

from compliant.report.claims import beta_star
from compliant.scenarios import ScenarioError, builtin_names, load, run, run_cases


@pytest.fixture(scope="module")
def paper_6_1():
    return run(load("paper-6.1"))


@pytest.fixture(scope="module")
def paper_6_2():
    return run(load("paper-6.2"))


def test_builtins_are_listed():
    assert {"paper-6.1", "paper-6.2", "adaptive-pid"} <= set(builtin_names())


def test_servo_matches_the_open_loop_identification_of_6_1():
    axis = load("paper-6.1").axis
    assert axis.a == 10.0
    assert axis.forward_gain(100.0) == pytest.approx(100.0, rel=0.015)  # "forward path gain 100"
    # (29) with the paper's gains: 0.10 < a (k_p0 + b'/(b k_e)) = 0.14
    assert (
        0.10
        < axis.a * (0.004 + axis.b_prime(100.0) / (axis.b * 100.0))
        == pytest.approx(0.141, abs=1e-3)
    )


def test_paper_6_2_beta_force_and_alpha(paper_6_2):
    r, scenario = paper_6_2, load("paper-6.2")
    k_m = scenario.controller.k_m
    for t, k_e in ((2.4, 100.0), (5.0, 25.0)):
        assert r.at("k_e", t) == k_e
        expected = beta_star(scenario.axis, k_m, k_e)  # 1/k_m - b'/(b k_e)
        assert r.at("beta", t) == pytest.approx(expected, rel=0.10)
        assert abs(r.at("F", t) - 10.0) <= 0.5
    alpha0 = scenario.controller.alpha0
    assert np.max(np.abs(r["alpha"] / alpha0 - 1.0)) <= 0.5
    assert r.at("F_target", 0.0) == pytest.approx(2.5)  # F_m(0+) = k_m k_d y_r / tau_m


def test_paper_6_1_force_and_gain(paper_6_1):
    r = paper_6_1
    k_p0 = load("paper-6.1").controller.k_p0
    assert abs(r.at("F", 5.0) - 10.0) <= 0.3
    assert r.at("k_p", 5.0) == pytest.approx(k_p0, rel=0.01)
    assert np.max(r.window("k_p", 2.5, 5.0)) > 1.5 * k_p0
    late = r.window("F", 4.0, 5.0)  # back within 0.5 lb within 1.5 s of the drop, and stays
    assert np.max(np.abs(late - 10.0)) <= 0.5
    assert r.at("F", 2.5) < 3.0  # the drop itself: F jumps with k_e


def test_paper_6_1_setpoint_is_the_cosine_ramp(paper_6_1):
    t = paper_6_1.t
    expected = np.where(t < 1.0, 5 * (1 - np.cos(np.pi * t)), 10.0)
    np.testing.assert_allclose(paper_6_1["F_r"], expected, atol=1e-12)


def test_adaptive_pid_follows_its_reference_model_at_three_stiffnesses():
    cases = run_cases(load("adaptive-pid"))
    assert [c.value for c in cases] == [10.0, 100.0, 1000.0]
    rms = {c.value: c.result.summary()["rms_e_minus_e_m"] for c in cases}
    assert rms[100.0] < 0.1 and rms[1000.0] < 0.1  # lb, for a 10 lb step
    assert rms[10.0] < 0.7
    for c in cases:
        assert abs(c.result.at("F", 3.0) - 10.0) < 0.5


def test_overrides_reach_any_field():
    s = load("paper-6.1", ["controller.k_i=0.05", "environment.changes=[]", "sensor.noise_std=0.1"])
    assert s.controller.k_i == 0.05 and s.surface.changes == () and s.sensor.noise_std == 0.1
    s = load("paper-6.1", ["axis.K_m=1e5", "controller={type='pi', k_p=0.004, k_i=0.1}"])
    assert s.controller_type == "pi" and s.axis.K_m == 1e5
    with pytest.raises(ScenarioError, match=r"controller\.k_p0: unknown key"):
        load("paper-6.1", ["controller.type=pi"])  # the adaptive PI's k_p0 is not a PI gain


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        (["controller.k_q=1"], r"controller\.k_q: unknown key"),
        (["controller.k_i=fast"], r"controller\.k_i: expected a number, got 'fast'"),
        (["controller.k_i=-1"], r"controller: AdaptivePIParams\.k_i must be > 0"),
        (["controller.type=pdq"], r"controller\.type: unknown 'pdq'"),
        (["environment.changes=[[2.5]]"], r"environment\.changes\[0\]: expected 2 values"),
        (["dt=0"], r"need dt > 0"),
        (["colour=1"], r"colour: unknown key"),
        (["controller"], r"malformed --set 'controller'"),
        (["controller.k_i.x=1"], r"controller\.k_i is not a table"),
        (["setpoint.F_r=true"], r"setpoint\.F_r: expected a number, got True"),
    ],
)
def test_bad_scenarios_name_what_is_wrong(overrides, message):
    with pytest.raises(ScenarioError, match=message):
        load("paper-6.1", overrides)


def test_mode_consistency_is_checked():
    with pytest.raises(ScenarioError, match=r"compliance control: it takes no \[setpoint\]"):
        load("paper-6.1", ["controller={type='lag', k_d=0.05, k_s=1.0}"])
    with pytest.raises(ScenarioError, match=r"explicit force control: add a \[setpoint\]"):
        load("paper-6.2", ["controller={type='pi', k_p=0.004, k_i=0.1}"])


def test_unknown_scenario_and_bad_file(tmp_path):
    with pytest.raises(ScenarioError, match=r"unknown scenario 'paper-9'"):
        load("paper-9")
    bad = tmp_path / "bad.toml"
    bad.write_text("duration = [")
    with pytest.raises(ScenarioError, match=r"invalid TOML"):
        load(str(bad))
