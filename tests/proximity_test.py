"""Proximity control with virtual forces (Section 3): sensor, world model, both tasks."""

import numpy as np
import pytest

from compliant.control import PID, AdaptivePI, Lag, LagParams, PIDParams
from compliant.control.shaping import CollisionAvoidance
from compliant.models import (
    ProximitySensor,
    ProximitySensorParams,
    VirtualSurface,
    VirtualSurfaceParams,
)
from compliant.scenarios import load, run


def test_sensor_characteristic_6():
    s = ProximitySensor(ProximitySensorParams())
    assert s.params.k_s == pytest.approx(16 / 340)  # 0.047 mA/mm
    for d, current, volts in ((520.0, 4.0, 1.0), (350.0, 12.0, 3.0), (180.0, 20.0, 5.0)):
        r = s.read(d)
        assert (
            r.in_range and r.current == pytest.approx(current) and r.voltage == pytest.approx(volts)
        )
        assert r.distance == pytest.approx(d)
        assert s.distance_of(current) == pytest.approx(d)


@pytest.mark.parametrize(("d", "current"), [(600.0, 4.0), (1e4, 4.0), (100.0, 20.0), (0.0, 20.0)])
def test_outside_the_range_the_sensor_saturates_and_says_so(d, current):
    r = ProximitySensor(ProximitySensorParams(noise_std=0.1)).read(d)
    assert not r.in_range and r.distance is None and r.current == current
    with pytest.raises(ValueError, match="outside the linear range"):
        ProximitySensor(ProximitySensorParams()).distance_of(25.0)


def test_sensor_noise_is_seeded():
    a = ProximitySensor(ProximitySensorParams(noise_std=0.05, seed=3))
    b = ProximitySensor(ProximitySensorParams(noise_std=0.05, seed=3))
    ra = [a.read(300.0).current for _ in range(2000)]
    assert ra == [b.read(300.0).current for _ in range(2000)]
    assert np.std(ra) == pytest.approx(0.05, rel=0.1)


@pytest.mark.parametrize(
    ("params", "point", "clearance"),
    [
        (dict(shape="plane", center=(0, 5, 0), normal=(0, -1, 0)), (1, 2, 3), 3.0),
        (dict(shape="sphere", center=(0, 5, 0), radius=2.0), (0, 0, 0), 3.0),
        (dict(shape="sphere", center=(0, 5, 0), radius=2.0), (3, 5, 4), 3.0),
        (dict(shape="box", center=(0, 5, 0), half=(1, 1, 1)), (0, 1, 0), 3.0),
        (dict(shape="box", center=(0, 5, 0), half=(1, 1, 1)), (3, 8, 0), np.sqrt(8.0)),
        (dict(shape="box", center=(0, 5, 0), half=(1, 1, 1)), (0, 4.5, 0), -0.5),
        (dict(shape="capsule", center=(0, 5, 0), half=(2, 0, 0), radius=1.0), (4, 5, 0), 1.0),
        (dict(shape="capsule", center=(0, 5, 0), half=(2, 0, 0), radius=1.0), (1, 2, 0), 2.0),
    ],
)
def test_clearance_of_each_shape(params, point, clearance):
    s = VirtualSurface(VirtualSurfaceParams(**params))
    assert s.clearance(np.array(point, float), s.center)[0] == pytest.approx(clearance)


def test_fictitious_force_7_and_motion():
    s = VirtualSurface(
        VirtualSurfaceParams(
            shape="sphere",
            center=(0, 5, 0),
            radius=2.0,
            k_w=10.0,
            margin=2.0,
            motion=((1.0, 0, 0, 0), (2.0, 0, -2.0, 0)),
        )
    )
    F, clearance = s.force(np.zeros(3), 0.0)
    assert clearance == pytest.approx(3.0) and np.all(F == 0)  # beyond the margin: none
    F, clearance = s.force(np.zeros(3), 1.5)  # the object has come 1 in closer
    assert clearance == pytest.approx(2.0) and np.all(F == 0)
    F, clearance = s.force(np.zeros(3), 5.0)  # 2 in closer, held
    assert clearance == pytest.approx(1.0)
    np.testing.assert_allclose(F, [0.0, -10.0 * (2.0 - 1.0), 0.0])  # k_w (margin - clearance)


