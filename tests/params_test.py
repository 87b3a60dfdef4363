"""Every parameter class refuses non-finite values, wrong signs and dt <= 0, naming the field."""

import math
from dataclasses import fields

import pytest

from compliant.arm import ArmParams
from compliant.control import (
    AdaptivePIDParams,
    AdaptivePIDVelocityParams,
    AdaptivePIParams,
    EstimatorParams,
    ImpedanceParams,
    LagFeedforwardParams,
    LagParams,
    MRACParams,
    PIDParams,
    StabilityBetaParams,
    SupervisorParams,
    UniformParams,
)
from compliant.control.registry import COMPENSATORS
from compliant.models import (
    FaultParams,
    ForceSensorParams,
    ProfileParams,
    ProximitySensorParams,
    ServoAxisParams,
    SurfaceParams,
    VirtualSurfaceParams,
)
from compliant.robot.params import RobotParams, ToolParams
from compliant.robot.path import PathParams


# class, valid keyword arguments, fields that must be > 0, fields that must be >= 0
def example(name):
    return {"dt": 1e-3, **COMPENSATORS[name].example}


CASES = [
    (PIDParams, example("pid"), {"dt", "omega_f"}, {"k_p", "k_i", "k_d"}),
    (AdaptivePIParams, example("adaptive-pi"), {"dt", "k_i"}, {"k_p0", "alpha"}),
    (
        AdaptivePIDParams,
        example("adaptive-pid"),
        {"dt", "zeta", "omega", "omega_f"},
        {"alpha1", "alpha2", "beta1", "beta2", "gamma1", "gamma2"},
    ),
    (
        AdaptivePIDVelocityParams,
        example("adaptive-pid-velocity"),
        {"dt", "w_p", "w_v"},
        {"alpha1", "alpha2", "beta1", "beta2", "lambda1", "lambda2", "sigma1", "sigma2", "sigma3"},
    ),
    (LagParams, example("lag"), {"dt"}, {"k_d", "k_s"}),
    (LagFeedforwardParams, example("lag-feedforward"), {"dt", "k_d"}, {"k_s"}),
    (ImpedanceParams, example("impedance"), {"dt", "m"}, {"d", "k"}),
    (StabilityBetaParams, example("stability-beta"), {"dt", "k_d", "tau"}, {"k_s", "gamma"}),
    (
        MRACParams,
        example("mrac"),
        {"dt", "tau_m", "k_m", "k_d", "omega_f"},
        {"k_s", "gamma1", "gamma2", "lambda1", "lambda2", "sigma1", "sigma2"},
    ),
    (ServoAxisParams, dict(J_m=400.0, B_m=4000.0, K_m=1e4), {"J_m", "K_m"}, {"B_m"}),
    (
        SurfaceParams,
        dict(x_e=0.0, k_en=100.0, c_e=10.0),
        {"k_en", "k_sn"},
        {"c_e", "strip_width", "friction"},
    ),
    (
        ForceSensorParams,
        dict(noise_std=0.1, bias=0.2, omega_c=100.0),
        set(),
        {"noise_std", "omega_c"},
    ),
    (
        SupervisorParams,
        dict(x_f_max=1.0, rate_max=2.0, accel_max=200.0, F_stop=20.0, approach_speed=0.02),
        {"x_f_max", "rate_max", "accel_max", "F_stop", "retract_speed", "approach_speed"},
        {"contact_force", "F_stop_lead"},
    ),
    (FaultParams, dict(drop_rate=0.01, drift=0.1), set(), {"drop_rate"}),
    (
        ArmParams,
        dict(normal_a=10.0, normal_b=25.0),
        {"omega", "zeta", "joint_speed", "physics_dt", "ik_damping"},
        {"null_gain", "normal_a", "normal_b"},
    ),
    (ProximitySensorParams, dict(noise_std=0.1), {"d_near", "resistor"}, {"noise_std"}),
    (ProfileParams, dict(amplitude=0.5), {"wavelength"}, {"amplitude"}),
    (VirtualSurfaceParams, dict(radius=2.0), {"k_w", "margin"}, {"radius"}),
    (
        EstimatorParams,
        dict(lam=0.99),
        {"lam", "P0", "k_e0", "x_min", "reset_ratio"},
        {"c_e0", "F_min"},
    ),
    (
        UniformParams,
        example("uniform"),
        {"dt", "K_m", "k_min", "k_max", "tau", "memory", "x_min", "reset_ratio"},
        {"kappa", "sigmas", "F_min"},
    ),
    (
        PathParams,
        dict(waypoints=((0.0, 0.0), (0.1, 0.0))),
        {"speed", "accel", "jerk", "settle_band", "slow_band", "min_feed", "max_lateral"},
        {"settle_time"},
    ),
    (
        RobotParams,
        dict(normal="-z"),
        {
            "tare_max",
            "approach_speed",
            "contact_force",
            "approach_max",
            "retract_speed",
            "late_period",
            "max_gap",
        },
        {"tare_time", "retract"},
    ),
    (ToolParams, {}, set(), {"mass"}),
]

