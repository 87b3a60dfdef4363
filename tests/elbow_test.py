"""A Franka's elbow for the force loop (compliant.robot.elbow): the swivel planned on a
robot's model, checked here on the project's 7-joint arm through MuJoCo (its kinematics,
its inertia, and its own min-impact elbow found by another algorithm), and its timing."""

import mujoco
import numpy as np
import pytest
from click.testing import CliRunner

from compliant.arm import Arm, ArmParams
from compliant.arm.redundancy import LIMIT_MARGIN
from compliant.cli import cli
from compliant.robot.elbow import ACCEL, SPEED, STEP, Swivel, effective_mass, measure, plan
from compliant.scenarios import ScenarioError, load, with_values

DT = 1e-3
POSE = np.array([2.5, -30.5, 40.0])  # impact-arm's tool (in), as in redundancy_test
NORMAL = np.array([0.0, 1.0, 0.0])  # the arm's surface normal


def _model(arm):
    """The arm's mass matrix and tip Jacobian at any q, from MuJoCo (a robot's Model)."""
    m = arm.model
    d = mujoco.MjData(m)

    def jacobian(q):
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
        mujoco.mj_jacSite(m, d, jp, jr, arm.tip)
        return np.vstack([jp, jr])

    def mass(q):
        jacobian(q)
        mujoco.mj_crb(m, d)
        M = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, M)
        return M

    def gravity(q):
        jacobian(q)
        g = np.zeros(m.nv)
        mujoco.mj_rne(m, d, 0, g)  # at rest: g(q)
        return g

    return mass, jacobian, gravity


def _plan(arm, q0, name="min-impact", force=0.0, lower=None, upper=None):
    mass, jacobian, gravity = _model(arm)
    cost = measure(name, mass, jacobian, gravity, NORMAL, force, arm.torque_limit)
    limits = arm.model.jnt_range
    lower = limits[:, 0] if lower is None else lower
    upper = limits[:, 1] if upper is None else upper
    path, costs = plan(cost, jacobian, q0, lower, upper, longest=10.0)  # the whole swivel
    return path, np.exp(costs)


@pytest.fixture(scope="module")
def planned():
    posture = Arm(ArmParams(z0=40.0, null_space="posture"), DT)
    q0 = posture.start(POSE)
    path, masses = _plan(posture, q0)
    return posture, q0, path, masses


