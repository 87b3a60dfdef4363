"""The 7-DOF arm: Section 6 on it, its position controller, its wrist sensor."""

import mujoco
import numpy as np
import pytest

from compliant.arm import IN, LBF, Arm, ArmParams
from compliant.arm.loop import simulate_arm
from compliant.campaign import load_campaign
from compliant.control import PID, PIDParams
from compliant.models import ForceSensor, ForceSensorParams, Surface, SurfaceParams
from compliant.scenarios import load, run, with_values

DT = 1e-3


@pytest.fixture(scope="module")
def studies():
    return {
        name: run(load(name))
        for name in ("paper-6.1", "paper-6.2", "paper-6.1-arm", "paper-6.2-arm")
    }


@pytest.mark.parametrize("name", ["paper-6.1-arm", "paper-6.2-arm"])
def test_section_6_on_the_arm(studies, name):
    r = studies[name]
    assert abs(r.at("F", 2.4) - 10.0) <= 0.5
    assert np.max(np.abs(r.window("F", 4.5, 5.0) - 10.0)) <= 0.5
    assert np.max(np.abs(r["s_error"])) < 0.05  # tangent tracking, inch
    assert np.max(r["orientation_error"]) < 0.5  # degrees
    assert r.meta["peak_torque_ratio"] < 1.0  # no joint torque over its limit
    assert r["s"][0] == pytest.approx(2.5, abs=1e-3) and r["s"][-1] == pytest.approx(-2.5, abs=0.05)


def test_beta_on_the_arm_is_within_20_percent_of_the_one_axis_value(studies):
    arm, axis = studies["paper-6.2-arm"], studies["paper-6.2"]
    for t in (2.4, 5.0):
        assert arm.at("beta", t) == pytest.approx(axis.at("beta", t), rel=0.2)


def free_space_run(y_step=1.0, posture=None, duration=1.6):
    """The arm's own position controller, no contact, x_f = 0: a 1 in step along y at 0.2 s."""
    n = round(duration / DT) + 1
    t = np.arange(n) * DT
    params = ArmParams() if posture is None else ArmParams(posture=posture)
    arm = Arm(params, DT)
    y0 = -30.0
    y_r = np.where(t >= 0.2, y0 + y_step, y0)
    zero = PID(PIDParams(DT, 0.0, 0.0))
    surface = Surface(SurfaceParams(x_e=100.0))  # never reached
    sensor = ForceSensor(ForceSensorParams(), DT)
    return simulate_arm(
        zero, arm, surface, sensor, y_r=y_r, s_r=np.zeros(n), F_r=np.zeros(n), y0=y0
    )


def test_free_space_step_is_tracked_without_overshoot():
    r = free_space_run()
    y = r["x"] - r["x"][0]
    assert np.max(y) <= 1.05  # overshoot at most 5%
    after = r.t >= 0.2
    outside = after & (np.abs(y - 1.0) > 0.02)
    assert r.t[np.flatnonzero(outside)[-1]] - 0.2 < 1.0  # within 2% in less than 1 s
    assert abs(r["s"][-1]) < 0.05 and abs(r["z"][-1] - 40.0) < 0.05  # back on the line


def test_null_space_moves_the_elbow_not_the_tool():
    arm = Arm(ArmParams(), DT)
    target = np.array([0.0, -30.0, 40.0])
    q = arm.start(target)
    m, d = arm.model, arm.data
    elbow = m.body("link4").id
    elbow0, tip0 = d.xpos[elbow].copy(), d.site_xpos[arm.tip].copy()
    arm.posture = arm.posture + np.array([0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0])  # swivel the elbow
    deviation, q_d = 0.0, q
    for _ in range(3000):
        q_new = arm.reference(target, q_d, DT)
        qd_d, q_d = (q_new - q_d) / DT, q_new
        for _ in range(arm.substeps):
            mujoco.mj_step1(m, d)
            arm.servo(q_d, qd_d)
            mujoco.mj_step2(m, d)
        deviation = max(deviation, float(np.linalg.norm(d.site_xpos[arm.tip] - tip0)) / IN)
    assert np.linalg.norm(d.xpos[elbow] - elbow0) / IN > 2.0  # the elbow moved
    assert deviation < 0.01  # the tool did not, by more than 0.01 in


def test_sensor_reports_the_applied_wrench():
    arm = Arm(ArmParams(), DT)
    q = arm.start(np.array([0.0, -25.0, 40.0]))
    m, d = arm.model, arm.data
    applied = np.array([2.0, -10.0, 3.0])  # lbf at the tool tip
    for _ in range(4000):
        mujoco.mj_step1(m, d)
        arm.apply_tip_force(applied)
        arm.servo(q, np.zeros(m.nv))
        mujoco.mj_step2(m, d)
    tool_inertia = m.body_mass[arm.tool] * np.max(np.abs(d.qacc)) / LBF  # bound on m a
    np.testing.assert_allclose(arm.measured_force(), applied, atol=max(1e-6, 10 * tool_inertia))
    assert np.max(np.abs(d.qvel)) < 1e-3  # held at rest


