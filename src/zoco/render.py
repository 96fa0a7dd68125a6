"""Pictures of a result directory: ``video.mp4``, ``snapshots.png`` and ``convergence.png``.

Rendering is offscreen with MuJoCo's OpenGL renderer and needs no GPU and no display: the GL
backend is picked by `choose_gl_backend` (``MUJOCO_GL`` when set, else the first of EGL and
OSMesa that creates a context in a child process; Mesa's software driver serves both).

What a frame shows: the patches in their scene colours, with a 0.25 m grid drawn on planes so
that motion is visible under the follow camera; each foot as a sphere, orange while it touches
any patch and dark otherwise; and, around each foot the plan says should be in contact, a
translucent halo, green where the foot is on the planned patch and red where it is not.
"""

from __future__ import annotations

import csv
import functools
import json
import os
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterable

import mujoco
import numpy as np
import yaml

from zoco.config import SolveConfig

CONTACT_RGBA = (1.0, 0.5, 0.05, 1.0)
AIR_RGBA = (0.12, 0.12, 0.14, 1.0)
PLAN_MET_RGBA = (0.1, 0.85, 0.3, 0.35)
PLAN_MISSED_RGBA = (0.95, 0.15, 0.15, 0.4)
BACKGROUND = np.array([226, 233, 240], np.uint8)
LEGEND = ("orange foot: in contact   green halo: planned contact, met   "
          "red halo: planned contact, missed")

_FOOT_DRAW_RADIUS = 0.026
_HALO_RADIUS = 0.05
_GRID_SPACING = 0.25
_GRID_REACH = 3.0
_LOOKAT_BELOW_BASE = 0.08
_GL_BACKENDS = ("egl", "osmesa")
_PROBE = ("import mujoco; c = mujoco.GLContext(16, 16); c.make_current(); "
          "mujoco.MjrContext(mujoco.MjModel.from_xml_string('<mujoco/>'), mujoco.mjtFontScale.mjFONTSCALE_100)")
_chosen_backend: str | None = None


class RenderingUnavailable(RuntimeError):
    """No OpenGL backend can create an offscreen context; the message says what to install."""


class VideoUnavailable(RuntimeError):
    """The optional video writer (the ``video`` extra) is not installed."""


# --- GL backend -----------------------------------------------------------------------------------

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
        except Exception as err:  # noqa: BLE001 - any backend failure becomes one actionable message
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

    def __enter__(self) -> "Renderer":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


# --- Result directories ---------------------------------------------------------------------------

@dataclass
class LoadedResult:
    """A result directory read back, with its rebuilt model.

    Attributes:
        path: the directory.
        config: its config.
        problem: `zoco.solver.Problem` rebuilt from the config (model, compiled scene).
        traj: the arrays of ``trajectory.npz`` (see `SolveResult.trajectory`).
        metrics: ``metrics.json``.
        history: ``history.csv`` rows, numbers as floats.
    """

    path: Path
    config: SolveConfig
    problem: object
    traj: dict[str, np.ndarray]
    metrics: dict
    history: list[dict[str, float]]

    @property
    def model(self) -> mujoco.MjModel:
        return self.problem.model

    @property
    def dt(self) -> float:
        return float(self.model.opt.timestep)

    @property
    def duration(self) -> float:
        """Trajectory length (s): T * dt."""
        return self.traj["ctrl"].shape[0] * self.dt


def load_result(path: str | Path) -> LoadedResult:
    """Read a result directory written by ``zoco solve`` and rebuild its model."""
    from zoco.solver import build_problem

    path = Path(path)
    missing = [n for n in ("config.yaml", "trajectory.npz") if not (path / n).is_file()]
    if missing:
        raise FileNotFoundError(f"{path} is not a result directory: missing {', '.join(missing)}")
    data = yaml.safe_load((path / "config.yaml").read_text())
    if (path / "plan.yaml").is_file():
        data["plan_file"] = str(path / "plan.yaml")  # the saved plan, wherever the original file went
    config = SolveConfig.model_validate(data)
    with np.load(path / "trajectory.npz") as npz:
        traj = {k: npz[k] for k in npz.files}
    metrics = json.loads((path / "metrics.json").read_text()) if (path / "metrics.json").is_file() else {}
    # The model does not depend on CEM's initial mean: a warm-started result loads without its source file.
    problem = build_problem(config.updated({"warm_start": None}), visual=True)
    return LoadedResult(path, config, problem, traj, metrics, read_history(path / "history.csv"))


def read_history(path: Path) -> list[dict[str, float]]:
    """Rows of ``history.csv`` (empty if absent)."""
    if not path.is_file() or not path.read_text().strip():
        return []
    with path.open(newline="") as f:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]


