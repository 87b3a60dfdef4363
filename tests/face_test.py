"""The flat tool face (compliant.models.face) against closed forms and an independent
integral, and the selection's moments on the arm model: a flat tool on a plane that is
not where the task frame says turns until it lies on it, and wipes (issue 25)."""

import math

import numpy as np
import pytest
from scipy import integrate
from scipy.spatial.transform import Rotation

from compliant.models.face import Face
from compliant.scenarios import ScenarioError, load

from .wipe_test import wipe

R_FACE = 0.02  # m
K = 2000.0  # N/m


def test_full_contact_gives_the_point_force_and_the_discs_rotational_stiffness():
    """(C1) and (C2) in full contact: ``F = k d`` whatever the tilt, and the restoring
    moment ``-k r^2/4 sin(theta) cos(theta)`` about the tilt's axis (the depth along the
    plane's normal of a face turned by theta is ``d + rho sin(theta)``), to rounding."""
    face, n = Face(R_FACE), np.array([0.0, 0.0, 1.0])
    for axis in (np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])):
        for theta in (0.0, 0.01, -0.05):
            R = Rotation.from_rotvec(theta * axis).as_matrix()
            F, M = face.press(0.005, R, n, K)
            assert pytest.approx(K * 0.005, rel=1e-12) == F
            expected = -K * R_FACE**2 / 4 * math.sin(theta) * math.cos(theta) * axis
            np.testing.assert_allclose(M, expected, atol=1e-15)


def test_an_edge_contact_matches_the_integral_over_the_part_below_the_plane():
    """A face tilted 10 degrees with its centre 1 mm deep: r sin(theta) = 3.5 mm, so a
    third of it lifts off; (C1), (C2) against scipy's double integral over the disc in
    polar coordinates (an independent computation), within 1 %."""
    face, n, theta, depth = Face(R_FACE), np.array([0.0, 0.0, 1.0]), math.radians(10.0), 1e-3
    R = Rotation.from_rotvec([theta, 0.0, 0.0]).as_matrix()
    F, M = face.press(depth, R, n, K)
    area = math.pi * R_FACE**2

    def below(rho, phi):  # the depth of the face's point (rho, phi): its y turned by theta
        return max(depth + rho * math.sin(phi) * math.sin(theta), 0.0)

    F_ref = K / area * integrate.dblquad(lambda r, p: below(r, p) * r, 0, 2 * math.pi, 0, R_FACE)[0]
    # the moment about x of the pushes -n at (rho cos phi, rho sin phi cos theta, ...)
    M_ref = (
        -K
        / area
        * integrate.dblquad(
            lambda r, p: below(r, p) * r * math.sin(p) * math.cos(theta) * r,
            0,
            2 * math.pi,
            0,
            R_FACE,
        )[0]
    )
    assert pytest.approx(F_ref, rel=0.01) == F
    assert M[0] == pytest.approx(M_ref, rel=0.01)
    assert abs(M[1]) < 1e-12 * abs(M[0]) and M[2] == 0.0
    assert K * depth < F  # the lifted part pulls nothing: more than the linear extension


def test_a_face_above_the_plane_touches_nothing():
    assert Face(R_FACE).press(-1e-3, np.eye(3), np.array([0.0, 0.0, 1.0]), K) == (
        0.0,
        pytest.approx(np.zeros(3)),
    )


def aligned(frame, z0, plane_normal):
    """The turn (rad about the task frame's t1, t2: a rotation vector in the tangent
    plane, as the loop commands) that takes the tool's axis ``z0`` onto ``plane_normal``:
    where their cross product has no component in the tangent plane."""
    from scipy.optimize import fsolve

    def miss(angles):
        R = Rotation.from_rotvec(frame[:, :2] @ angles).as_matrix()
        return frame[:, :2].T @ np.cross(R @ z0, plane_normal)

    return fsolve(miss, np.zeros(2), xtol=1e-12)


@pytest.fixture(scope="module")
def flat():
    return wipe("wipe-flat-arm")


def test_a_flat_tool_turns_onto_the_surface_and_wipes(flat):
    """wipe-flat-arm: the plane 3 degrees off the task frame about both tangent axes; the
    moments held at zero turn the tool until its face lies on it (the turn that takes the
    tool's axis onto the plane's normal, solved here from the geometry, within 0.05
    degrees), the moments are then near zero, and the wipe meets issue 25's figures."""
    scenario, _, r = flat
    m = r.meta
    assert m["ending"] == "completed" and m["faults"] == []
    assert m["path_done"] == 1.0 and m["force_in_band"] >= 0.8
    assert m["F_n_peak"] <= 25.0 and m["d_lat_max"] <= 1e-3
    frame = scenario.robot.frame
    turn = Rotation.from_rotvec(np.radians(frame[:, :2] @ np.array(scenario.surface.misalign)))
    expected = aligned(frame, frame[:, 2], turn.apply(frame[:, 2]))
    np.testing.assert_allclose(m["theta_t_final"], expected, atol=math.radians(0.05))
    c = r.columns
    dwell = (c["phase"] == 2) & (c["t"] >= m["dwell_from"])
    assert np.abs(c["M_t1"][dwell]).max() < 0.01 and np.abs(c["M_t2"][dwell]).max() < 0.01


