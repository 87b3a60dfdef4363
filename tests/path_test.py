"""The path of a robot scenario: its geometry against closed forms, its jerk-limited motion
against its limits (finite differences of what ruckig gives), the feed-rate override, the
task frame, the strips' transitions; and what a [path] refuses."""

import math

import numpy as np
import pytest

from compliant.models import Surface, SurfaceParams
from compliant.robot.params import RobotParams
from compliant.robot.path import Motion, Path, PathParams, feed, raster
from compliant.scenarios import ScenarioError, load

DT = 0.001
L_PATH = ((0.0, 0.0), (0.1, 0.0), (0.1, 0.05))  # m: 10 cm along x, then 5 cm along y


def test_the_polyline_gives_its_points_and_distances():
    path = Path(L_PATH)
    assert path.length == pytest.approx(0.15)
    np.testing.assert_allclose(path.point(0.05), [0.05, 0.0])
    np.testing.assert_allclose(path.point(0.12), [0.1, 0.02])
    np.testing.assert_allclose(path.point(1.0), [0.1, 0.05])  # clipped to the end
    assert path.lateral(np.array([0.05, 0.003])) == pytest.approx(0.003)
    assert path.lateral(np.array([0.104, 0.03])) == pytest.approx(0.004)
    # beyond the corner: the distance to the corner itself
    assert path.lateral(np.array([0.103, -0.004])) == pytest.approx(0.005)


def profile(p, speed=None, steps=40000):
    motion = Motion(Path(p.waypoints), p, DT)
    s = [0.0]
    for _ in range(steps):
        s.append(motion.step(p.speed if speed is None else speed))
        if motion.done:
            break
    return motion, np.array(s)


def test_the_motion_keeps_its_limits_and_rests_at_each_waypoint():
    p = PathParams(waypoints=L_PATH, speed=0.02, accel=0.1, jerk=2.0)
    motion, s = profile(p)
    assert motion.done and s[-1] == pytest.approx(0.15, abs=1e-12)
    v = np.diff(s) / DT
    a = np.diff(v) / DT
    j = np.diff(a) / DT
    assert v.max() <= 0.02 * (1 + 1e-6) and v.min() >= -1e-9
    assert np.abs(a).max() <= 0.1 * (1 + 1e-3) and np.abs(j).max() <= 2.0 * (1 + 1e-3)
    corner = int(np.argmin(np.abs(s - 0.1)))
    assert np.abs(v[corner - 1 : corner + 1]).max() < 1e-3  # at rest at the corner
    # each segment a jerk-limited S-curve (a^2/j < v: the acceleration limit is reached),
    # to rest: L/v plus the time one speed-up takes, v/a + a/j (closed form), 8.0 s in all
    ramp = 0.02 / 0.1 + 0.1 / 2.0
    assert len(s) * DT == pytest.approx(0.1 / 0.02 + ramp + 0.05 / 0.02 + ramp, abs=0.005)


def test_the_feed_override_slows_the_motion_and_a_halt_stops_it():
    p = PathParams(waypoints=L_PATH, speed=0.02, settle_band=0.05, slow_band=0.3, min_feed=0.2)
    assert feed(0.4, 10.0, p) == 1.0  # 4%: inside the settle band
    assert feed(-1.75, 10.0, p) == pytest.approx(0.6)  # half-way through the band
    assert feed(5.0, 10.0, p) == pytest.approx(0.2)  # never below min_feed
    motion = Motion(Path(L_PATH), p, DT)
    for _ in range(1000):
        motion.step(0.02)
    for _ in range(1000):
        motion.step(0.02 * 0.2)  # a large force error: a fifth of the speed
    assert motion.v == pytest.approx(0.004, rel=1e-6)
    s0, steps = motion.s, 0
    while not motion.done:
        motion.halt()
        steps += 1
    assert motion.v == pytest.approx(0.0, abs=1e-12) and motion.s < 0.1  # stopped, mid-path
    assert motion.s - s0 < 0.004**2 / (2 * 0.1) + 0.004 * (0.1 / 2.0) + 1e-9  # v^2/2a + v a/j
    assert motion.step(0.02) == motion.s  # and stays stopped


