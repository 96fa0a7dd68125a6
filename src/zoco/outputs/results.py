"""Result directories: writing a solve's outputs and reading them back.

A result directory holds:

- ``config.yaml``: the exact resolved config (``zoco solve TASK --config`` on it reproduces the run);
- ``plan.yaml``: the contact plan;
- ``trajectory.npz``: arrays of the best trajectory (see `SolveResult.trajectory`);
- ``metrics.json``: summary numbers (see `zoco.metrics`);
- ``history.csv``: one row per iteration;
- ``contacts.png``: planned vs realized contacts per end-effector.
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import yaml

from zoco.config import SolveConfig, validate
from zoco.metrics import summarize
from zoco.pictures.charts import contact_chart
from zoco.problem import Problem, build_problem
from zoco.result import SolveResult


def write_result(result: SolveResult, out: Path) -> dict:
    """Write every output of `result` into `out` (created if needed); returns the metrics."""
    out.mkdir(parents=True, exist_ok=True)
    problem = result.problem
    # The plan saved beside it, not the file it came from (which may move, or be the installed
    # package's): config.yaml re-runs from wherever the result directory goes.
    saved = result.config if result.config.plan_file is None else result.config.updated({"plan_file": "plan.yaml"})
    saved.save(out / "config.yaml")
    problem.plan.save(out / "plan.yaml")
    traj = result.trajectory()
    np.savez_compressed(out / "trajectory.npz", **traj)
    summary = summarize(result)
    (out / "metrics.json").write_text(json.dumps(summary, indent=2))
    write_history(result.history, out / "history.csv")
    contact_chart(traj["planned_patch"], traj["realized_patch"], problem.plan.end_effectors,
                  problem.compiled.patch_names, [p.rgba for p in problem.compiled.scene.patches],
                  problem.model.opt.timestep, out / "contacts.png",
                  title=f"{result.config.task}: mean contact error {summary['mean_contact_error']:.3f}")
    return summary


def write_history(history: list[dict[str, float]], path: Path) -> None:
    if not history:
        path.write_text("")
        return
    with path.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(history[0]))
        writer.writeheader()
        writer.writerows(history)


@dataclass
class LoadedResult:
    """A result directory read back, with its rebuilt model.

    Attributes:
        path: the directory.
        config: its config.
        problem: the `Problem` rebuilt from the config (model, compiled scene).
        traj: the arrays of ``trajectory.npz`` (see `SolveResult.trajectory`).
        metrics: ``metrics.json``.
        history: ``history.csv`` rows, numbers as floats.
    """

    path: Path
    config: SolveConfig
    problem: Problem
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
    path = Path(path)
    missing = [n for n in ("config.yaml", "trajectory.npz") if not (path / n).is_file()]
    if missing:
        raise FileNotFoundError(f"{path} is not a result directory: missing {', '.join(missing)}")
    data = yaml.safe_load((path / "config.yaml").read_text())
    if (path / "plan.yaml").is_file():
        data["plan_file"] = str(path / "plan.yaml")  # the saved plan, wherever the original file went
    config = validate(data, str(path / "config.yaml"))
    with np.load(path / "trajectory.npz") as npz:
        traj = {k: npz[k] for k in npz.files}
    metrics = json.loads((path / "metrics.json").read_text()) if (path / "metrics.json").is_file() else {}
    # The model does not depend on the optimizer's initial mean: a warm-started result loads without its source.
    problem = build_problem(config.updated({"warm_start": None}), visual=True)
    return LoadedResult(path, config, problem, traj, metrics, read_history(path / "history.csv"))


def read_history(path: Path) -> list[dict[str, float]]:
    """Rows of ``history.csv`` (empty if absent)."""
    if not path.is_file() or not path.read_text().strip():
        return []
    with path.open(newline="") as f:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]
