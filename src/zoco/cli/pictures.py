"""``zoco render``, ``zoco view`` and ``zoco report``: pictures of a result directory."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.markup import escape

from zoco.cli.terminal import console, fail
from zoco.errors import ConfigError, PlanError


def render_directory(directory: Path, width: int = 640, height: int = 480, fps: float = 30.0, snapshots: int = 6,
                     video: bool = True) -> None:
    """Write the pictures of `directory` and say what was written."""
    from zoco.pictures.gl import RenderingUnavailable
    from zoco.pictures.video import RenderOptions, render_result

    try:
        summary = render_result(directory, RenderOptions(width, height, fps, snapshots), video=video)
    except (RenderingUnavailable, FileNotFoundError, ValueError) as err:
        fail(str(err))
    if "video_skipped" in summary:
        console.print(f"[yellow]{escape(summary['video_skipped'])}[/]")
    if "video" in summary:
        v = summary["video"]
        console.print(f"video.mp4: {v['frames']} frames {width}x{height} at {fps:g} fps, "
                      f"{v['render_ms_per_frame']:.0f} ms/frame drawing, {v['total_s']:.1f} s in all "
                      f"(MUJOCO_GL={summary['backend']})")
    console.print(f"wrote {', '.join(summary['files'])} in {escape(str(directory))}")


def render(
    directory: Path = typer.Argument(..., help="result directory of `zoco solve`"),
    width: int = typer.Option(640, "--width", help="video width (pixels, even)"),
    height: int = typer.Option(480, "--height", help="video height (pixels, even)"),
    fps: float = typer.Option(30.0, "--fps", help="video frame rate (real time)"),
    snapshots: int = typer.Option(6, "--snapshots", help="frames in snapshots.png"),
    video: bool = typer.Option(True, "--video/--no-video", help="write video.mp4 (needs the video extra)"),
) -> None:
    """Write video.mp4, snapshots.png and convergence.png into DIRECTORY (offscreen, no GPU needed)."""
    render_directory(directory, width, height, fps, snapshots, video)


def view(
    directory: Path = typer.Argument(..., help="result directory of `zoco solve`"),
    host: str = typer.Option("127.0.0.1", "--host", help="address to listen on (no authentication: keep it local)"),
    port: int = typer.Option(8765, "--port", help="port (0: any free one)"),
    native: bool = typer.Option(False, "--native", help="MuJoCo's native viewer instead (needs a display)"),
    browser: bool = typer.Option(True, "--browser/--no-browser", help="open the page in a browser"),
) -> None:
    """Replay DIRECTORY in the browser (play/pause, time slider), or with --native in MuJoCo's viewer."""
    from zoco.pictures import viewer
    from zoco.pictures.gl import RenderingUnavailable

    try:
        if native:
            viewer.native(directory)
        else:
            viewer.serve(directory, host, port, open_browser=browser, log=lambda m: console.print(escape(m)))
    except (RenderingUnavailable, FileNotFoundError, RuntimeError, OSError, ConfigError, PlanError) as err:
        fail(str(err))


def report(
    directory: Path = typer.Argument(..., help="result directory of `zoco solve`"),
    render_missing: bool = typer.Option(True, "--render/--no-render", help="render missing video and figures first"),
) -> None:
    """Write DIRECTORY/report.html: metrics, figures and video in one file that opens without a server."""
    from zoco.pictures.gl import RenderingUnavailable
    from zoco.pictures.report import write_report

    try:
        path = write_report(directory, render_missing, log=lambda m: console.print(f"[yellow]{escape(m)}[/]"))
    except (RenderingUnavailable, FileNotFoundError, ValueError) as err:
        fail(str(err))
    console.print(f"wrote {escape(str(path))} ({path.stat().st_size / 1e6:.1f} MB)")