# --- Replay: states and contact flags at frame times ----------------------------------------------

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
        self._lookat = _smoothed(self._qpos[:, :3], window=max(1, int(round(0.3 / self.dt))))
        self._lookat[:, 2] -= _LOOKAT_BELOW_BASE

    def state(self, t: float) -> FrameState:
        """The state at time `t` (s): positions interpolated linearly, the base quaternion
        normalized, contact flags of the nearest step."""
        n = self._qpos.shape[0]
        s = float(np.clip(t / self.dt, 0, n - 1))
        i = min(int(np.floor(s)), n - 2)
        w = s - i
        q = (1 - w) * self._qpos[i] + w * self._qpos[i + 1]
        q[3:7] /= np.linalg.norm(q[3:7])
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
        self.camera.distance = 1.3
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
            add_patch_grids(scn, compiled, self.data, self.data.qpos[:3])
            add_foot_markers(scn, compiled, self.data, st)

        return self.renderer.render(self.data, self.camera, self.width, self.height, decorate)

    def close(self) -> None:
        self.renderer.close()

    def __enter__(self) -> "Replay":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def add_foot_markers(scn: mujoco.MjvScene, compiled, data: mujoco.MjData, st: FrameState) -> None:
    """Add each foot (orange in contact, dark in the air) and, where contact is planned, its halo
    (green if on the planned patch, red if not) to `scn`."""
    eye = np.eye(3).ravel()
    for e, g in enumerate(compiled.foot_geoms):
        pos = data.geom_xpos[int(g)]
        _add_geom(scn, mujoco.mjtGeom.mjGEOM_SPHERE, [_FOOT_DRAW_RADIUS] * 3, pos, eye,
                  CONTACT_RGBA if st.realized[e] >= 0 else AIR_RGBA)
        if st.planned[e] >= 0:
            _add_geom(scn, mujoco.mjtGeom.mjGEOM_SPHERE, [_HALO_RADIUS] * 3, pos, eye,
                      PLAN_MET_RGBA if st.realized[e] == st.planned[e] else PLAN_MISSED_RGBA)


def add_patch_grids(scn: mujoco.MjvScene, compiled, data: mujoco.MjData, center: np.ndarray) -> None:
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


# --- Outputs --------------------------------------------------------------------------------------

@dataclass(frozen=True)
class RenderOptions:
    """Sizes and rates of the rendered outputs.

    Attributes:
        width, height: video frame size (pixels, even).
        fps: video frame rate; frames are at real time, states interpolated between steps.
        snapshots: number of frames in ``snapshots.png``.
        samples: multisampling of the offscreen buffer (0: none, fastest in software).
    """

    width: int = 640
    height: int = 480
    fps: float = 30.0
    snapshots: int = 6
    samples: int = 0


@functools.lru_cache(maxsize=8)
def _font(size: int):
    import matplotlib
    from PIL import ImageFont

    return ImageFont.truetype(str(Path(matplotlib.get_data_path()) / "fonts" / "ttf" / "DejaVuSans.ttf"), size)