IDS = [case[0].__name__ for case in CASES]


def float_fields(cls):
    return [f.name for f in fields(cls) if f.type in ("float", float)]


@pytest.mark.parametrize(("cls", "valid", "positive", "nonnegative"), CASES, ids=IDS)
def test_valid_values_construct(cls, valid, positive, nonnegative):
    cls(**valid)


@pytest.mark.parametrize(("cls", "valid", "positive", "nonnegative"), CASES, ids=IDS)
def test_non_finite_values_are_refused_by_name(cls, valid, positive, nonnegative):
    for name in float_fields(cls):
        may_be_infinite = (
            "k_sn",
            "jump_time",
            "x_f_max",
            "rate_max",
            "accel_max",
            "F_stop",
            "approach_speed",
            "reset_ratio",
            "max_lateral",
        )
        bad = [math.nan] if name in may_be_infinite else [math.nan, math.inf, -math.inf]
        for value in bad:
            with pytest.raises(ValueError, match=rf"{cls.__name__}\.{name} must be finite"):
                cls(**{**valid, name: value})


@pytest.mark.parametrize(("cls", "valid", "positive", "nonnegative"), CASES, ids=IDS)
def test_wrong_signs_are_refused_by_name(cls, valid, positive, nonnegative):
    for name in positive:
        for value in (0.0, -1.0):
            with pytest.raises(ValueError, match=rf"{cls.__name__}\.{name} must be > 0"):
                cls(**{**valid, name: value})
    for name in nonnegative:
        with pytest.raises(ValueError, match=rf"{cls.__name__}\.{name} must be >= 0"):
            cls(**{**valid, name: -1e-9})


@pytest.mark.parametrize(("cls", "valid", "positive", "nonnegative"), CASES, ids=IDS)
def test_non_numbers_are_refused_by_name(cls, valid, positive, nonnegative):
    for name in float_fields(cls):
        with pytest.raises(TypeError, match=rf"{cls.__name__}\.{name} must be a number"):
            cls(**{**valid, name: "1.0"})


def test_every_parameter_class_of_the_library_is_in_the_table():
    """Not only this file's own table: every frozen *Params class the package exports."""
    import importlib

    exported = set()
    for module in (
        "compliant.control",
        "compliant.models",
        "compliant.arm",
        "compliant.robot.params",
        "compliant.robot.path",
    ):
        for name in importlib.import_module(module).__all__:
            if name.endswith("Params"):
                exported.add(getattr(importlib.import_module(module), name))
    assert exported == {case[0] for case in CASES}


def test_every_control_params_class_requires_dt_positive():
    for cls, valid, positive, _ in CASES:
        if "dt" in valid:
            assert "dt" in positive, cls


def test_options_that_are_not_numbers():
    base = CASES[2][1]
    with pytest.raises(ValueError, match=r"AdaptivePIDParams\.error"):
        AdaptivePIDParams(**base, error="printed")
    with pytest.raises(ValueError, match=r"AdaptivePIDParams\.Q"):
        AdaptivePIDParams(**base, Q=(1.0, -1.0))
    with pytest.raises(ValueError, match=r"w_p and w_d"):
        AdaptivePIDParams(**base, w_p=0.1)
    with pytest.raises(ValueError, match=r"MRACParams\.alpha_form"):
        MRACParams(**CASES[8][1], alpha_form="sampled")
    with pytest.raises(ValueError, match=r"LagParams\.k_d and k_s"):
        LagParams(dt=1e-3, k_d=0.0, k_s=0.0)
    with pytest.raises(ValueError, match=r"SurfaceParams\.changes\[0\]"):
        SurfaceParams(changes=((2.5, -1.0),))
    with pytest.raises(ValueError, match=r"SurfaceParams\.strips\[0\]"):
        SurfaceParams(strips=((1.0, 0.0, 25.0),))
    with pytest.raises(ValueError, match=r"ForceSensorParams\.seed"):
        ForceSensorParams(seed=-1)
    with pytest.raises(ValueError, match=r"ServoAxisParams\.b"):
        ServoAxisParams.from_ab(a=10.0, b=0.0, K_m=1e4)