def test_the_task_frame_is_turned_by_the_tilt():
    down = RobotParams(normal="-z").frame
    np.testing.assert_allclose(down, np.diag([1.0, -1.0, -1.0]), atol=1e-15)  # half turn on x
    for tilt in ((20.0, 0.0, 0.0), (0.0, 45.0, 0.0), (-30.0, 10.0, 90.0)):
        frame = RobotParams(normal="-z", tilt=tilt).frame
        np.testing.assert_allclose(frame.T @ frame, np.eye(3), atol=1e-12)
        assert np.linalg.det(frame) == pytest.approx(1.0)

    def turn(axis, degrees):  # a right-handed turn about a base axis, written out
        c, s = math.cos(math.radians(degrees)), math.sin(math.radians(degrees))
        i, j = [(1, 2), (2, 0), (0, 1)][axis]
        m = np.eye(3)
        m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
        return m

    tilted = RobotParams(normal="-z", tilt=(-30.0, 10.0, 90.0)).frame
    np.testing.assert_allclose(tilted, turn(2, 90) @ turn(1, 10) @ turn(0, -30) @ down, atol=1e-12)
    n = RobotParams(normal="-z", tilt=(20.0, 0.0, 0.0)).direction
    np.testing.assert_allclose(n, [0.0, math.sin(math.radians(20)), -math.cos(math.radians(20))])
    n = RobotParams(normal="+x", tilt=(0.0, 0.0, 90.0)).direction
    np.testing.assert_allclose(n, [0.0, 1.0, 0.0], atol=1e-15)
    with pytest.raises(ValueError, match=r"RobotParams\.tilt must be three angles"):
        RobotParams(tilt=(20.0, 0.0))


def test_a_strip_edge_of_a_width_is_a_geometric_ramp():
    """The log of the stiffness averaged over the width: at the edge the geometric mean
    of the two materials, log-linear across, each material's own beyond half a width."""
    strips = ((0.03, 0.06, 2e4), (0.06, 1.0, 2e5))
    wide = Surface(SurfaceParams(k_en=2000.0, strips=strips, strip_width=0.01))
    sharp = Surface(SurfaceParams(k_en=2000.0, strips=strips))
    s = np.array([0.0, 0.024, 0.03, 0.0325, 0.036, 0.05, 0.06, 0.2])
    k = wide.stiffness(np.zeros_like(s), s)
    expected = [
        2000.0,
        2000.0,
        math.sqrt(2000.0 * 2e4),
        2e4 * 10**-0.25,
        2e4,
        2e4,
        math.sqrt(2e4 * 2e5),
        2e5,
    ]
    np.testing.assert_allclose(k, expected, rtol=1e-12)
    far = np.array([0.0, 0.02, 0.04, 0.05, 0.07, 0.5])
    np.testing.assert_allclose(
        wide.stiffness(far * 0, far), sharp.stiffness(far * 0, far), rtol=1e-12
    )


def test_bad_paths_are_refused_by_name(tmp_path):
    for bad, said in (
        (dict(waypoints=((0.0, 0.0),)), "two or more"),
        (dict(waypoints=((0.01, 0.0), (0.1, 0.0))), "start at the contact point"),
        (dict(waypoints=((0.0, 0.0), (0.0, 0.0))), "the same point"),
        (dict(waypoints=((0.0, 0.0), (math.nan, 0.0))), "finite"),
        (dict(waypoints=L_PATH, settle_band=0.3, slow_band=0.2), "below slow_band"),
        (dict(waypoints=L_PATH, min_feed=1.5), "min_feed must be at most 1"),
        (dict(waypoints=L_PATH, speed=0.0), r"speed must be > 0"),
    ):
        with pytest.raises(ValueError, match=said):
            PathParams(**bad)
    with pytest.raises(ScenarioError, match=r"path: only a robot scenario"):
        load("uniform", ["path.waypoints=[[0.0, 0.0], [0.1, 0.0]]"])
    with pytest.raises(ScenarioError, match=r"environment\.friction: only the robot"):
        load("uniform", ["environment.friction=0.3"])
    with pytest.raises(ScenarioError, match=r"path: PathParams\.speed must be > 0"):
        load("ur-wipe", ["path.speed=-1.0"])


