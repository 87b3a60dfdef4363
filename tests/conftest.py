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
    """``same_image(made, stored)``: assert that a figure made again shows what the one in
    docs/img shows: the same axes, labels, legend and curves, each curve's data within a
    thousandth of its axes' span (the anatomy both PNGs carry, compliant.report.anatomy),
    whatever font rasteriser drew them. A picture without an anatomy (the arm rendered by
    MuJoCo) must have the same size and, averaged over 16x16-pixel blocks, the same
    colours within 0.05: its scene is there, anti-aliasing aside."""
    import matplotlib.image

    from compliant.report import anatomy

    def check(made, stored) -> None:
        a, b = anatomy.read(made), anatomy.read(stored)
        if b is not None:
            assert a is not None, f"{made} carries no anatomy"
            wrong = anatomy.differences(a, b)
            assert not wrong, f"{stored} differs from what its command makes: {wrong[:5]}"
            return
        x, y = matplotlib.image.imread(made), matplotlib.image.imread(stored)
        assert x.shape == y.shape, f"{stored}: {y.shape}, made {x.shape}: regenerate docs/img"
        h, w = (x.shape[0] // 16) * 16, (x.shape[1] // 16) * 16
        blocks = [z[:h, :w].reshape(h // 16, 16, w // 16, 16, -1).mean(axis=(1, 3)) for z in (x, y)]
        assert np.abs(blocks[0] - blocks[1]).max() < 0.05, f"{stored} differs from its command"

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


@pytest.fixture
def silent_host():
    """``silent_host(port, how)``: a context in which 127.0.0.1:``port`` accepts
    connections and is not a robot: ``"silent"`` never answers (a frozen host),
    ``"close"`` reads what comes and closes, ``"garbage"`` answers something else."""
    import contextlib
    import socket
    import threading

    @contextlib.contextmanager
    def serve(port, how="silent"):
        server = socket.create_server(("127.0.0.1", port))
        held, stop = [], threading.Event()

        def accept():
            server.settimeout(0.1)
            while not stop.is_set():
                with contextlib.suppress(TimeoutError):
                    client = server.accept()[0]
                    if how == "silent":
                        held.append(client)  # held open, never read
                        continue
                    with contextlib.suppress(OSError):
                        client.settimeout(1.0)
                        client.recv(64)
                        if how == "garbage":
                            client.sendall(b"HTTP/1.1 400 Bad Request\r\n\r\n")
                            held.append(client)
                            continue
                    client.close()

        thread = threading.Thread(target=accept, daemon=True)
        thread.start()
        try:
            yield
        finally:
            stop.set()
            thread.join()
            for sock in [*held, server]:
                sock.close()

    return serve