def test_the_tip_along_the_normal_is_the_tip_states_to_the_bit():
    """The loop's second physics step of a period reads the tip along the normal only
    (``tip_normal``): the same numbers as the whole state's, every bit (a row of the
    Jacobian times the velocities rounds otherwise on some CPUs' BLAS), on a moving arm;
    and the data the per-step methods hold views of cannot be replaced."""
    arm = Arm(ArmParams(), DT)
    q = arm.start(np.array([0.0, -25.0, 40.0]))
    m, d = arm.model, arm.data
    rng = np.random.default_rng(2)
    for _ in range(200):
        mujoco.mj_step1(m, d)
        pos, vel = arm.tip_state()
        assert arm.tip_normal() == (float(pos[1]), float(vel[1]))
        arm.servo(q + rng.normal(0.0, 0.01, m.nv), np.zeros(m.nv))
        mujoco.mj_step2(m, d)
    assert np.max(np.abs(d.qvel)) > 1e-3  # it moved
    with pytest.raises(AttributeError):
        arm.data = mujoco.MjData(m)


def test_two_runs_are_bit_identical_and_tell_their_progress():
    a = run(load("paper-6.2-arm", ["duration=4.2"]))
    told = []
    b = run(load("paper-6.2-arm", ["duration=4.2"]), told.append)
    for name in a.columns:
        np.testing.assert_array_equal(a[name], b[name], err_msg=name)
    assert told == pytest.approx([0.0, 4.096])  # every 4096 samples, at dt = 1 ms


def test_arm_params_are_validated():
    with pytest.raises(ValueError, match=r"ArmParams\.omega must be > 0"):
        ArmParams(omega=0.0)
    with pytest.raises(ValueError, match=r"normal_a and normal_b"):
        ArmParams(normal_a=10.0)
    with pytest.raises(ValueError, match=r"ArmParams\.posture"):
        ArmParams(posture=(0.0,) * 6)
    with pytest.raises(ValueError, match="not a multiple of physics_dt"):
        Arm(ArmParams(physics_dt=0.0003), DT)


def test_the_tools_recorded_pose_agrees_with_its_orientation_error():
    """The quaternion is the tool's orientation: the angle it makes with the held one (the
    first sample's, where the error is 0) is the recorded orientation error."""
    from scipy.spatial.transform import Rotation

    r = run(load("paper-6.1-arm", ["duration=1.0"]))
    wxyz = np.stack([r[f"q_{c}"] for c in "wxyz"], axis=1)
    np.testing.assert_allclose(np.linalg.norm(wxyz, axis=1), 1.0, atol=1e-12)
    assert r["orientation_error"][0] == 0.0
    rotations = Rotation.from_quat(wxyz[:, [1, 2, 3, 0]])  # scipy: scalar last
    angle = np.degrees((rotations[0].inv() * rotations).magnitude())
    # acos((trace R - 1)/2), the recorded error's formula, resolves angles near 0 only to
    # about sqrt(2 eps) rad (1e-6 degrees): the tolerance is that
    np.testing.assert_allclose(angle, r["orientation_error"], atol=5e-6)
    assert r["orientation_error"].max() > 1e-4  # it moved: the check compares something


def test_arm_stability_is_a_thousand_arm_runs_and_its_map_holds_at_one_point():
    """The built-in arm campaign (docs/campaigns.md): 1,000 runs of paper-6.2-arm over 50
    stiffnesses and 20 values of beta's adaptation gain lambda1 (73). At one point of its
    map, 910 lb/in: a slow adaptation (lambda1 = 1.1e-5) holds the contact without an
    oscillation, the paper's order of gain (1.4e-3) oscillates (ripple 17 lb p-p)."""
    campaign = load_campaign("arm-stability")
    runs = campaign.runs()
    assert len(runs) == 1000 and set(runs["controller"]) == {"MRAC compliance"}
    assert runs["environment.k_en"].nunique() == 50 and runs["controller.lambda1"].nunique() == 20
    base = with_values(
        load("paper-6.2-arm"), {"environment.changes": [], "environment.k_en": 910.298178}
    )
    for lambda1, stable in ((1.12884e-05, True), (1.43845e-03, False)):
        r = run(with_values(base, {"controller.lambda1": lambda1}))
        error = r["F"] - r["F_target"]
        ripple = np.ptp(error[int(0.8 * len(error)) :])
        assert bool(ripple < 5.0) is stable, (lambda1, ripple)  # lb, of a 10 lb target
        assert r.summary()["stable"] is stable, lambda1
