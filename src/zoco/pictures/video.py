"""Pictures of a result directory: ``video.mp4``, ``snapshots.png`` and ``convergence.png``."""

from __future__ import annotations

import functools
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from zoco.files import replacing
from zoco.outputs.results import load_result
from zoco.pictures.charts import write_convergence
from zoco.pictures.gl import choose_gl_backend
from zoco.pictures.replay import LEGEND, Replay, frame_times


class VideoUnavailable(RuntimeError):
    """The optional video writer (the ``video`` extra) is not installed."""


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
    with replacing(path) as tmp:
        writer = imageio.get_writer(tmp, format="FFMPEG", fps=fps, codec="libx264", pixelformat="yuv420p",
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
    with replacing(path) as tmp:
        fig.savefig(tmp)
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
