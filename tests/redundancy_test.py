"""The arm's redundancy for the force loop: the effective mass (R1), the null-space tasks
(R2), and the first-contact peak they change."""

import itertools
import math

import mujoco
import numpy as np
import pytest

from compliant.arm import IN, LBF, Arm, ArmParams
from compliant.campaign import load_campaign, run_campaign
from compliant.scenarios import ScenarioError, load, run, with_values
from compliant.sim.schedule import approach_at

DT = 1e-3
POSE = np.array([2.5, -30.5, 40.0])  # impact-arm's tool, 0.5 in off its surface


def _arm(null_space, **kw):
    return Arm(ArmParams(z0=40.0, null_space=null_space, **kw), DT)


def _accelerated_mass(arm, q, n):
    """The effective mass along ``n`` from MuJoCo's forward dynamics (not from (R1)): a
    force ``n`` (1 N) at the tip of the arm at rest, without gravity, friction or drives,
    and the tip's acceleration along ``n``."""
    m = arm.model
    m.opt.gravity[:] = 0.0
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_FRICTIONLOSS
    d = arm.data
    mujoco.mj_resetData(m, d)  # at rest: no velocity, no drive's state
    d.qpos[:] = q
    mujoco.mj_forward(m, d)
    arm.apply_tip_force(n / LBF)  # 1 N
    mujoco.mj_forward(m, d)
    jac = np.zeros((3, m.nv))
    mujoco.mj_jacSite(m, d, jac, None, arm.tip)
    return 1.0 / float(n @ jac @ d.qacc)


@pytest.mark.parametrize("null_space", ["posture", "min-impact"])
def test_effective_mass_is_what_the_forward_dynamics_accelerate(null_space):
    arm = _arm(null_space)
    q = arm.start(POSE)
    n = np.array([0.0, 1.0, 0.0])
    assert arm.null_task.effective_mass(q) == pytest.approx(_accelerated_mass(arm, q, n), rel=1e-9)


def test_min_impact_keeps_the_tool_pose_and_takes_the_lightest_elbow():
    posture, light = _arm("posture"), _arm("min-impact")
    q_p, q_i = posture.start(POSE), light.start(POSE)
    (p_p, R_p), (p_i, R_i) = posture.ik.pose(q_p), light.ik.pose(q_i)
    assert np.allclose(p_p, p_i, atol=1e-6) and np.allclose(R_p, R_i, atol=1e-6)
    assert np.linalg.norm(q_p - q_i) > 0.5  # another elbow
    m_p, m_i = posture.null_task.effective_mass(q_p), light.null_task.effective_mass(q_i)
    assert m_i < 0.5 * m_p  # 22.4 against 69.6 kg here
    # a minimum along the null space: the swivel either way, at the same pose, is heavier
    task = light.null_task
    task._update(q_i)
    v = np.linalg.svd(task._jac)[2][-1]
    for step in (-0.3, -0.05, 0.05, 0.3):  # (a flat one: 0.06 % over the nearest 0.1 rad)
        q = light.ik.solve(q_i + step * v, p_i, R_i, q_i, 30, null_gain=0.0)
        assert np.allclose(light.ik.pose(q)[0], p_i, atol=1e-6)
        assert task.effective_mass(q) > m_i * (1.0 - 1e-3)
        assert abs(step) < 0.1 or task.effective_mass(q) > m_i


def test_force_margin_descends_its_cost():
    arm = _arm("force-margin")
    q = arm.start(POSE)
    task = arm.null_task
    task._update(q)  # at the start the force is 0
    p, R = arm.ik.pose(q)
    away = q + 0.3 * np.linalg.svd(task._jac)[2][-1]  # off its optimum, along the swivel,
    away = arm.ik.solve(away, p, R, q, 30, null_gain=0.0)  # at the same tool pose
    assert np.allclose(arm.ik.pose(away)[0], p, atol=1e-6)
    task._update(away)
    step = task.direction(away, arm.posture, task._jac.copy())
    assert task.cost(away + 1e-3 * step) < task.cost(away)
    assert task.cost(q) < task.cost(away)
    ratio = task.torque_ratio(q, 10.0 * LBF)
    assert ratio.shape == (7,) and np.all(np.abs(ratio) < 1.0)


def test_null_space_settings_are_checked():
    with pytest.raises(ValueError, match="null_space: no null-space task 'elbow'"):
        ArmParams(null_space="elbow")
    with pytest.raises(ValueError, match="null_weights must be 3 finite weights"):
        ArmParams(null_space="weighted", null_weights=(0.0, 0.0, 0.0))
    with pytest.raises(ScenarioError, match=r"arm\.null_space: expected one of"):
        with_values(load("impact-arm"), {"arm.null_space": "elbow"})
    weighted = _arm("weighted", null_weights=(0.0, 1.0, 0.0))
    light = _arm("min-impact")
    assert np.array_equal(weighted.start(POSE), light.start(POSE))


def test_the_approach_reaches_the_reference_at_its_speed():
    t = np.arange(0.0, 0.2, 0.001)
    x = approach_at(t, -30.25, -29.95, 4.0)
    assert x[0] == -30.25 and x[-1] == pytest.approx(-29.95)
    assert np.diff(x)[:50] == pytest.approx(np.full(50, 0.004))
    assert np.all(approach_at(t, -30.25, -29.95, 0.0) == -29.95)  # a step
    with pytest.raises(ScenarioError, match="approach_speed"):
        with_values(load("impact-arm"), {"reference.approach_speed": -1.0})


