"""Offscreen OpenGL: choosing a GL backend that works here, and a renderer of one model.

Rendering needs no GPU and no display: the GL backend is picked by `choose_gl_backend`
(``MUJOCO_GL`` when set, else the first of EGL and OSMesa that creates a context in a child
process; Mesa's software driver serves both).
"""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Callable

import mujoco
import numpy as np

BACKGROUND = np.array([226, 233, 240], np.uint8)
_GL_BACKENDS = ("egl", "osmesa")
_PROBE = ("import mujoco; c = mujoco.GLContext(16, 16); c.make_current(); "
          "mujoco.MjrContext(mujoco.MjModel.from_xml_string('<mujoco/>'), mujoco.mjtFontScale.mjFONTSCALE_100)")
_chosen_backend: str | None = None



class RenderingUnavailable(RuntimeError):
    """No OpenGL backend can create an offscreen context; the message says what to install."""


def _probe_backend(backend: str) -> str | None:
    """None if `backend` creates a GL context in a child process, else the reason it does not."""
    env = {k: v for k, v in os.environ.items() if k != "PYOPENGL_PLATFORM"}
    env["MUJOCO_GL"] = backend
    try:
        proc = subprocess.run([sys.executable, "-c", _PROBE], env=env, capture_output=True, text=True, timeout=120)
    except subprocess.TimeoutExpired:
        return "timed out creating a context"
    if proc.returncode == 0:
        return None
    lines = [line for line in proc.stderr.strip().splitlines() if line.strip()]
    return lines[-1] if lines else f"exit status {proc.returncode}"


def choose_gl_backend() -> str:
    """The offscreen GL backend to use: ``MUJOCO_GL`` if set, else ``egl`` or ``osmesa``,
    whichever works first (``glfw`` too when a display exists). Cached for the process.

    Raises:
        RenderingUnavailable: none works; the message says what to install.
    """
    global _chosen_backend
    if _chosen_backend is not None:
        return _chosen_backend
    requested = os.environ.get("MUJOCO_GL", "").strip().lower()
    if requested in ("egl", "osmesa", "glfw"):
        candidates: tuple[str, ...] = (requested,)
    else:
        display = os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
        candidates = _GL_BACKENDS + (("glfw",) if display else ())
    errors = {}
    for backend in candidates:
        errors[backend] = _probe_backend(backend)
        if errors[backend] is None:
            _chosen_backend = backend
            return backend
    tried = "; ".join(f"MUJOCO_GL={b}: {e}" for b, e in errors.items())
    raise RenderingUnavailable(
        f"no OpenGL backend can render offscreen ({tried}). Install Mesa's EGL "
        "(Debian/Ubuntu: apt-get install libegl1 libgl1-mesa-dri) or OSMesa (apt-get install libosmesa6), "
        "or set MUJOCO_GL=glfw where a display exists."
        + (" MUJOCO_GL is set: unset it to let zoco try egl and osmesa." if requested else ""))


def _gl_context_class(backend: str):
    if backend == "egl":
        from mujoco.egl import GLContext
    elif backend == "osmesa":
        from mujoco.osmesa import GLContext
    else:
        from mujoco.glfw import GLContext
    return GLContext


class Renderer:
    """An offscreen renderer of one model, frames up to `max_width` x `max_height` pixels.

    Args:
        model: the model (its offscreen buffer is enlarged if needed).
        backend: GL backend; default `choose_gl_backend()`.
    """

    def __init__(self, model: mujoco.MjModel, max_width: int = 640, max_height: int = 480,
                 backend: str | None = None):
        backend = backend or choose_gl_backend()
        g = model.vis.global_
        g.offwidth, g.offheight = max(g.offwidth, max_width), max(g.offheight, max_height)
        self.model = model
        self.max_size = (max_width, max_height)
        try:
            self._gl = _gl_context_class(backend)(max_width, max_height)
            self._gl.make_current()
        except Exception as err:
            raise RenderingUnavailable(f"MUJOCO_GL={backend} failed in this process: {err}") from err
        self.scene = mujoco.MjvScene(model, maxgeom=model.ngeom + 400)
        for flag in (mujoco.mjtRndFlag.mjRND_SHADOW, mujoco.mjtRndFlag.mjRND_REFLECTION,
                     mujoco.mjtRndFlag.mjRND_SKYBOX):
            self.scene.flags[flag] = False
        self.context = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_100)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self.context)
        self.option = mujoco.MjvOption()

    def render(self, data: mujoco.MjData, camera: mujoco.MjvCamera, width: int, height: int,
               decorate: Callable[[mujoco.MjvScene], None] | None = None) -> np.ndarray:
        """Draw `data` seen by `camera`; `decorate` may add geoms to the scene first.

        Returns:
            `(height, width, 3)` uint8 RGB, top row first, background replaced by `BACKGROUND`.
        """
        if width > self.max_size[0] or height > self.max_size[1]:
            raise ValueError(f"frame {width}x{height} exceeds the renderer's {self.max_size[0]}x{self.max_size[1]}")
        self._gl.make_current()
        mujoco.mjv_updateScene(self.model, data, self.option, None, camera, mujoco.mjtCatBit.mjCAT_ALL, self.scene)
        if decorate is not None:
            decorate(self.scene)
        viewport = mujoco.MjrRect(0, 0, width, height)
        mujoco.mjr_render(viewport, self.scene, self.context)
        rgb = np.empty((height, width, 3), np.uint8)
        depth = np.empty((height, width), np.float32)
        mujoco.mjr_readPixels(rgb, depth, viewport, self.context)
        rgb[depth >= 1.0] = BACKGROUND
        return rgb[::-1]

    def close(self) -> None:
        if getattr(self, "_gl", None) is not None:
            self.context.free()
            self._gl.free()
            self._gl = None

    def __enter__(self) -> Renderer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
