"""The ``zoco`` command line."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Optional

import typer
from rich.console import Console

from zoco.config import ConfigError, read_config_file
from zoco.plan import PlanError
from zoco.terminal import fail, sigterm_as_ctrl_c

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="Contact-explicit zero-order trajectory optimization of the Go2 in MuJoCo.")
console = Console(stderr=True)


@app.command("tasks")
def list_tasks() -> None:
    """List the tasks `zoco solve` knows."""
    from zoco.tasks import TASKS

    for name, task in TASKS.items():
        typer.echo(f"{name:8s} {task.description}")


@app.command()
def solve(
    task: str = typer.Argument(..., help="task name (see `zoco tasks`)"),
    samples: Optional[int] = typer.Option(None, "--samples", "-n", help="N, samples per iteration"),
    iterations: Optional[int] = typer.Option(None, "--iterations", "-k", help="K, CEM iterations"),
    seed: Optional[int] = typer.Option(None, "--seed", help="random seed"),
    out: Optional[Path] = typer.Option(None, "--out", "-o", help="result directory [default: runs/TASK-seedS-TIME]"),
    config_file: Optional[Path] = typer.Option(None, "--config", "-c", help="YAML config (any subset of fields)"),
    threads: Optional[int] = typer.Option(None, "--threads", help="rollout threads [default: all cores]"),
    backend: Optional[str] = typer.Option(None, "--backend",
                                          help="rollout backend: cpu, mjx, warp or auto (a GPU backend if a GPU is present, else cpu)"),
    plan: Optional[Path] = typer.Option(None, "--plan", help="contact plan file (YAML/JSON) replacing the task's"),
    warm_start: Optional[Path] = typer.Option(None, "--warm-start",
                                              help="result directory whose best knots start CEM's mean"),
    contact_implicit: bool = typer.Option(False, "--contact-implicit",
                                          help="the task's contact-implicit baseline (gap: w_C = 0, w_floor = 7.5)"),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="no progress display"),
    render_after: bool = typer.Option(False, "--render", help="then render video, snapshots and convergence plot"),
) -> None:
    """Optimize a trajectory for TASK and write a result directory."""
    from zoco import outputs, solver, tasks
    from zoco.rollout.base import resolve_backend

    try:
        config = tasks.get_task(task).default_config()
        if config_file is not None:
            changes = read_config_file(config_file)
            if changes.get("task", task) != task:
                fail(f"{config_file} is a config for task {changes['task']!r}, not {task!r}")
            config = config.updated(changes)
        if contact_implicit:
            config = tasks.contact_implicit(config)
        config = solver.apply_overrides(config, {
            "samples": samples, "iterations": iterations, "seed": seed, "threads": threads, "backend": backend,
            "plan_file": str(plan) if plan else None,  # saved as the copy beside the result, plan.yaml
            # absolute, so the config saved with the result re-runs from any directory
            "warm_start": str(warm_start.resolve()) if warm_start else None})
        problem = solver.build_problem(config)
        backend_choice = resolve_backend(config.backend)[1]  # says what auto picked; missing extras fail here
    except (ConfigError, PlanError, ValueError) as err:
        fail(str(err))
    variant = "-implicit" if contact_implicit else ""
    out = out or Path("runs") / f"{task}{variant}-seed{config.seed}-{time.strftime('%Y%m%d-%H%M%S')}"
    then = f", then refining the {config.refine.describe()}" if config.refine.free_knots else ""
    console.print(f"[bold]{task}[/]: N={config.cem.samples} K={config.cem.iterations}{then} seed={config.seed} "
                  f"backend={backend_choice} -> {out}")
    display = None if quiet else outputs.ProgressDisplay(config)
    try:
        with sigterm_as_ctrl_c():  # `kill PID` stops after the current iteration and saves, as Ctrl-C does
            result = solver.run(problem, on_iteration=display.update if display else None)
    except KeyboardInterrupt:
        fail("interrupted before the first iteration finished; nothing to save")
    finally:
        if display:
            display.close()
    summary = outputs.write_result(result, out)
    console.print(f"mean contact error {summary['mean_contact_error']:.3f}  distance {summary['distance_m']:.2f} m  "
                  f"cost {summary['final_cost']:.1f}  {summary['wall_time_s']:.1f} s  "
                  f"{summary['rollouts_per_second']:.0f} rollouts/s")
    console.print(f"results in {out}")
    if render_after:
        _render_dir(out)
    if result.interrupted:
        console.print(f"[yellow]interrupted after {result.iterations_done} iterations; best result so far saved[/]")
        raise typer.Exit(130)


def _render_dir(directory: Path, width: int = 640, height: int = 480, fps: float = 30.0, snapshots: int = 6,
                video: bool = True) -> None:
    from zoco import render

    try:
        summary = render.render_result(directory, render.RenderOptions(width, height, fps, snapshots), video=video)
    except (render.RenderingUnavailable, FileNotFoundError, ValueError) as err:
        fail(str(err))
    if "video_skipped" in summary:
        console.print(f"[yellow]{summary['video_skipped']}[/]")
    if "video" in summary:
        v = summary["video"]
        console.print(f"video.mp4: {v['frames']} frames {width}x{height} at {fps:g} fps, "
                      f"{v['render_ms_per_frame']:.0f} ms/frame drawing, {v['total_s']:.1f} s in all "
                      f"(MUJOCO_GL={summary['backend']})")
    console.print(f"wrote {', '.join(summary['files'])} in {directory}")


@app.command("render")
def render_command(
    directory: Path = typer.Argument(..., help="result directory of `zoco solve`"),
    width: int = typer.Option(640, "--width", help="video width (pixels, even)"),
    height: int = typer.Option(480, "--height", help="video height (pixels, even)"),
    fps: float = typer.Option(30.0, "--fps", help="video frame rate (real time)"),
    snapshots: int = typer.Option(6, "--snapshots", help="frames in snapshots.png"),
    video: bool = typer.Option(True, "--video/--no-video", help="write video.mp4 (needs the video extra)"),
) -> None:
    """Write video.mp4, snapshots.png and convergence.png into DIRECTORY (offscreen, no GPU needed)."""
    _render_dir(directory, width, height, fps, snapshots, video)


@app.command()
def view(
    directory: Path = typer.Argument(..., help="result directory of `zoco solve`"),
    host: str = typer.Option("127.0.0.1", "--host", help="address to listen on (no authentication: keep it local)"),
    port: int = typer.Option(8765, "--port", help="port (0: any free one)"),
    native: bool = typer.Option(False, "--native", help="MuJoCo's native viewer instead (needs a display)"),
    browser: bool = typer.Option(True, "--browser/--no-browser", help="open the page in a browser"),
) -> None:
    """Replay DIRECTORY in the browser (play/pause, time slider), or with --native in MuJoCo's viewer."""
    from zoco import render, viewer

    try:
        if native:
            viewer.native(directory)
        else:
            viewer.serve(directory, host, port, open_browser=browser, log=console.print)
    except (render.RenderingUnavailable, FileNotFoundError, RuntimeError, OSError) as err:
        fail(str(err))


@app.command()
def report(
    directory: Path = typer.Argument(..., help="result directory of `zoco solve`"),
    render_missing: bool = typer.Option(True, "--render/--no-render",
                                        help="render missing video and figures first"),
) -> None:
    """Write DIRECTORY/report.html: metrics, figures and video in one file that opens without a server."""
    from zoco import render
    from zoco.report import write_report

    try:
        path = write_report(directory, render_missing, log=lambda m: console.print(f"[yellow]{m}[/]"))
    except (render.RenderingUnavailable, FileNotFoundError, ValueError) as err:
        fail(str(err))
    console.print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB)")


from zoco import batch_cli  # noqa: E402  (batch and dataset commands live in their own module)

app.command("batch")(batch_cli.batch)
app.add_typer(batch_cli.dataset_app, name="dataset")


def main() -> None:
    app()


if __name__ == "__main__":
    main()
