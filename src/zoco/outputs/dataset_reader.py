"""Reading the trajectory datasets that `zoco batch` writes (`zoco.outputs.dataset` has the format)."""

from __future__ import annotations

import json
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from zoco.outputs.dataset import ARRAYS, FORMAT, JSON_COLUMNS, decoded, open_file


@dataclass
class Trajectory:
    """One dataset entry. `traj["qpos"]` etc. give the arrays (shapes in the module docstring).

    Attributes:
        job_id: the job's content hash.
        params: the job's grid values.
        config: the resolved `SolveConfig` as JSON data (`SolveConfig.model_validate(config)` rebuilds it).
        metrics: summary numbers (`zoco.metrics.summarize`).
        plan: the contact plan as a plan-file mapping (`ContactPlan.from_dict(plan)` rebuilds it).
        patch_names: names of the patches that patch indices refer to.
        arrays: name -> array.
        history: `(K,)` structured array, one row per iteration.
    """

    job_id: str
    params: dict[str, Any]
    config: dict[str, Any]
    metrics: dict[str, Any]
    plan: dict[str, Any]
    patch_names: list[str]
    arrays: dict[str, np.ndarray]
    history: np.ndarray

    def __getitem__(self, name: str) -> np.ndarray:
        return self.arrays[name]

    @property
    def cost(self) -> float:
        return self.metrics["final_cost"]

    @property
    def mean_contact_error(self) -> float:
        return self.metrics["mean_contact_error"]

    @property
    def survival(self) -> float | None:
        """The share of the spec's `robustness` draws the trajectory survived open loop (no fall);
        None where the spec had no ``robustness:`` section."""
        return self.metrics.get("robustness", {}).get("survival")


class Dataset:
    """Read a dataset that `zoco batch` wrote (any format version).

    Example:
        >>> from zoco.outputs.dataset_reader import Dataset
        >>> with Dataset("runs/small.h5") as ds:
        ...     print(len(ds), ds.jobs()[0]["status"])
        ...     for traj in ds:                     # finished jobs, in spec order
        ...         states, controls = traj["qpos"], traj["ctrl"]
        ...     good = [t for t in ds if t.mean_contact_error <= 0.1]
        ...     robust = [t for t in ds if t.survival == 1.0]   # with a spec's robustness: section
    """

    def __init__(self, path: str | Path):
        self.path = Path(path)
        if not self.path.is_file() or not h5py.is_hdf5(self.path):
            raise ValueError(f"{self.path} is not a zoco dataset (not an HDF5 file)")
        self._file = open_file(self.path, "r")
        if self._file.attrs.get("format") != FORMAT:
            self._file.close()
            raise ValueError(f"{self.path} is not a zoco dataset")
        if "jobs" not in self._file or "trajectories" not in self._file:
            self._file.close()
            raise ValueError(f"{self.path} has no jobs table or trajectories group: a damaged zoco dataset "
                             "(a batch run on it moves it aside and starts a new one)")
        self._rows = self._file["jobs"][:]
        groups = self._file["trajectories"]
        self.ids: list[str] = [j for j in (decoded(r["job_id"]) for r in self._rows) if j in groups]
        """Job ids of the finished trajectories, in spec order."""

    def jobs(self) -> list[dict[str, Any]]:
        """The jobs table as one dict per job (strings decoded, the JSON columns parsed)."""
        names, strings = self._rows.dtype.names, h5py.check_string_dtype
        out = []
        for r in self._rows:
            row = {name: decoded(r[name]) if strings(self._rows.dtype[name]) else r[name].tolist() for name in names}
            for name in JSON_COLUMNS:
                if isinstance(row.get(name), str):
                    row[name] = json.loads(row[name])
            out.append(row)
        return out

    def __len__(self) -> int:
        return len(self.ids)

    def __iter__(self) -> Iterator[Trajectory]:
        return (self[j] for j in self.ids)

    def metrics(self, job_id: str) -> dict[str, Any]:
        """The summary numbers of finished job `job_id`, without reading its arrays."""
        return json.loads(self._file["trajectories"][job_id].attrs["metrics"])

    def __getitem__(self, key: int | str) -> Trajectory:
        """The trajectory at position `key` of `ids`, or of job id `key`."""
        job_id = self.ids[key] if isinstance(key, int) else key
        g = self._file["trajectories"][job_id]
        a = g.attrs
        return Trajectory(job_id, json.loads(a["params"]), json.loads(a["config"]), json.loads(a["metrics"]),
                          json.loads(a["plan"]), [decoded(p) for p in a["patch_names"]],
                          {name: g[name][()] for name in ARRAYS}, g["history"][()])

    @property
    def attrs(self) -> dict[str, Any]:
        return {k: decoded(v) if isinstance(v, (bytes, str)) else v for k, v in self._file.attrs.items()}

    def close(self) -> None:
        self._file.close()

    def __enter__(self) -> Dataset:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def summary(path: str | Path, max_contact_error: float = 0.1, bins: int = 10) -> dict[str, Any]:
    """What ``zoco dataset info`` shows: job counts by status, task and gait, success rate (done with
    mean contact error <= `max_contact_error`, over all jobs that ran), contact-error histogram
    (`bins` equal bins over [0, max]), cost spread, errors of failed jobs."""
    with Dataset(path) as ds:
        jobs = ds.jobs()
        checked = [m["robustness"] for m in map(ds.metrics, ds.ids) if "robustness" in m]
    status = {s: sum(j["status"] == s for j in jobs) for s in ("done", "failed", "pending")}
    done = [j for j in jobs if j["status"] == "done"]
    errors = np.array([j["mean_contact_error"] for j in done])
    costs = np.array([j["final_cost"] for j in done])
    ran = status["done"] + status["failed"]
    successes = int((errors <= max_contact_error).sum())
    counts, edges = np.histogram(errors, bins=bins, range=(0.0, max(float(errors.max(initial=0.0)), 1e-9)))
    tasks: dict[str, int] = {}
    gaits: dict[str, int] = {}
    for j in jobs:
        tasks[j["task"]] = tasks.get(j["task"], 0) + 1
        gaits[j["gait"]] = gaits.get(j["gait"], 0) + 1
    return {
        "path": str(path), "size_bytes": Path(path).stat().st_size, "jobs": len(jobs), "status": status,
        "tasks": tasks, "gaits": gaits, "max_contact_error": max_contact_error, "successes": successes,
        "success_rate": successes / ran if ran else float("nan"),
        "contact_error": _spread(errors), "cost": _spread(costs),
        "histogram": {"edges": edges.tolist(), "counts": counts.tolist()},
        "failures": [(j["job_id"], j["error"]) for j in jobs if j["status"] == "failed"],
        "robustness": _robustness(checked),
    }


def _robustness(checked: list[dict[str, Any]]) -> dict[str, Any] | None:
    """Over the trajectories replayed on drawn plants: how many, the draws each, how many survived
    every draw, the mean survival and the draws' mean realized contact error; None if none was."""
    if not checked:
        return None
    return {"trajectories": len(checked), "draws": sorted({c["draws"] for c in checked}),
            "survived_all": sum(c["survival"] == 1.0 for c in checked),
            "mean_survival": float(np.mean([c["survival"] for c in checked])),
            "mean_contact_error": float(np.mean([np.mean(c["contact_errors"]) for c in checked]))}


def _spread(values: np.ndarray) -> dict[str, float]:
    if not values.size:
        return {"min": float("nan"), "median": float("nan"), "max": float("nan")}
    return {"min": float(values.min()), "median": float(np.median(values)), "max": float(values.max())}
