"""An offscreen picture of the arm on the surface (MuJoCo's renderer; EGL on a headless box)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["RenderUnavailableError", "render_arm"]


class RenderUnavailableError(RuntimeError):
    """No OpenGL context could be made here (no EGL, OSMesa or display)."""


def render_arm(arm: object, path: str | Path, *, width: int = 800, height: int = 600) -> Path:
    """Render ``arm`` (a :class:`compliant.arm.Arm`, as it stands) to a PNG at ``path``.

    MuJoCo's GL back-end is the one ``MUJOCO_GL`` named when MuJoCo was imported
    (:mod:`compliant.arm` sets ``egl`` on Linux unless told otherwise). Raises
    :class:`RenderUnavailableError` with the reason when no GL context can be made.
    """
    import matplotlib.pyplot as plt
    import mujoco

    m, d = arm.model, arm.data  # type: ignore[attr-defined]
    mujoco.mj_forward(m, d)
    try:
        renderer = mujoco.Renderer(m, height, width)
    except Exception as exc:  # the GL back-ends raise several types
        raise RenderUnavailableError(f"no OpenGL context for MuJoCo ({exc})") from None
    camera = mujoco.MjvCamera()
    camera.lookat[:] = d.site_xpos[arm.tip] + np.array([0.0, -0.55, -0.25])  # type: ignore[attr-defined]
    camera.distance, camera.azimuth, camera.elevation = 3.4, 140.0, -18.0
    try:
        renderer.update_scene(d, camera)
        image = renderer.render()
    finally:
        renderer.close()
    path = Path(path)
    plt.imsave(path, image)
    return path
