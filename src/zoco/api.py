"""The Python API of ``zoco solve``: one call from a task name (or a config) to a result."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from zoco import solver
from zoco.config import SolveConfig
from zoco.outputs.progress import SolveProgress
from zoco.outputs.results import check_out, write_result
from zoco.problem import build_problem
from zoco.result import SolveResult
from zoco.tasks.registry import get_task


def solve(task: str = "trot", *, config: SolveConfig | None = None, out: str | Path | None = None,
          progress: bool = True, force: bool = False, **overrides: Any) -> SolveResult:
    """Solve `task` in one call (the Python API of ``zoco solve``).

    Args:
        task: task name (ignored when `config` is given).
        config: a full config; defaults to the task's.
        out: result directory to write (config, plan, arrays, metrics, figures); None writes nothing.
            Checked before the solve: an existing result there is replaced only with `force`.
        progress: show progress (a bar on a terminal, plain lines elsewhere).
        **overrides: shortcuts `samples`, `iterations`, `optimizer` (a name), `seed`, `threads`,
            `backend`, `robot`, or any top-level `SolveConfig` field.

    Example:
        >>> result = zoco.solve("trot", samples=64, iterations=3, out="runs/quick")
    """
    config = apply_overrides(config or get_task(task).default_config(), overrides)
    if out is not None:
        check_out(Path(out), force)
    problem = build_problem(config)
    display = SolveProgress(config) if progress else None
    try:
        result = solver.run(problem, on_iteration=display.update if display else None)
    finally:
        if display:
            display.close()
    if out is not None:
        write_result(result, Path(out), force)
    return result


OPTIMIZER_SHORTCUTS = {"samples": "samples", "iterations": "iterations", "optimizer": "name"}
"""Keyword (and command-line) shortcuts for fields of the ``optimizer:`` section."""


def apply_overrides(config: SolveConfig, overrides: dict[str, Any]) -> SolveConfig:
    """`config` with keyword shortcuts (samples, iterations, optimizer -> optimizer.*) and top-level
    fields applied; None values are left out."""
    changes = override_changes(overrides)
    return config.updated(changes) if changes else config


def override_changes(overrides: dict[str, Any]) -> dict[str, Any]:
    """Keyword shortcuts and top-level fields as config changes in a config file's form (the
    shortcuts under ``optimizer:``); None values are left out."""
    changes: dict[str, Any] = {}
    for key, value in overrides.items():
        if value is None:
            continue
        if key in OPTIMIZER_SHORTCUTS:
            changes.setdefault("optimizer", {})[OPTIMIZER_SHORTCUTS[key]] = value
        else:
            changes[key] = value
    return changes
