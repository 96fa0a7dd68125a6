"""Replay a result in a browser (``zoco view``) or in MuJoCo's native viewer (``zoco view --native``).

The browser replay is a self-contained page (no external scripts) that plays frames rendered
offscreen at real time, with play/pause, a time slider, a speed choice and each foot's planned and
realized contact at the current time. It is served by a small HTTP server that listens on
127.0.0.1 unless told otherwise; it has no authentication, so binding another address exposes the
replay to everyone who can reach it. (MuJoCo's own web viewer, ``mujoco.studio`` with
``gfx='web'``, binds every interface with no way to choose, so it is not used.)
"""

from __future__ import annotations

import base64
import html
import http.server
import io
import json
import os
import threading
import time
import webbrowser
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from zoco.outputs.results import load_result
from zoco.pictures.replay import (
    CAMERA_DISTANCE,
    Motion,
    Replay,
    add_foot_markers,
    add_patch_grids,
    camera_scale,
    frame_times,
)
from zoco.pictures.templates import template
from zoco.pictures.video import RenderOptions

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8765


@dataclass
class ReplayFrames:
    """Frames and per-frame contact states of a replay.

    Attributes:
        jpegs: one JPEG per frame.
        meta: what the page needs: task, fps, duration, times `(n,)`, feet, patches, and
            planned / realized patch index per frame `(n, n_ee)` (-1: none).
    """

    jpegs: list[bytes]
    meta: dict


def render_frames(path: str | Path, options: RenderOptions = RenderOptions(),
                  log: Callable[[str], None] | None = None) -> ReplayFrames:
    """Render the result directory `path` at real time into JPEG frames for the replay page."""
    from PIL import Image

    result = load_result(path)
    result.model.vis.quality.offsamples = options.samples
    times = frame_times(result.duration, options.fps)
    jpegs, planned, realized = [], [], []
    start = time.perf_counter()
    with Replay(result, options.width, options.height) as replay:
        for t in times:
            st = replay.state(float(t))
            buf = io.BytesIO()
            Image.fromarray(replay.frame(float(t))).save(buf, format="JPEG", quality=85)
            jpegs.append(buf.getvalue())
            planned.append(st.planned.tolist())
            realized.append(st.realized.tolist())
    if log:
        log(f"rendered {len(times)} frames in {time.perf_counter() - start:.1f} s")
    meta = {
        "task": result.config.task,
        "fps": options.fps,
        "duration": result.duration,
        "times": [round(float(t), 4) for t in times],
        "feet": list(result.problem.compiled.robot.end_effectors),
        "patches": list(result.problem.compiled.patch_names),
        "planned": planned,
        "realized": realized,
        "width": options.width,
        "height": options.height,
        "metrics": {k: result.metrics[k] for k in ("mean_contact_error", "forward_distance_m", "final_cost")
                    if k in result.metrics},
    }
    return ReplayFrames(jpegs, meta)


def player_html(meta: dict, frame_urls: list[str], title: str = "zoco replay") -> str:
    """A standalone replay page: `frame_urls` (one per frame: paths or data URIs) played at `meta['fps']`."""
    data = json.dumps({"meta": meta, "frames": frame_urls})
    return (template("viewer.html").replace("__TITLE__", html.escape(title))
            .replace("__WIDTH__", str(meta["width"]))
            .replace("__HEIGHT__", str(meta["height"]))
            .replace("__DATA__", _script_safe(data)))


def _script_safe(text: str) -> str:
    """JSON text that cannot end or open a tag inside a <script> block: <, > and & as \\u escapes."""
    return text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")


def data_uri(payload: bytes, mime: str) -> str:
    return f"data:{mime};base64,{base64.b64encode(payload).decode('ascii')}"


class ReplayServer(http.server.ThreadingHTTPServer):
    """Serves the replay page at ``/`` and its frames at ``/frames/I.jpg``."""

    daemon_threads = True

    def __init__(self, frames: ReplayFrames, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT):
        urls = [f"frames/{i}.jpg" for i in range(len(frames.jpegs))]
        self.routes = {"/": ("text/html; charset=utf-8", player_html(frames.meta, urls,
                                                                      f"zoco replay: {frames.meta['task']}").encode())}
        self.routes.update({f"/{u}": ("image/jpeg", jpeg) for u, jpeg in zip(urls, frames.jpegs)})
        super().__init__((host, port), _Handler)

    @property
    def url(self) -> str:
        host, port = self.server_address[:2]
        return f"http://{f'[{host}]' if ':' in host else host}:{port}/"


class _Handler(http.server.BaseHTTPRequestHandler):
    server: ReplayServer

    def do_GET(self) -> None:
        route = self.server.routes.get(self.path.split("?", 1)[0])
        if route is None:
            self.send_error(404)
            return
        mime, body = route
        self.send_response(200)
        self.send_header("Content-Type", mime)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-cache")
        self.end_headers()
        self.wfile.write(body)

    def log_message(self, format: str, *args) -> None:
        pass


def serve(path: str | Path, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT, open_browser: bool = True,
          options: RenderOptions = RenderOptions(), log: Callable[[str], None] = print) -> None:
    """Render `path`'s frames, then serve the replay until Ctrl-C."""
    frames = render_frames(path, options, log)
    try:
        server = ReplayServer(frames, host, port)
    except OSError as err:
        raise OSError(f"cannot listen on {host}:{port}: {err.strerror} (try another --port, or --port 0)") from err
    if host not in ("127.0.0.1", "localhost", "::1"):
        log(f"warning: listening on {host}: anyone who can reach this address can see the replay (no authentication)")
    log(f"replay of {path} at {server.url} (Ctrl-C to stop)")
    if open_browser:
        threading.Timer(0.5, webbrowser.open, args=(server.url,)).start()
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        pass
    finally:
        server.server_close()


def has_display() -> bool:
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def native(path: str | Path, speed: float = 1.0) -> None:
    """Loop the trajectory at real time (times `speed`) in MuJoCo's native viewer until it is closed,
    with the same foot markers as the video."""
    import mujoco
    import mujoco.viewer

    if not has_display():
        raise RuntimeError("zoco view --native needs a display (DISPLAY or WAYLAND_DISPLAY is not set); "
                           "use `zoco view DIR` for the browser replay")
    result = load_result(path)
    model = result.model
    data = mujoco.MjData(model)
    motion = Motion(result)
    with mujoco.viewer.launch_passive(model, data, show_left_ui=False, show_right_ui=False) as handle:
        with handle.lock():
            handle.cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
            handle.cam.trackbodyid = result.problem.compiled.robot.base_body
            handle.cam.distance = CAMERA_DISTANCE * camera_scale(result)
            handle.cam.azimuth, handle.cam.elevation = 120.0, -25.0
        start = time.perf_counter()
        while handle.is_running():
            t = ((time.perf_counter() - start) * speed) % result.duration
            st = motion.state(t)
            with handle.lock():
                data.qpos[:] = st.qpos
                mujoco.mj_forward(model, data)
                handle.user_scn.ngeom = 0
                add_patch_grids(handle.user_scn, result.problem.compiled, data, data.qpos[:3])
                add_foot_markers(handle.user_scn, result.problem.compiled, data, st)
            handle.sync()
            time.sleep(1 / 60)