def test_collision_avoidance_error_8():
    inner = PID(PIDParams(dt=1e-3, k_p=0.5, k_i=0.0))
    c = CollisionAvoidance(inner, F_T=5.0)
    assert c.step(4.9) == 0.0  # F_v <= F_T: no error
    assert c.step(8.0) == pytest.approx(0.5 * (5.0 - 8.0))  # beyond: e = F_T - F_v
    assert c.state is inner.state  # the same compensator, no second copy of its code
    with pytest.raises(ValueError, match="admittance compensator"):
        CollisionAvoidance(Lag(LagParams(1e-3, 0.05, 1.0)), F_T=5.0)


@pytest.fixture(scope="module")
def runs():
    names = ("proximity-follow", "proximity-follow-arm", "proximity-avoid", "proximity-avoid-arm")
    return {name: (load(name), run(load(name))) for name in names}


@pytest.mark.parametrize("name", ["proximity-follow", "proximity-follow-arm"])
def test_follow_holds_the_distance(runs, name):
    scenario, r = runs[name]
    second_half = r.t >= r.t[-1] / 2
    error = (r["distance"] - r["distance_target"])[second_half]
    assert np.sqrt(np.mean(error**2)) <= 0.02 * scenario.proximity.distance_target
    assert np.all(r["in_range"] == 1.0)  # the sensor never left its linear range
    travelled = r["s"][-1] - r["s"][0]
    assert travelled == pytest.approx(10.0, abs=0.05)


@pytest.mark.parametrize("name", ["proximity-avoid", "proximity-avoid-arm"])
def test_avoid_gives_way_and_comes_back(runs, name):
    scenario, r = runs[name]
    prox = scenario.proximity
    assert np.min(r["clearance"]) > 0.0  # never reaches the object
    assert np.max(r["F_v"]) <= 1.2 * prox.F_T  # F_v exceeds F_T by at most 20%
    assert np.min(r["x"] - r["x_r"]) < -0.5  # it did give way
    # the object has left once its fictitious surface no longer reaches the reference
    surface = VirtualSurface(prox.object)
    z = scenario.arm.z0 if scenario.arm is not None else 0.0
    reach = (
        np.array([surface.force(np.array([0.0, scenario.reference.x_r, z]), t)[1] for t in r.t])
        < prox.object.margin
    )
    t_left = r.t[np.flatnonzero(reach)[-1] + 1]
    away = (r.t > t_left + 1.0) & (np.abs(r["x"] - r["x_r"]) > 0.02)
    assert not away.any()  # back within 0.02 in of the reference within 1 s


def test_a_blind_start_is_handled_the_defined_way():
    """Starting beyond the range the sensor reads 4 mA ("far"): the loop closes in, the
    reading comes back into range, and the distance settles on the target."""
    scenario = load(
        "proximity-follow",
        ["reference.x0=-23.0", "reference.x_r=-23.0", "reference.s_travel=0.0", "duration=8.0"],
    )
    r = run(scenario)
    assert r["in_range"][0] == 0.0 and r["F_v"][0] == 4.0
    acquired = np.flatnonzero(r["in_range"] == 1.0)[0]
    assert np.all(r["in_range"][acquired:] == 1.0)  # once acquired, it stays in range
    assert abs(r.at("distance", 8.0) - 350.0) < 2.0


def test_the_admittance_compensators_serve_proximity_unchanged(runs):
    scenario, r = runs["proximity-follow"]
    assert scenario.controller_type == "adaptive-pi"
    pi = AdaptivePI(scenario.controller)
    np.testing.assert_array_equal(
        [pi.step(F_r, F) for F_r, F in zip(r["F_r"], r["F_v"], strict=True)], r["x_f"]
    )
