"""``zoco mpc``: receding-horizon planning on a (perturbed) plant (`zoco.mpc`), of a task or
tracking an offline result, written as a normal result directory with ``mpc.yaml`` beside it."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any, Optional

import typer
from rich.markup import escape
from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

from zoco.cli.terminal import console, fail, sigterm_as_ctrl_c
from zoco.errors import ConfigError, PlanError
from zoco.mpc_config import PLANNER, MpcConfig

MPC_FILE = "mpc.yaml"
DEFAULT = {**{name: field.default for name, field in MpcConfig.model_fields.items()}, **PLANNER["optimizer"]}
"""The defaults the options' help names (in parentheses: rich reads square brackets as markup)."""


def mpc(
    task: Optional[str] = typer.Argument(None, help="task name (see `zoco tasks`); not with --track"),
    track: Optional[Path] = typer.Option(None, "--track", help="result directory of `zoco solve` to track"),
    robot: Optional[str] = typer.Option(None, "--robot", help="robot name or robot file (.yaml)"),
    optimizer: Optional[str] = typer.Option(None, "--optimizer", help="optimizer (see `zoco optimizers`)"),
    samples: Optional[int] = typer.Option(None, "--samples", "-n", help=f"N per plan (default {DEFAULT['samples']})"),
    iterations: Optional[int] = typer.Option(None, "--iterations", "-k",
                                             help=f"K per plan (default {DEFAULT['iterations']})"),
    horizon: Optional[int] = typer.Option(None, "--horizon",
                                          help=f"steps a plan looks ahead (default {DEFAULT['horizon']})"),
    knots: Optional[int] = typer.Option(None, "--knots",
                                        help=f"knots per actuator in a plan (default {DEFAULT['knots']})"),
    replan: Optional[int] = typer.Option(None, "--replan", help=f"steps between plans (default {DEFAULT['replan']})"),
    duration: Optional[float] = typer.Option(None, "--duration", help="seconds (default 6 for gaits, else the "
                                             "task's plan)"),
    perturb: Optional[Path] = typer.Option(None, "--perturb", help="perturb file of the plant (docs/plant.md)"),
    plant_seed: Optional[int] = typer.Option(None, "--plant-seed", help="seed of the plant's draws and noise"),
    real_time: Optional[bool] = typer.Option(None, "--real-time/--synchronous", help="the plant runs on while "
                                             "the planner plans (default synchronous)"),
    seed: Optional[int] = typer.Option(None, "--seed", help="the planner's random seed"),
    threads: Optional[int] = typer.Option(None, "--threads", help="rollout threads (default all cores)"),
    config_file: Optional[Path] = typer.Option(None, "--config", "-c", help="mpc file (YAML; a result's mpc.yaml "
                                               "reproduces it)"),
    out: Optional[Path] = typer.Option(None, "--out", "-o", help="result directory (default runs/mpc-TASK-seedS-TIME)"),
    force: bool = typer.Option(False, "--force", help="replace the result at --out"),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="no progress display"),
) -> None:
    """Run TASK (or --track a result) closed loop: every --replan steps plan --horizon steps from the
    plant's state and execute them; write the executed motion as a result directory."""
    from zoco import mpc as loop
    from zoco.outputs.results import check_out, write_result

    if task is not None and track is not None:
        fail("name a task or --track a result, not both")
    options = {"horizon": horizon, "knots": knots, "replan": replan, "duration": duration, "plant_seed": plant_seed,
               "real_time": real_time, "track": str(track.resolve()) if track else None}
    solve = _solve_changes(optimizer, samples, iterations, seed, threads, robot)
    settings, problem, course, tracked = _setup(task, config_file, perturb, options, solve)
    name = settings.solve.task
    out = out or Path("runs") / f"mpc-{name}-seed{settings.solve.seed}-{time.strftime('%Y%m%d-%H%M%S')}"
    try:
        check_out(out, force)
    except ValueError as err:
        fail(str(err))
    o = settings.solve.optimizer
    console.print(f"[bold]mpc {escape(name)}[/]{' tracking ' + escape(str(track)) if track else ''}: {o.name} "
                  f"N={o.samples} K={o.iterations} per plan, horizon {settings.horizon} steps, replan every "
                  f"{settings.replan}, {problem.config.horizon} steps, "
                  f"{'real time' if settings.real_time else 'synchronous'} -> {escape(str(out))}", highlight=False)
    result = _run(settings, problem, course, quiet)
    if tracked:
        result.extra["track"] = loop.track_table(settings, problem, tracked.traj, result)
    m = write_result(result, out, force, {MPC_FILE: settings.to_yaml()})
    console.print(f"realized contact error {m['realized_contact_error']:.4f}  fell {'yes' if m['fell'] else 'no'}  "
                  f"distance {m['distance_m']:.2f} m  replan {m['replan_ms']['median']:.0f} ms median, "
                  f"{m['replan_ms']['p95']:.0f} ms p95  real-time factor {m['real_time_factor']:.2f}", highlight=False)
    if tracked:
        _print_table(m["track"])
    console.print(f"results in {escape(str(out))}")


