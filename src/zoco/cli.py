"""The ``zoco`` command line."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Optional

import typer
from rich.console import Console
from rich.markup import escape

from zoco.config import ConfigError, read_config_file
from zoco.plan import PlanError

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="Contact-explicit zero-order trajectory optimization of the Go2 in MuJoCo.")
console = Console(stderr=True)


def _fail(message: str) -> None:
    console.print(f"[bold red]error:[/] {escape(message)}", soft_wrap=True, highlight=False)
    raise typer.Exit(2)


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
    backend: Optional[str] = typer.Option(None, "--backend", help="rollout backend: cpu"),
    plan: Optional[Path] = typer.Option(None, "--plan", help="contact plan file (YAML/JSON) replacing the task's"),
    contact_implicit: bool = typer.Option(False, "--contact-implicit",
                                          help="the task's contact-implicit baseline (gap: w_C = 0, w_floor = 7.5)"),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="no progress display"),
) -> None:
    """Optimize a trajectory for TASK and write a result directory."""
    from zoco import outputs, solver, tasks

    try:
        config = tasks.get_task(task).default_config()
        if config_file is not None:
            changes = read_config_file(config_file)
            if changes.get("task", task) != task:
                _fail(f"{config_file} is a config for task {changes['task']!r}, not {task!r}")
            config = config.updated(changes)
        if contact_implicit:
            config = tasks.contact_implicit(config)
        config = solver.apply_overrides(config, {
            "samples": samples, "iterations": iterations, "seed": seed, "threads": threads, "backend": backend,
            "plan_file": str(plan) if plan else None})
        problem = solver.build_problem(config)
    except (ConfigError, PlanError, ValueError) as err:
        _fail(str(err))
    variant = "-implicit" if contact_implicit else ""
    out = out or Path("runs") / f"{task}{variant}-seed{config.seed}-{time.strftime('%Y%m%d-%H%M%S')}"
    console.print(f"[bold]{task}[/]: N={config.cem.samples} K={config.cem.iterations} seed={config.seed} "
                  f"backend={config.backend} -> {out}")
    display = None if quiet else outputs.ProgressDisplay(config)
    try:
        result = solver.run(problem, on_iteration=display.update if display else None)
    except KeyboardInterrupt:
        _fail("interrupted before the first iteration finished; nothing to save")
    finally:
        if display:
            display.close()
    summary = outputs.write_result(result, out)
    console.print(f"mean contact error {summary['mean_contact_error']:.3f}  distance {summary['distance_m']:.2f} m  "
                  f"cost {summary['final_cost']:.1f}  {summary['wall_time_s']:.1f} s  "
                  f"{summary['rollouts_per_second']:.0f} rollouts/s")
    console.print(f"results in {out}")
    if result.interrupted:
        console.print(f"[yellow]interrupted after {result.iterations_done} iterations; best result so far saved[/]")
        raise typer.Exit(130)


def main() -> None:
    app()


if __name__ == "__main__":
    main()
