"""Shared fixtures: the paper's one-axis servo and a runner for short loops."""

from __future__ import annotations

import os
import platform

if platform.system() == "Linux":  # before anything imports MuJoCo: render headless
    os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np
import pytest
from hypothesis import settings

from compliant.models import (
    ForceSensor,
    ForceSensorParams,
    ServoAxis,
    ServoAxisParams,
    Surface,
    SurfaceParams,
)
from compliant.sim import Result, simulate

DT = 1e-3

# The same examples on every run: a property test fails for a reason, not by the draw.
# Under mutation testing (tools/mutation.py), fewer of them: each mutant runs the suite.
settings.register_profile("repeatable", derandomize=True)
settings.register_profile("mutation", derandomize=True, max_examples=25)
settings.load_profile("mutation" if "MUTMUT_DEPENDENCY_DEPTH" in os.environ else "repeatable")


@pytest.fixture(scope="session")
def servo() -> ServoAxisParams:
    """The servo of the paper scenarios: a = 10, b = 25, K_m = 1e4 lb/in."""
    return ServoAxisParams.from_ab(a=10.0, b=25.0, K_m=1.0e4)


@pytest.fixture
def run_loop(servo):
    """``run_loop(compensator, k_en=..., duration=..., F_r=... or F_target=...)``, paper servo."""

    def run(compensator, *, k_en, duration, F_r=None, x_r=0.0, c_e=0.0, F_target=None) -> Result:
        n = round(duration / DT) + 1
        axis = ServoAxis(servo, Surface(SurfaceParams(k_en=k_en, c_e=c_e)), DT)
        F = None if F_r is None else np.full(n, F_r)
        sensor = ForceSensor(ForceSensorParams(), DT)
        return simulate(compensator, axis, sensor, x_r=np.full(n, x_r), F_r=F, F_target=F_target)

    return run


@pytest.fixture(scope="session")
def same_image():
    """``same_image(made, stored)``: assert that two PNG figures show the same pixels (a
    figure regenerated equals the one in docs/img; bytes would hang on the PNG writer)."""
    import matplotlib.image

    def check(made, stored) -> None:
        a, b = matplotlib.image.imread(made), matplotlib.image.imread(stored)
        assert a.shape == b.shape, f"{stored}: {b.shape}, made {a.shape}: regenerate docs/img"
        assert np.abs(a - b).max() < 0.02, f"{stored} differs from what its command makes"

    return check


@pytest.fixture(scope="session")
def rrd_scalars():
    """``rrd_scalars(path, entity)``: the times (ns) and the scalar column of ``entity`` in
    an .rrd, read with Rerun's own chunk reader."""

    def read(path, entity):
        from rerun.chunk import RrdReader

        values, times = [], []
        for chunk in RrdReader(str(path)).store().stream().to_chunks():
            batch = chunk.to_record_batch()
            if batch.schema.metadata.get(b"rerun:entity_path") == entity.encode():
                data = batch.to_pydict()
                values += [v[0] for v in data["Scalars:scalars"]]
                times += [t.value for t in data["time"]]
        return np.array(times), np.array(values)

    return read