def test_the_cosine_profile_is_the_papers_trajectory_on_each_segment():
    """profile = "cosine": s(t) = s0 + L (1 - cos(pi t / T)) / 2 with T = pi L / (2 speed)
    on each segment, at rest at each waypoint, its peak speed the path's speed."""
    p = PathParams(waypoints=L_PATH, speed=0.02, profile="cosine")
    motion, s = profile(p)
    assert motion.done and s[-1] == pytest.approx(0.15, abs=1e-15)
    T1, T2 = math.pi * 0.1 / (2 * 0.02), math.pi * 0.05 / (2 * 0.02)
    n1, n2 = math.ceil(T1 / DT), math.ceil(T2 / DT)
    assert len(s) == n1 + n2 + 1
    t1 = np.arange(n1 + 1) * DT
    np.testing.assert_allclose(
        s[: n1 + 1][:-1], (0.05 * (1 - np.cos(np.pi * t1 / T1)))[:-1], atol=1e-12
    )
    t2 = np.arange(1, n2 + 1) * DT
    np.testing.assert_allclose(
        s[n1 + 1 : -1], (0.1 + 0.025 * (1 - np.cos(np.pi * t2 / T2)))[:-1], atol=1e-12
    )
    v = np.diff(s) / DT
    assert v.max() == pytest.approx(0.02, rel=1e-4)
    assert abs(v[n1 - 1]) < 1e-4 and abs(v[n1]) < 1e-4  # at rest at the corner


def test_the_cosine_profile_slows_with_the_feed_and_halts_within_the_limits():
    p = PathParams(waypoints=L_PATH, speed=0.02, accel=0.1, jerk=2.0, profile="cosine")
    _, s_full = profile(p)
    _, s_half = profile(p, speed=0.01)  # a feed of 1/2: the phase at half its rate
    assert len(s_half) - 1 == pytest.approx(2 * (len(s_full) - 1), abs=2)
    motion = Motion(Path(L_PATH), p, DT)
    for _ in range(2000):
        motion.step(0.02)
    v0 = motion.v
    assert 0.01 < v0 < 0.02
    s = [motion.s]
    while not motion.done:
        s.append(motion.halt())
    v = np.diff(s) / DT
    assert motion.v == pytest.approx(0.0, abs=1e-12) and motion.s < 0.1  # stopped, mid-path
    assert abs(v[-1]) < 1e-6
    assert np.abs(np.diff(v) / DT).max() <= 0.1 * (1 + 1e-3)  # braked within accel


def test_an_unknown_profile_is_refused():
    with pytest.raises(ValueError, match="profile must be 'jerk' or 'cosine'"):
        PathParams(waypoints=L_PATH, profile="linear")


