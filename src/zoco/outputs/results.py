"""Result directories: writing a solve's outputs and reading them back.

A result directory holds:

- ``config.yaml``: the exact resolved config (``zoco solve TASK --config`` on it reproduces the run);
- ``plan.yaml``: the contact plan;
- ``trajectory.npz``: arrays of the best trajectory (see `SolveResult.trajectory`);
- ``metrics.json``: summary numbers (see `zoco.metrics`);
- ``history.csv``: one row per iteration;
- ``contacts.png``: planned vs realized contacts per end-effector;
- ``manifest.json``: the files above with their sizes and checksums (`zoco.manifest`).

The directory is written whole into a temporary folder beside it and renamed into place, so a kill
at any moment leaves either the complete result or none; an existing result is replaced only when
asked (`check_out`, ``--force``), and then whole (its renders go with it).
"""

from __future__ import annotations

import csv
import json
import os
import shutil
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import yaml

from zoco.config import SolveConfig, validate
from zoco.manifest import verify, write_manifest
from zoco.metrics import summarize
from zoco.pictures.charts import contact_chart
from zoco.problem import Problem, build_problem
from zoco.result import SolveResult

RESULT_FILES = ("config.yaml", "plan.yaml", "trajectory.npz", "metrics.json", "history.csv", "contacts.png")


def check_out(out: Path, force: bool = False) -> None:
    """ValueError unless a result can be written to `out`: a new or empty directory, or (with
    `force`) one holding a result, under a folder that can be written. Checked before a solve."""
    _after_killed_writers(out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out} is a file, not a result directory")
    if out.is_dir() and any(out.iterdir()):
        if not (out / "config.yaml").is_file():
            raise ValueError(f"--out {out} is a folder with other files in it; choose a new or empty directory")
        if not force:
            raise ValueError(f"--out {out} already holds a result; --force replaces it whole (its renders too), or "
                             "choose another directory")
    parent = out.absolute().parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
        os.rmdir(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".check", dir=parent))  # what the writer will do
    except OSError as err:
        raise ValueError(f"cannot write the result to {out}: {err.strerror} ({parent})") from None


def write_result(result: SolveResult, out: Path, force: bool = False, extra: dict[str, str] | None = None) -> dict:
    """Write every output of `result` into the result directory `out`, atomically (module
    docstring), with the `extra` files (name -> text) beside them; returns the metrics. An existing
    result at `out` is replaced only with `force`."""
    check_out(out, force)
    parent = out.absolute().parent
    staging = parent / f".{out.name}.{os.getpid()}.partial"
    staging.mkdir()
    try:
        summary = _write_files(result, staging)
        for name, text in (extra or {}).items():
            (staging / name).write_text(text)
        write_manifest(staging, [*RESULT_FILES, *(extra or {})])
        if out.exists():
            old = parent / f".{out.name}.{os.getpid()}.old"
            os.replace(out, old)
            os.replace(staging, out)
            shutil.rmtree(old)
        else:
            os.replace(staging, out)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return summary


def _after_killed_writers(out: Path) -> None:
    """Undo what writers of `out` that were killed left behind (their process is gone): a staging
    folder is removed; a result moved aside to be replaced goes back where `out` is missing."""
    parent, name = out.absolute().parent, out.name
    for stale in sorted(parent.glob(f".{name}.*.partial")) + sorted(parent.glob(f".{name}.*.old")):
        pid = stale.name[len(name) + 2:].split(".")[0]
        if not pid.isdigit() or _alive(int(pid)):
            continue
        if stale.suffix == ".old" and not out.exists():
            os.replace(stale, out)
        else:
            shutil.rmtree(stale, ignore_errors=True)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _write_files(result: SolveResult, out: Path) -> dict:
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
    """Read a result directory written by ``zoco solve``, checked against its manifest, and rebuild
    its model; ValueError naming the file at fault."""
    path = Path(path)
    _after_killed_writers(path)
    verify(path)
    data = _read(path / "config.yaml", yaml.safe_load)
    if (path / "plan.yaml").is_file():
        data["plan_file"] = str(path / "plan.yaml")  # the saved plan, wherever the original file went
    config = validate(data, str(path / "config.yaml"))
    traj = _read(path / "trajectory.npz", _arrays)
    metrics = _read(path / "metrics.json", json.loads) if (path / "metrics.json").is_file() else {}
    # The model does not depend on the optimizer's initial mean: a warm-started result loads without its source.
    problem = build_problem(config.updated({"warm_start": None}), visual=True)
    return LoadedResult(path, config, problem, traj, metrics, read_history(path / "history.csv"))


def _arrays(path: Path) -> dict[str, np.ndarray]:
    with np.load(path, allow_pickle=False) as npz:
        return {k: npz[k] for k in npz.files}


def _read(path: Path, parse):
    """`parse` of the file's text (or of its path, for arrays); ValueError naming the file."""
    try:
        return parse(path) if parse is _arrays else parse(path.read_text())
    except (OSError, ValueError, yaml.YAMLError, zipfile.BadZipFile) as err:
        raise ValueError(f"{path}: cannot be read ({str(err)[:200]})") from None


def read_history(path: Path) -> list[dict[str, float]]:
    """Rows of ``history.csv`` (empty if absent)."""
    if not path.is_file() or not path.read_text().strip():
        return []
    with path.open(newline="") as f:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]