def test_held_rotations_leave_the_tool_on_its_edge():
    """The same surface with the rotations held: the tool does not turn, and the wrist
    reads the face's restoring moment, k r^2/4 theta (full contact on the softest strip,
    the force settled before the path) within 10 %, about each tangent axis with the sign
    that turns the tool back."""
    held = 'robot.selection=["path", "path", "force", "hold", "hold", "hold"]'
    scenario, _, r = wipe("wipe-flat-arm", held, "path.waypoints=[[0.0, 0.0], [0.01, 0.0]]")
    c = r.columns
    assert np.abs(c["theta_t1"]).max() < math.radians(0.05)
    rest = (c["phase"] == 2) & (c["s"] == 0)  # its last sample: settled at 10 N, in full contact
    k_rot = K * R_FACE**2 / 4
    tilt = np.radians(scenario.surface.misalign)
    # the tool applies +k_rot (tilt of the plane from the tool) about each axis
    np.testing.assert_allclose(c["M_t1"][rest][-1], -k_rot * tilt[0], rtol=0.1)
    np.testing.assert_allclose(c["M_t2"][rest][-1], -k_rot * tilt[1], rtol=0.1)


@pytest.mark.parametrize(
    ("sets", "message"),
    [
        (
            ['robot.selection=["path", "path", "force", "hold", "hold", "force"]'],
            "rz may be 'hold'",
        ),
        (
            ['robot.selection=["force", "path", "force", "hold", "hold", "hold"]'],
            "x may be 'path' or 'hold'",
        ),
        (['robot.selection=["path", "path", "force"]'], "a mode for each of x, y, z, rx, ry, rz"),
        (
            ['robot.selection=["hold", "path", "force", "force", "force", "hold"]'],
            "along the task frame's x",
        ),
        (['moment.controller={type="lag", k_d=0.05, k_s=1.0}'], "compliance control"),
        (["moment.supervisor.F_stop=inf"], "moment.supervisor.F_stop"),
        (["moment.omega_f=0.0"], "moment.omega_f"),
        (["moment.k_i=1.0"], "moment.k_i: unknown key"),
        (["environment.misalign=[90.0, 0.0]"], "turns the plane by 90 degrees"),
        (["environment.misalign=[89.0, 89.0]"], "turns the plane by 126 degrees"),
        (["moment.supervisor.contact_force=0.005"], "moment.supervisor.contact_force"),
        (["moment.supervisor.tare_samples=100"], "moment.supervisor.tare_samples"),
        (['moment.controller={type="lag"}'], "compliance control"),
    ],
)
def test_a_selection_the_contact_cannot_serve_is_refused_in_one_line(sets, message):
    with pytest.raises(ScenarioError, match=message) as caught:
        load("wipe-flat-arm", sets)
    assert "\n" not in str(caught.value)


def test_moments_without_a_moment_loop_and_a_misaligned_one_axis_plant_are_refused():
    with pytest.raises(ScenarioError, match=r"add a \[moment\]"):
        load("wipe-arm", ['robot.selection=["path", "path", "force", "force", "hold", "hold"]'])
    with pytest.raises(ScenarioError, match=r"environment\.misalign: only the robot"):
        load("paper-6.1", ["environment.misalign=[1.0, 0.0]"])


def test_compliant_run_says_how_far_the_tool_turned_and_draws_the_moments(tmp_path):
    """``compliant run`` on wipe-flat-arm prints the tool's turn and the largest moment,
    and its figure has the moments' panel (four rows of axes)."""
    import subprocess
    import sys

    from matplotlib.pyplot import imread

    command = [sys.executable, "-m", "compliant.cli", "run", "wipe-flat-arm"]
    short = ["--set", "path.waypoints=[[0.0, 0.0], [0.01, 0.0]]", "--out", str(tmp_path)]
    done = subprocess.run([*command, *short], capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr
    line = next(x for x in done.stdout.splitlines() if x.startswith("moments:"))
    turned = [float(v) for v in line.split("(")[1].split(")")[0].split(",")]
    np.testing.assert_allclose(turned, [3.0, -3.0], atol=0.6)  # within the settle band
    height, width = imread(tmp_path / "wipe.png").shape[:2]
    assert height > 1.1 * width  # four panels (three are wider than tall: 0.9)


def test_a_simulator_refuses_moments_its_point_tool_cannot_give():
    """A moment selected on the simulators' point tool (radius 0) is refused in one line
    before anything runs: the wrist would only read the tool's own inertia."""
    from compliant.robot.arm_robot import ArmRobot

    with pytest.raises(ValueError, match=r"tool\.radius: the simulators' tool is a point"):
        ArmRobot(load("wipe-flat-arm", ["tool.radius=0.0"]))