def _setup(task: str | None, config_file: Path | None, perturb: Path | None, options: dict[str, Any],
           solve: dict[str, Any]) -> tuple:
    """The run's settings (the mpc file, then the options), its executed problem, its course and the
    tracked result (or None)."""
    from zoco import mpc as loop
    from zoco.mpc_config import mpc_settings, read_mpc_file
    from zoco.outputs.results import load_result
    from zoco.plant import read_perturb_file

    try:
        changes = read_mpc_file(str(config_file)) if config_file else {}
        if perturb:
            options["perturb"] = read_perturb_file(str(perturb)).model_dump(mode="json")
        changes.update({k: v for k, v in options.items() if v is not None})
        tracked = load_result(changes["track"]) if changes.get("track") else None
        settings = mpc_settings(task, changes, solve, tracked.config if tracked else None)
        problem = loop.executed_problem(settings)
        course = (loop.course_for_track(problem, tracked.traj, settings.horizon) if tracked
                  else loop.course_for_task(problem, settings.horizon))
    except (ConfigError, PlanError, ValueError) as err:
        fail(str(err))
    return settings, problem, course, tracked


def _solve_changes(optimizer: str | None, samples: int | None, iterations: int | None, seed: int | None,
                   threads: int | None, robot: str | None) -> dict[str, Any]:
    """The planner-config changes the options make, in a config file's form."""
    from zoco.api import override_changes
    from zoco.robots.mjcf import absolute_robot

    return override_changes({"optimizer": optimizer, "samples": samples, "iterations": iterations, "seed": seed,
                             "threads": threads, "robot": absolute_robot(robot)})


def _run(settings, problem, course, quiet: bool):
    """The loop with progress: a bar on a terminal, else (a log) one plain line every 10 s."""
    from zoco import mpc as loop

    total, logged = problem.config.horizon, [time.monotonic()]
    with Progress(TextColumn("{task.description}"), BarColumn(), TextColumn("{task.completed}/{task.total} steps"),
                  TimeRemainingColumn(), console=console, disable=quiet or not console.is_terminal,
                  transient=True) as bar:
        job = bar.add_task("planning", total=total)

        def update(row: dict[str, float]) -> None:
            line = (f"plan {int(row['iteration'])} at step {int(row['step'])}/{total}: {row['replan_ms']:.0f} ms, "
                    f"contact error {row['mean_contact_error']:.3f}")
            bar.update(job, completed=int(row["step"]), description=line)
            if not quiet and not console.is_terminal and time.monotonic() - logged[0] >= 10.0:
                logged[0] = time.monotonic()
                console.print(line, highlight=False)
        try:
            with sigterm_as_ctrl_c():
                return loop.run(settings, problem, course, update)
        except KeyboardInterrupt:
            fail("interrupted; a closed-loop run saves nothing before it ends")


def _print_table(table: dict[str, dict[str, Any]]) -> None:
    typer.echo(f"{'':12s} {'contact error':>14s} {'fell':>5s} {'final position error':>21s}")
    for name, row in table.items():
        fell = "yes" if row["fell"] else "no"
        typer.echo(f"{name.replace('_', ' '):12s} {row['contact_error']:14.4f} {fell:>5s} "
                   f"{row['final_position_error_m']:19.3f} m")
