"""``zoco solve`` and the listings of what it can solve with: ``zoco tasks``, ``robots``, ``optimizers``."""

from __future__ import annotations

import time
from pathlib import Path
from typing import TYPE_CHECKING, Optional

import typer
from rich.markup import escape

from zoco.cli.terminal import console, fail, sigterm_as_ctrl_c
from zoco.errors import ConfigError, PlanError

if TYPE_CHECKING:
    from zoco.config import SolveConfig


def list_tasks() -> None:
    """List the tasks `zoco solve` knows."""
    from zoco.tasks.registry import all_tasks

    for name, task in all_tasks().items():
        typer.echo(f"{name:8s} {task.description}")


def list_robots() -> None:
    """List the robots (`--robot NAME`) and say how to add one."""
    from zoco.robots.registry import all_robots

    for name, robot in all_robots().items():
        typer.echo(f"{name:8s} {robot.description} (end-effectors {' '.join(robot.end_effectors)}; "
                   f"collision sets {', '.join(robot.collision_sets)})")
    typer.echo("add one: a robot file (YAML) for an MJCF model: --robot FILE (docs/robots.md; examples/robots/); "
               "or subclass zoco.Robot and call zoco.register_robot (docs/extending.md)")


def list_optimizers() -> None:
    """List the optimizers (`--optimizer NAME`) and their settings."""
    from zoco.optimizers.registry import all_optimizers

    for name, optimizer in all_optimizers().items():
        own = [f for f in optimizer.config_class.model_fields if f != "name"]
        typer.echo(f"{name:8s} {optimizer.description}\n         settings: {', '.join(own)}")


def solve(
    task: str = typer.Argument(..., help="task name (see `zoco tasks`)"),
    samples: Optional[int] = typer.Option(None, "--samples", "-n", help="N, samples per iteration"),
    iterations: Optional[int] = typer.Option(None, "--iterations", "-k", help="K, iterations"),
    seed: Optional[int] = typer.Option(None, "--seed", help="random seed"),
    out: Optional[Path] = typer.Option(None, "--out", "-o", help="result directory (default runs/TASK-seedS-TIME)"),
    config_file: Optional[Path] = typer.Option(None, "--config", "-c", help="YAML config (any subset of fields)"),
    optimizer: Optional[str] = typer.Option(None, "--optimizer", help="optimizer (see `zoco optimizers`)"),
    preset: Optional[str] = typer.Option(None, "--preset", help="paper: Table I exactly (docs/configuration.md)"),
    robot: Optional[str] = typer.Option(None, "--robot", help="robot name (see `zoco robots`) or robot file (.yaml)"),
    threads: Optional[int] = typer.Option(None, "--threads", help="rollout threads (default all cores)"),
    backend: Optional[str] = typer.Option(None, "--backend", help="rollout backend: cpu, mjx, warp or auto (a GPU "
                                          "backend if a GPU is present, else cpu)"),
    plan: Optional[Path] = typer.Option(None, "--plan", help="contact plan file (YAML/JSON) replacing the task's"),
    warm_start: Optional[Path] = typer.Option(None, "--warm-start",
                                              help="result directory whose best knots start the optimizer's mean"),
    contact_implicit: bool = typer.Option(False, "--contact-implicit",
                                          help="the task's contact-implicit baseline (gap: w_C = 0, w_floor = 7.5)"),
    force: bool = typer.Option(False, "--force", help="replace the result at --out (its renders too)"),
    no_refine: bool = typer.Option(False, "--no-refine", help="no second phase (refine.free_knots 0)"),
    refine_samples: Optional[int] = typer.Option(None, "--refine-samples", help="N of the second phase"),
    refine_iterations: Optional[int] = typer.Option(None, "--refine-iterations", help="K of the second phase"),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="no progress display"),
    render_after: bool = typer.Option(False, "--render", help="then render video, snapshots and convergence plot"),
) -> None:
    """Optimize a trajectory for TASK and write a result directory."""
    from zoco.outputs.results import check_out, write_result
    from zoco.robots.mjcf import absolute_robot

    overrides = {"samples": samples, "iterations": iterations, "robot": absolute_robot(robot), "seed": seed,
                 "threads": threads, "backend": backend,
                 "plan_file": str(plan) if plan else None,  # saved as plan.yaml beside the result
                 # absolute, so the config saved with the result re-runs from any directory
                 "warm_start": str(warm_start.resolve()) if warm_start else None,
                 "refine": _refine_overrides(no_refine, refine_samples, refine_iterations)}
    problem, backend_choice = _problem(task, config_file, optimizer, preset, contact_implicit, overrides)
    config = problem.config
    variant = "-implicit" if contact_implicit else ""
    out = out or Path("runs") / f"{task}{variant}-seed{config.seed}-{time.strftime('%Y%m%d-%H%M%S')}"
    try:
        check_out(out, force)  # before the solve, not after it
    except ValueError as err:
        fail(str(err))
    console.print(f"[bold]{escape(task)}[/]: {_settings_line(config)} backend={backend_choice} -> {escape(str(out))}")
    result = _run(problem, quiet)
    summary = write_result(result, out, force)
    console.print(f"mean contact error {summary['mean_contact_error']:.3f}  distance {summary['distance_m']:.2f} m  "
                  f"cost {summary['final_cost']:.1f}  {summary['wall_time_s']:.1f} s  "
                  f"{summary['rollouts_per_second']:.0f} rollouts/s")
    console.print(f"results in {escape(str(out))}")
    if render_after:
        from zoco.cli.pictures import render_directory

        render_directory(out)
    if result.interrupted:
        console.print(f"[yellow]interrupted after {result.iterations_done} iterations; best result so far saved[/]")
        raise typer.Exit(130)