def _first_peak(F):
    """The force's first maximum after contact."""
    i = int(np.argmax(F > 0))
    falls = np.flatnonzero(np.diff(F[i:]) < 0)
    return float(F[i + falls[0]])


@pytest.fixture(scope="module")
def impacts():
    base = with_values(load("impact-arm"), {"environment.k_en": 1.0e5, "duration": 0.3})
    return {ns: run(with_values(base, {"arm.null_space": ns})) for ns in ("posture", "min-impact")}


def test_min_impact_lowers_the_first_contact_peak_as_the_measure_predicts(impacts):
    """On 1e5 lb/in at 4 in/s: the tip along n is m_n (x'' + k_d x' + k_p x) = -k_e x, whose
    first peak is k_e u / sqrt(k_p + k_e / m_n) undamped; the elbow of least m_n lowers it
    by the ratio of those, and by more than 30 % against the rest posture's elbow."""
    k_p = 250.0**2
    k_e = 1.0e5 * LBF / IN  # N/m
    predicted = {}
    for ns, r in impacts.items():
        predicted[ns] = 1.0 / math.sqrt(k_p + k_e / r.meta["effective_mass"])
    peaks = {ns: _first_peak(r["F"]) for ns, r in impacts.items()}
    ratio = peaks["min-impact"] / peaks["posture"]
    assert ratio < 0.7
    assert ratio == pytest.approx(predicted["min-impact"] / predicted["posture"], abs=0.08)
    assert (
        impacts["min-impact"].meta["effective_mass"]
        < 0.4 * impacts["posture"].meta["effective_mass"]
    )
    for r in impacts.values():  # the same pose and approach: only the elbow differs
        assert r["s"][0] == pytest.approx(2.5, abs=1e-3)
        assert r.meta["null_space"] in ("posture", "min-impact")


CAMPAIGN = """
name = "impact-small"
duration = 0.3
chunk_size = 1
[axes."environment.k_en"]
values = [1.0e5]
[[controllers]]
name = "posture"
scenario = "impact-arm"
set = ['arm.null_space="posture"']
[[controllers]]
name = "min-impact"
scenario = "impact-arm"
set = ['arm.null_space="min-impact"']
"""


def test_a_campaign_on_the_arm_records_the_peak_the_mass_and_the_torques(tmp_path, impacts):
    path = tmp_path / "impact.toml"
    path.write_text(CAMPAIGN)
    results = run_campaign(load_campaign(str(path)), tmp_path / "out").set_index("controller")
    for ns, r in impacts.items():  # the same runs as the scenario's, one by one
        row = results.loc[ns]
        assert row["peak_force"] == np.max(r["F"])
        assert row["effective_mass"] == r.meta["effective_mass"]
        assert row["peak_torque_ratio"] == r.meta["peak_torque_ratio"]
        error = r["F"] - r["F_target"]
        assert row["ripple"] == np.ptp(error[int(0.8 * len(error)) :])
    assert results.loc["min-impact", "peak_force"] < 0.7 * results.loc["posture", "peak_force"]


def test_the_light_elbow_holds_a_stiffness_where_the_rest_posture_oscillates():
    """stiffness-limit-null-space at one point: k_i = 0.01 in/(lb s) on 55,742 lb/in
    (its grid's), approached at 2 in/s: min-impact's elbow settles, the rest posture's
    oscillates (its servo along n, m_n k_p, is three times stiffer in series with the
    surface)."""
    base = with_values(
        load("impact-arm"),
        {
            "environment.k_en": 55742.55561,
            "controller.k_i": 0.01,
            "reference.approach_speed": 2.0,
        },
    )
    for ns, settles in (("min-impact", True), ("posture", False)):
        r = run(with_values(base, {"arm.null_space": ns}))
        tail = r["F"][int(0.8 * len(r["F"])) :]
        assert bool(np.ptp(tail) < 0.5) is settles, ns  # lb, of a 50 lb press
        assert r.summary()["stable"] is settles, ns


def test_weights_trade_the_posture_against_the_impact_by_their_ratio():
    """(R2) "weighted": the elbow's effective mass falls from the rest posture's toward
    min-impact's as w_i / w_p grows, and only the ratio counts."""
    pose = np.array([2.5, -30.25, 40.0])

    def mass(weights):
        arm = _arm("weighted", null_weights=weights)
        return arm.null_task.effective_mass(arm.start(pose))

    masses = [mass((1.0, w_i, 0.0)) for w_i in (0.0, 0.1, 1.0, 10.0)]
    assert all(a > b + 1.0 for a, b in itertools.pairwise(masses))  # kg
    assert masses[-1] > mass((0.0, 1.0, 0.0))
    assert mass((10.0, 1.0, 0.0)) == pytest.approx(masses[1], rel=1e-6)


def test_min_impact_keeps_the_joints_off_their_limits():
    """At z0 = 30 in the lightest elbow lies beyond joint 2's limit (-2.09 rad): the task
    stops 0.1 rad inside it and the tool still reaches its pose (it was refused as
    unreachable)."""
    arm = Arm(ArmParams(z0=30.0, null_space="min-impact"), DT)
    q = arm.start(np.array([2.5, -30.25, 30.0]))
    lower, upper = arm.ik.lower, arm.ik.upper
    assert np.all(q >= lower + 0.1 - 1e-6) and np.all(q <= upper - 0.1 + 1e-6)
    posture = Arm(ArmParams(z0=30.0), DT)
    q_p = posture.start(np.array([2.5, -30.25, 30.0]))
    assert arm.null_task.effective_mass(q) < 0.8 * posture.null_task.effective_mass(q_p)