def test_an_arc_is_the_circle_through_its_waypoints():
    """A quarter circle counterclockwise from (0, 0) to (0.1, 0.1): centre (0, 0.1),
    radius 0.1 m, length pi/20, its midpoint at 45 degrees (closed forms)."""
    path = Path(((0.0, 0.0), (0.1, 0.1)), (90.0,))
    assert path.length == pytest.approx(0.1 * math.pi / 2)
    assert path.radius == [pytest.approx(0.1)]
    c = math.cos(math.pi / 4)
    np.testing.assert_allclose(path.point(path.length / 2), [0.1 * c, 0.1 - 0.1 * c])
    np.testing.assert_allclose(path.point(path.length), [0.1, 0.1], atol=1e-15)
    assert path.lateral(np.array([0.0, 0.1])) == pytest.approx(0.1)  # the centre: R away
    assert path.lateral(np.array([0.1 * c * 1.02, 0.1 - 0.1 * c * 1.02])) == pytest.approx(
        0.002, rel=1e-6
    )  # 2 % of R outside, at 45 degrees
    assert path.lateral(np.array([0.0, -0.003])) == pytest.approx(0.003)  # before its start
    clockwise = Path(((0.0, 0.0), (0.1, 0.1)), (-90.0,))  # the other side: centre (0.1, 0)
    np.testing.assert_allclose(clockwise.point(clockwise.length / 2), [0.1 - 0.1 * c, 0.1 * c])
    # more than a half circle: 270 degrees through the same chord, radius c_len / (2 sin 135)
    big = Path(((0.0, 0.0), (0.1, 0.0)), (270.0,))
    R = 0.1 / (2 * math.sin(math.radians(135)))
    assert big.length == pytest.approx(R * 1.5 * math.pi)
    assert min(big.lateral(big.point(x)) for x in np.linspace(0, big.length, 7)) < 1e-12


def test_the_motion_runs_through_a_tangent_arc_and_rests_at_a_corner():
    # a line, a tangent half circle back, then a corner (a right angle) into a line
    points = ((0.0, 0.0), (0.05, 0.0), (0.05, 0.02), (0.05, 0.04))
    path = Path(points, (0.0, 180.0, 0.0))
    assert path.stops == [pytest.approx(0.05 + math.pi * 0.01), pytest.approx(path.length)]
    p = PathParams(waypoints=points, turns=(0.0, 180.0, 0.0), speed=0.01)
    motion = Motion(path, p, DT)
    s = [0.0]
    while not motion.done:
        s.append(motion.step(p.speed))
    s = np.array(s)
    v = np.diff(s) / DT
    into_arc = int(np.argmin(np.abs(s - 0.05)))
    assert v[into_arc] == pytest.approx(0.01)  # at full speed into the arc
    corner = int(np.argmin(np.abs(s - path.stops[0])))
    assert np.abs(v[corner - 1 : corner + 1]).max() < 1e-3  # at rest at the corner
    assert np.abs(np.diff(v) / DT).max() <= p.accel * (1 + 1e-3)


def test_a_raster_is_its_passes_joined_by_half_circles():
    points, turns = raster(0.1, 0.02, 3)
    assert points == ((0.0, 0.0), (0.1, 0.0), (0.1, 0.02), (0.0, 0.02), (0.0, 0.04), (0.1, 0.04))
    assert turns == (0.0, 180.0, 0.0, -180.0, 0.0)
    p = PathParams(raster=(0.1, 0.02, 3), speed=0.01)
    path = Path(p.waypoints, p.turns)
    assert path.length == pytest.approx(3 * 0.1 + 2 * math.pi * 0.01)
    assert path.stops == [pytest.approx(path.length)]  # no rest until the end
    np.testing.assert_allclose(path.point(0.1 + math.pi * 0.005), [0.11, 0.01])  # the turn's apex
    np.testing.assert_allclose(path.point(0.2 + math.pi * 0.015), [-0.01, 0.03])


@pytest.mark.parametrize(
    "kw, message",
    [
        (dict(waypoints=L_PATH, turns=(90.0,)), "one angle per segment"),
        (dict(waypoints=L_PATH, turns=(0.0, 360.0)), "within"),
        (dict(waypoints=((0.0, 0.0), (0.01, 0.0)), turns=(180.0,), speed=0.05), "centripetal"),
        (dict(raster=(0.1, 0.02, 3), waypoints=L_PATH), "not both"),
        (dict(raster=(0.1, 0.02)), r"\[length, pitch, passes\]"),
        (dict(raster=(0.1, 0.0, 3)), "length and pitch must be > 0"),
        (dict(raster=(0.1, 0.02, 2.5)), "whole number"),
        (dict(raster=(0.1, 0.02, 1e9)), "from 1 to 1000"),
    ],
)
def test_bad_arcs_and_rasters_are_refused_by_name(kw, message):
    with pytest.raises(ValueError, match=message):
        PathParams(**kw)
