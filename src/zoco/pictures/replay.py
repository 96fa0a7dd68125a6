"""Replaying a result: states at any time, the follow camera, and the contact markers of a frame.

What a frame shows: the patches in their scene colours, with a 0.25 m grid drawn on planes so
that motion is visible under the follow camera; each end-effector as a sphere, orange while it
touches any patch and dark otherwise; and, around each end-effector the plan says should be in
contact, a translucent halo, green where it is on the planned patch and red where it is not.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import mujoco
import numpy as np

from zoco.outputs.results import LoadedResult
from zoco.pictures.gl import Renderer
from zoco.robots.base import BASE_POS, BASE_QUAT
from zoco.scenes.compile import CompiledScene

CONTACT_RGBA = (1.0, 0.5, 0.05, 1.0)
AIR_RGBA = (0.12, 0.12, 0.14, 1.0)
PLAN_MET_RGBA = (0.1, 0.85, 0.3, 0.35)
PLAN_MISSED_RGBA = (0.95, 0.15, 0.15, 0.4)
LEGEND = ("orange foot: in contact   green halo: planned contact, met   "
          "red halo: planned contact, missed")

_FOOT_DRAW_RADIUS = 0.026
_HALO_RADIUS = 0.05
_GRID_SPACING = 0.25
_GRID_REACH = 3.0
_LOOKAT_BELOW_BASE = 0.08
CAMERA_DISTANCE = 1.3
_CAMERA_SIZE = 0.5
"""Robots whose base stands higher than this above the ground get the camera farther away, in
proportion (the distances above are the Go2's)."""


def camera_scale(result: LoadedResult) -> float:
    """How much farther the follow camera stands for this robot: its standing base height over
    `_CAMERA_SIZE`, at least 1."""
    scene, stance = result.problem.compiled.scene, result.problem.stance
    return max(1.0, (stance.height - scene.patch(scene.start_patch).top_height()) / _CAMERA_SIZE)


def frame_times(duration: float, fps: float) -> np.ndarray:
    """Real-time frame times `(n,)`, 0, 1/fps, ... up to `duration` (n = floor(duration fps) + 1)."""
    return np.arange(int(np.floor(duration * fps + 1e-9)) + 1) / fps


@dataclass
class FrameState:
    """What one frame shows.

    Attributes:
        time: seconds from the start.
        qpos: `(nq,)` interpolated configuration.
        realized: `(n_ee,)` realized patch index or -1.
        planned: `(n_ee,)` planned patch index or -1.
    """

    time: float
    qpos: np.ndarray
    realized: np.ndarray
    planned: np.ndarray


class Motion:
    """A trajectory at arbitrary times: states and the follow camera's target.

    Args:
        result: a loaded result.
    """

    def __init__(self, result: LoadedResult):
        self.dt = result.dt
        self.duration = result.duration
        self._qpos = result.traj["qpos"]
        self._realized = result.traj["realized_patch"]
        self._planned = result.traj["planned_patch"]
        self._lookat = _smoothed(self._qpos[:, BASE_POS], window=max(1, int(round(0.3 / self.dt))))
        self._lookat[:, 2] -= _LOOKAT_BELOW_BASE * camera_scale(result)

    def state(self, t: float) -> FrameState:
        """The state at time `t` (s): positions interpolated linearly, the base quaternion
        normalized, contact flags of the nearest step."""
        n = self._qpos.shape[0]
        s = float(np.clip(t / self.dt, 0, n - 1))
        i = min(int(np.floor(s)), n - 2)
        w = s - i
        q = (1 - w) * self._qpos[i] + w * self._qpos[i + 1]
        q[BASE_QUAT] /= np.linalg.norm(q[BASE_QUAT])
        k = min(int(round(s)), self._realized.shape[0] - 1)
        return FrameState(t, q, self._realized[k], self._planned[k])

    def lookat(self, t: float) -> np.ndarray:
        """`(3,)` follow-camera target: the base position averaged over +-0.3 s, a little lower."""
        steps = np.arange(self._lookat.shape[0])
        s = np.clip(t / self.dt, 0, steps[-1])
        return np.array([np.interp(s, steps, self._lookat[:, i]) for i in range(3)])


class Replay:
    """Draws frames of a result with the follow camera and the contact markers.

    Args:
        result: a loaded result.
        width, height: frame size (even numbers, for the video encoder).
        backend: GL backend; default `choose_gl_backend()`.
    """

    def __init__(self, result: LoadedResult, width: int = 640, height: int = 480, backend: str | None = None):
        if width % 2 or height % 2 or width < 16 or height < 16:
            raise ValueError(f"frame size must be even and at least 16, got {width}x{height}")
        self.result = result
        self.width, self.height = width, height
        self.motion = Motion(result)
        self.model = result.model
        self.data = mujoco.MjData(self.model)
        self.renderer = Renderer(self.model, width, height, backend)
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        self.camera.distance = CAMERA_DISTANCE * camera_scale(result)
        self.camera.azimuth = 120.0
        self.camera.elevation = -25.0

    def state(self, t: float) -> FrameState:
        return self.motion.state(t)

    def frame(self, t: float) -> np.ndarray:
        """`(height, width, 3)` uint8 frame at time `t` (s)."""
        st = self.motion.state(t)
        self.data.qpos[:] = st.qpos
        mujoco.mj_forward(self.model, self.data)
        self.camera.lookat[:] = self.motion.lookat(t)
        compiled = self.result.problem.compiled

        def decorate(scn: mujoco.MjvScene) -> None:
            add_patch_grids(scn, compiled, self.data, self.data.qpos[BASE_POS])
            add_foot_markers(scn, compiled, self.data, st)

        return self.renderer.render(self.data, self.camera, self.width, self.height, decorate)

    def close(self) -> None:
        self.renderer.close()

    def __enter__(self) -> Replay:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def add_foot_markers(scn: mujoco.MjvScene, compiled: CompiledScene, data: mujoco.MjData, st: FrameState) -> None:
    """Add each end-effector (orange in contact, dark in the air) and, where contact is planned, its
    halo (green if on the planned patch, red if not) to `scn`."""
    eye = np.eye(3).ravel()
    for e, pos in enumerate(compiled.robot.ee_positions(data)):
        _add_geom(scn, mujoco.mjtGeom.mjGEOM_SPHERE, [_FOOT_DRAW_RADIUS] * 3, pos, eye,
                  CONTACT_RGBA if st.realized[e] >= 0 else AIR_RGBA)
        if st.planned[e] >= 0:
            _add_geom(scn, mujoco.mjtGeom.mjGEOM_SPHERE, [_HALO_RADIUS] * 3, pos, eye,
                      PLAN_MET_RGBA if st.realized[e] == st.planned[e] else PLAN_MISSED_RGBA)


def add_patch_grids(scn: mujoco.MjvScene, compiled: CompiledScene, data: mujoco.MjData, center: np.ndarray) -> None:
    """Add grid lines on the scene's plane patches near `center` `(3,)` to `scn`."""
    for j, patch in enumerate(compiled.scene.patches):
        if patch.kind == "plane":
            g = int(compiled.patch_geoms[j])
            _add_grid(scn, data.geom_xpos[g], data.geom_xmat[g].reshape(3, 3), patch.size[:2], center,
                      rgba=(*(0.72 * np.asarray(patch.rgba[:3])), 1.0))


def _smoothed(x: np.ndarray, window: int) -> np.ndarray:
    """`(n, d)` centred moving average of `x` `(n, d)` over 2 `window` + 1 rows, edges padded."""
    padded = np.pad(x, ((window, window), (0, 0)), mode="edge")
    kernel = np.ones(2 * window + 1) / (2 * window + 1)
    return np.stack([np.convolve(padded[:, i], kernel, mode="valid") for i in range(x.shape[1])], axis=1)


def _add_geom(scn: mujoco.MjvScene, kind, size, pos, mat, rgba) -> mujoco.MjvGeom | None:
    if scn.ngeom >= scn.maxgeom:
        return None
    geom = scn.geoms[scn.ngeom]
    mujoco.mjv_initGeom(geom, kind, np.asarray(size, float), np.asarray(pos, float), np.asarray(mat, float),
                        np.asarray(rgba, np.float32))
    scn.ngeom += 1
    return geom


def _add_grid(scn: mujoco.MjvScene, origin: np.ndarray, rot: np.ndarray, half: Iterable[float],
              center: np.ndarray, rgba) -> None:
    """Grid lines on a plane geom (frame `origin`, `rot` `(3, 3)`, half-extents `half`) within
    `_GRID_REACH` of `center` `(3,)`."""
    hx, hy = half
    local = rot.T @ (np.asarray(center) - origin)
    spans = [(max(-h, local[i] - _GRID_REACH), min(h, local[i] + _GRID_REACH)) for i, h in enumerate((hx, hy))]
    for axis in (0, 1):
        lo, hi = spans[axis]
        other_lo, other_hi = spans[1 - axis]
        for u in np.arange(np.ceil(lo / _GRID_SPACING), np.floor(hi / _GRID_SPACING) + 1) * _GRID_SPACING:
            a, b = np.zeros(3), np.zeros(3)
            a[axis] = b[axis] = u
            a[1 - axis], b[1 - axis] = other_lo, other_hi
            a[2] = b[2] = 0.001
            geom = _add_geom(scn, mujoco.mjtGeom.mjGEOM_LINE, [1, 1, 1], np.zeros(3), np.eye(3).ravel(), rgba)
            if geom is None:
                return
            mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_LINE, 1.5, origin + rot @ a, origin + rot @ b)