def _settings_line(config: SolveConfig) -> str:
    """What a solve runs: optimizer and budget (and the CEMs' elite count), second phase, seed, robot,
    timestep, integrator, noise and mirrored controls."""
    o = config.optimizer
    elites = f" elites={o.elite_count(o.samples)}" if hasattr(o, "elite_count") else ""  # the CEMs'
    then = f", then refining the {config.refine.describe()}" if config.refine.free_knots else ""
    noise = f" noise_exponent={o.noise_exponent}" if hasattr(o, "noise_exponent") else ""  # CMA-ES has none
    return (f"{o.name} N={o.samples} K={o.iterations}{elites}{then} seed={config.seed} robot={escape(config.robot)} "
            f"dt={config.model.timestep:g} integrator={config.model.integrator}{noise}"
            f"{' mirrored' if config.mirror else ''}")


def _refine_overrides(no_refine: bool, samples: int | None, iterations: int | None) -> dict | None:
    changes = {"free_knots": 0 if no_refine else None, "samples": samples, "iterations": iterations}
    return {k: v for k, v in changes.items() if v is not None} or None


def _problem(task: str, config_file: Path | None, optimizer: str | None, preset: str | None,
             contact_implicit: bool, overrides: dict) -> tuple:
    """The problem of the task's defaults, the config file and the options (in that order; the
    optimizer's name and the preset before the file), and the backend that will run it."""
    from zoco.api import apply_overrides
    from zoco.problem import build_problem
    from zoco.rollout.registry import resolve_backend
    from zoco.solver import check_memory
    from zoco.tasks.registry import get_task

    try:
        task_ = get_task(task)
        config = task_.default_config()
        first = {"preset": preset, "optimizer": {"name": optimizer} if optimizer else None}
        # the preset, then the optimizer (it says how the file's optimizer settings read), then the file
        config = config.updated({k: v for k, v in first.items() if v is not None})
        if config_file is not None:
            config = config.updated(_read_config(config_file, task, optimizer))
        if contact_implicit:
            config = task_.contact_implicit_config(config)
        problem = build_problem(apply_overrides(config, overrides))
        check_memory(problem)
        return problem, resolve_backend(problem.config.backend)[1]  # what auto picked; missing extras fail here
    except (ConfigError, PlanError, ValueError, MemoryError) as err:
        fail(str(err))


def _run(problem, quiet: bool):
    """Solve `problem` with progress; SIGTERM (`kill PID`) stops after the current iteration and
    saves, as Ctrl-C does."""
    from zoco import solver
    from zoco.outputs.progress import SolveProgress

    display = None if quiet else SolveProgress(problem.config)
    try:
        with sigterm_as_ctrl_c():
            return solver.run(problem, on_iteration=display.update if display else None)
    except KeyboardInterrupt:
        fail("interrupted before the first iteration finished; nothing to save")
    finally:
        if display:
            display.close()


def _read_config(path: Path, task: str, optimizer: str | None) -> dict:
    from zoco.config import read_config_file

    changes = read_config_file(path)
    if changes.get("task", task) != task:
        fail(f"{path} is a config for task {changes['task']!r}, not {task!r}")
    section = changes.get("optimizer")
    named = section.get("name") if isinstance(section, dict) else None
    if optimizer is not None and named not in (None, optimizer):
        fail(f"--optimizer {optimizer}, but {path} sets optimizer.name {named!r}: choose one")
    if optimizer is not None and isinstance(section, (dict, type(None))):  # after a preset the file names
        changes["optimizer"] = {**(section or {}), "name": optimizer}
    return changes