def test_effective_mass_is_mujocos(planned):
    """(R1) from the matrices equals the arm's own (R1) through MuJoCo's factorised M."""
    arm, q0, path, _ = planned
    mass, jacobian, _ = _model(arm)
    for q in (q0, path[len(path) // 2], path[-1]):
        expected = arm.null_task.effective_mass(q)
        assert effective_mass(mass(q), jacobian(q), NORMAL) == pytest.approx(expected, rel=1e-9)


def test_the_swivel_holds_the_tool_and_ends_at_the_arms_own_lightest_elbow(planned):
    """The plan follows the null space (the tool's pose by MuJoCo's kinematics, to 1e-8 in),
    descends all the way, and ends where the arm's min-impact IK (Newton steps with the
    pose corrected every iteration: another algorithm) puts the elbow."""
    arm, q0, path, masses = planned
    p0, R0 = arm.ik.pose(q0)
    for q in [*path[:: max(len(path) // 10, 1)], path[-1]]:
        p, R = arm.ik.pose(q)
        assert np.allclose(p, p0, atol=1e-8) and np.allclose(R, R0, atol=1e-8)
    assert np.all(np.diff(masses) < 0.0)
    light = Arm(ArmParams(z0=40.0, null_space="min-impact"), DT)
    q_light = light.start(POSE)
    expected = light.null_task.effective_mass(q_light)
    assert masses[0] > 2.0 * expected  # a heavy elbow to start from (69.6 kg)
    assert masses[-1] == pytest.approx(expected, rel=2e-3)
    assert (
        len(path) * STEP < 10.0
    )  # it ended at the least, not at its length  # (22.4 kg; a flat minimum,
    # 0.06 % over 0.1 rad of swivel, where the two elbows differ by 0.16 rad at most)
    lower, upper = arm.model.jnt_range[:, 0], arm.model.jnt_range[:, 1]
    assert np.all(path >= lower + LIMIT_MARGIN) and np.all(path <= upper - LIMIT_MARGIN)


def test_the_swivel_stops_at_a_joint_limit_and_at_a_singularity(planned):
    arm, q0, path, masses = planned
    lower, upper = arm.model.jnt_range[:, 0].copy(), arm.model.jnt_range[:, 1].copy()
    mid = path[len(path) // 2]
    moving = int(np.argmax(np.abs(path[-1] - q0)))  # the joint the swivel moves most
    fence = lower.copy(), upper.copy()  # a limit just past the middle of the way
    if path[-1, moving] > q0[moving]:
        fence[1][moving] = mid[moving] + LIMIT_MARGIN
    else:
        fence[0][moving] = mid[moving] - LIMIT_MARGIN
    short, light = _plan(arm, q0, lower=fence[0], upper=fence[1])
    assert len(short) < len(path) and light[-1] > masses[-1]
    assert np.all(short >= fence[0] + LIMIT_MARGIN) and np.all(short <= fence[1] - LIMIT_MARGIN)
    straight = np.zeros(arm.model.nv)  # every joint at 0: the arm stretched out, singular
    alone, _ = _plan(arm, straight)
    assert alone.shape == (1, arm.model.nv)


def test_the_force_margin_is_the_arms_and_its_swivel_ends_at_the_arms_elbow():
    """The force-margin measure from the matrices and the gravity torques equals the arm's
    own (R2) term at any q and force, and its swivel ends on the arm's own force-margin
    elbow's cost (the arm's IK, the force 0 at its start)."""
    arm = Arm(ArmParams(z0=40.0, null_space="force-margin"), DT)
    posture = Arm(ArmParams(z0=40.0, null_space="posture"), DT)
    q0, q_arm = posture.start(POSE), arm.start(POSE)
    mass, jacobian, gravity = _model(arm)
    task = arm.null_task
    for force in (0.0, 45.0):
        task.force = force
        cost = measure("force-margin", mass, jacobian, gravity, NORMAL, force, arm.torque_limit)
        for q in (q0, q_arm):
            assert cost(q) == pytest.approx(task.cost(q), rel=1e-9, abs=1e-12)
    task.force = 0.0
    path, margins = _plan(arm, q0, "force-margin")
    assert len(path) > 10 and np.all(np.diff(margins) < 0.0) and len(path) * STEP < 10.0
    assert np.log(margins[-1]) == pytest.approx(task.cost(q_arm), abs=2e-3)


def test_the_swivel_is_timed_within_its_limits(planned):
    path = planned[2]
    swivel = Swivel(path)
    t = np.arange(0.0, swivel.duration + 0.05, DT)
    q = np.array([swivel.at(x) for x in t])
    assert np.array_equal(q[0], path[0]) and np.allclose(q[-1], path[-1], atol=1e-12)
    speed = np.linalg.norm(np.diff(q, axis=0), axis=1) / DT
    assert speed.max() <= SPEED * 1.001 and speed[:3].max() < 0.01 and speed[-3:].max() < 1e-9
    accel = np.diff(speed) / DT
    assert np.abs(accel).max() <= ACCEL * 1.05
    assert swivel.duration == pytest.approx(swivel.s[-1] / SPEED + SPEED / ACCEL, rel=0.1)
    # stopped at full speed halfway (Ctrl-C): to rest along the path within the same limits
    half = swivel.duration / 2.0
    was, before = swivel.at(half), swivel.at(half - DT)
    assert np.linalg.norm(was - before) / DT == pytest.approx(SPEED, rel=1e-3)
    swivel.brake(half)
    t = np.arange(0.0, swivel.duration + 0.05, DT)
    q = np.array([before, *(swivel.at(x) for x in t)])
    assert np.allclose(q[1], was, atol=1e-12)
    speed = np.linalg.norm(np.diff(q, axis=0), axis=1) / DT
    assert speed[0] == pytest.approx(SPEED, rel=0.01) and speed[-3:].max() < 1e-9
    assert np.abs(np.diff(speed) / DT).max() <= ACCEL * 1.05
    assert swivel.duration < SPEED / ACCEL + 0.5  # a stop, not the rest of the way
    assert np.linalg.norm(q[-1] - path[-1]) > 0.1


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ('robot.null_space="elbow"', "null_space must be 'posture' or 'min-impact'"),
        ("robot.start_joints=[0.0, 7.0]", "start_joints must be joint angles in radians"),
        ("robot.armature=[0.1, -0.1]", r"armature must be inertias >= 0 \(kg m\^2"),
    ],
)
def test_bad_elbow_settings_are_refused(override, message):
    with pytest.raises(ScenarioError, match=message):
        load("franka-impact", [override])


@pytest.mark.parametrize("kind", ["arm", "ur"])
def test_only_the_franka_plans_its_elbow(tmp_path, kind):
    host = [] if kind == "arm" else ["--host", "127.0.0.1"]
    args = ["robot", "franka-impact", "--robot", kind, *host, "--out", str(tmp_path / "r")]
    result = CliRunner().invoke(cli, args)
    assert result.exit_code == 2
    assert "robot.start_joints: only the Franka's elbow" in result.output
    assert ("the UR has six joints" in result.output) == (kind == "ur")
    assert not (tmp_path / "r").exists()
    swivelled = [*args, "--set", "robot.start_joints=[]", "--set", 'robot.null_space="min-impact"']
    result = CliRunner().invoke(cli, swivelled)
    assert result.exit_code == 2 and "robot.null_space: only the Franka's elbow" in result.output
    assert with_values(load("franka-impact"), {"robot.null_space": "min-impact"}).robot


@pytest.mark.parametrize(
    ("raised", "said"),
    [
        (KeyboardInterrupt, "interrupted before the task began: the arm holds where it was"),
        ("error", "error: the robot failed before the task began: moving the elbow: lost"),
    ],
)
def test_a_start_interrupted_or_failed_before_the_task_is_one_line(
    monkeypatch, tmp_path, raised, said
):
    """Ctrl-C or a robot's failure while the elbow swivels (before the task's first
    sample): one line, exit 1, no traceback, nothing recorded."""
    import compliant.cli as command
    from compliant.robot.loop import RobotError

    class Stopped:
        period, meta = 0.001, {}

        def start(self):
            raise (
                KeyboardInterrupt
                if raised is KeyboardInterrupt
                else RobotError("moving the elbow: lost")
            )

        def stop(self):
            raise AssertionError("never started, never stopped")

    monkeypatch.setattr(command, "_robot", lambda *args: Stopped())
    out = tmp_path / "r"
    args = ["robot", "franka-impact", "--robot", "franka", "--host", "127.0.0.1", "--out", str(out)]
    result = CliRunner().invoke(cli, args)
    assert result.exit_code == 1 and said in result.output
    assert result.exception is None or isinstance(result.exception, SystemExit)
    assert not (out / "summary.json").exists()