def annotate(frame: np.ndarray, top_left: str = "", bottom: str = "") -> np.ndarray:
    """`frame` `(H, W, 3)` uint8 with text drawn on light boxes at the top left and the bottom."""
    from PIL import Image, ImageDraw

    image = Image.fromarray(frame)
    draw = ImageDraw.Draw(image)
    h, w = frame.shape[:2]
    for text, size, anchor_bottom in ((top_left, max(10, h // 24), False), (bottom, max(8, h // 40), True)):
        if not text:
            continue
        font = _font(size)
        x0, y0, x1, y1 = draw.textbbox((0, 0), text, font=font)
        pad = size // 3
        y = h - (y1 - y0) - 3 * pad if anchor_bottom else pad
        draw.rectangle((pad, y - pad, pad + x1 - x0 + 2 * pad, y + y1 - y0 + pad), fill=(250, 250, 250))
        draw.text((2 * pad - x0, y - y0), text, fill=(20, 20, 20), font=font)
    return np.asarray(image)


def write_video(replay: Replay, path: Path, fps: float = 30.0) -> dict[str, float]:
    """Write the trajectory at real time to an H.264 MP4 (needs the ``video`` extra).

    Returns:
        frames, render_ms_per_frame (drawing only) and total_s (drawing, annotating, encoding).
    """
    try:
        import imageio.v2 as imageio
    except ImportError as err:
        raise VideoUnavailable("video.mp4 needs imageio and imageio-ffmpeg: pip install 'zoco[video]'") from err
    times = frame_times(replay.result.duration, fps)
    start = time.perf_counter()
    drawing = 0.0
    writer = imageio.get_writer(path, format="FFMPEG", fps=fps, codec="libx264", pixelformat="yuv420p",
                                quality=7, macro_block_size=2, ffmpeg_log_level="error")
    try:
        for t in times:
            t0 = time.perf_counter()
            frame = replay.frame(float(t))
            drawing += time.perf_counter() - t0
            writer.append_data(annotate(frame, f"t = {t:.2f} s", LEGEND))
    finally:
        writer.close()
    return {"frames": len(times), "render_ms_per_frame": 1e3 * drawing / len(times),
            "total_s": time.perf_counter() - start}


def snapshot_times(duration: float, k: int) -> np.ndarray:
    """`(k,)` evenly spaced times from 0 to `duration`, both included."""
    return np.linspace(0.0, duration, k)


def write_snapshots(replay: Replay, path: Path, k: int = 6, title: str = "") -> None:
    """A strip of `k` frames from start to end (as the paper's Figure 2), each with its time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    w, h = replay.width, replay.height
    fig, axes = plt.subplots(1, k, figsize=(2.4 * k, 2.4 * h / w + 0.9), dpi=150, squeeze=False)
    for ax, t in zip(axes[0], snapshot_times(replay.result.duration, k)):
        ax.imshow(replay.frame(float(t)))
        ax.set_title(f"t = {t:.2f} s", fontsize=9)
        ax.set_axis_off()
    if title:
        fig.suptitle(title, fontsize=10)
    fig.text(0.5, 0.02, LEGEND, ha="center", va="bottom", fontsize=7)
    fig.tight_layout(rect=(0, 0.06, 1, 1), w_pad=0.3)
    fig.savefig(path)
    plt.close(fig)


def write_convergence(history: list[dict[str, float]], path: Path, title: str = "") -> None:
    """Cost (best so far and the iteration's best) and mean contact error per CEM iteration."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    if not history:
        raise ValueError("history.csv is empty: no iterations to plot")
    it = np.array([r["iteration"] for r in history])
    fig, (ax_cost, ax_err) = plt.subplots(1, 2, figsize=(9, 3.4), dpi=120)
    marker = "o" if len(it) < 30 else None
    for key, label, style in (("iteration_best_cost", "iteration best", ":"), ("best_cost", "best so far", "-")):
        ax_cost.plot(it, [r[key] for r in history], style, marker=marker, ms=3, label=label)
    costs = np.array([r["iteration_best_cost"] for r in history] + [r["best_cost"] for r in history])
    costs = costs[np.isfinite(costs)]
    if costs.size and costs.min() > 0 and costs.max() > 10 * costs.min():
        ax_cost.set_yscale("log")
    ax_cost.set(xlabel="iteration", ylabel="cost", title="cost")
    for key, label, style in (("iteration_mean_contact_error", "iteration best", ":"),
                              ("mean_contact_error", "best so far", "-")):
        if key in history[0]:
            ax_err.plot(it, [r[key] for r in history], style, marker=marker, ms=3, label=label)
    errors = [r.get(k, 0.0) for r in history for k in ("mean_contact_error", "iteration_mean_contact_error")]
    ax_err.set(xlabel="iteration", ylabel="mean contact error", title="mean contact error",
               ylim=(0, max(0.05, 1.25 * max(errors))))
    for ax in (ax_cost, ax_err):
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def render_result(path: str | Path, options: RenderOptions = RenderOptions(), video: bool = True,
                  log: Callable[[str], None] | None = None) -> dict:
    """Write ``convergence.png``, ``snapshots.png`` and (with the ``video`` extra) ``video.mp4``
    into the result directory `path`.

    Returns:
        A summary: files written, ``video_skipped`` (the reason, if the video was not written) and
        timings (``video``: frames, render_ms_per_frame, total_s; ``snapshots_s``).

    Raises:
        RenderingUnavailable: no GL backend works (the message says what to install).
    """
    log = log or (lambda message: None)
    result = load_result(path)
    out = result.path
    summary: dict = {"files": [], "backend": None}
    m = result.metrics
    label = f"{result.config.task}" + (f": mean contact error {m['mean_contact_error']:.3f}, "
                                        f"forward {m['forward_distance_m']:.2f} m" if m else "")
    if result.history:
        write_convergence(result.history, out / "convergence.png", title=label)
        summary["files"].append("convergence.png")
    summary["backend"] = choose_gl_backend()
    result.model.vis.quality.offsamples = options.samples
    with Replay(result, options.width, options.height) as replay:
        t0 = time.perf_counter()
        write_snapshots(replay, out / "snapshots.png", options.snapshots, title=label)
        summary["snapshots_s"] = time.perf_counter() - t0
        summary["files"].append("snapshots.png")
        if video:
            try:
                summary["video"] = write_video(replay, out / "video.mp4", options.fps)
                summary["files"].append("video.mp4")
            except VideoUnavailable as err:
                summary["video_skipped"] = str(err)
                log(str(err))
    return summary
