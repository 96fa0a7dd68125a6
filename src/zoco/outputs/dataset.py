"""Trajectory datasets in HDF5: the format (the writer is `dataset_writer`, the reader `dataset_reader`).

A dataset is one HDF5 file, readable with plain h5py (or any HDF5 reader)::

    /                        attrs: format = "zoco-dataset", format_version, zoco_version, spec (YAML text)
    /jobs                    table, one row per job of the spec(s) in spec order (columns: JOB_COLUMNS)
    /trajectories/<job_id>/  one group per finished job
        time                 (T + 1,)            s
        qpos, qvel           (T + 1, nq), (T + 1, nv)   row 0 is the initial state x_0
        ctrl                 (T, nu)             servo targets applied at each step
        knots                (s, nu)             spline knots (servo targets); knots_normalized in [-1, 1]
        planned_patch        (T, n_ee)           planned contact patch per foot (-1: swing)
        realized_patch       (T, n_ee)           realized contact patch per foot (-1: none)
        touching             (T, n_ee, n_patches) bool, foot i touches patch j
        robot_contacts       (T, n_robot_patches) robot bodies touching each forbidden-capable patch
        history              (K,) table, one row per iteration
        attrs: job_id, task, final_cost, mean_contact_error, feet, patch_names, and JSON strings
               config (the resolved SolveConfig), params (the job's grid values), metrics
               (`zoco.metrics.summarize`), plan (the contact plan as in a plan file)

Reading it without zoco::

    import h5py, json
    with h5py.File("runs/small.h5") as f:
        jobs = f["jobs"][:]                       # numpy structured array; strings are bytes
        for job_id in f["trajectories"]:
            g = f["trajectories"][job_id]
            qpos, ctrl = g["qpos"][:], g["ctrl"][:]
            params = json.loads(g.attrs["params"])

or with `zoco.outputs.dataset_reader.Dataset`. Timing fields (`is_timing`) naturally differ between
two runs of the same spec; everything else is identical (a seed fixes a trajectory).

Crash safety: the single writer opens the file only to append one entry, writes it under
``/staging``, moves it into ``/trajectories`` once complete, then marks its row done. On
reopening, leftover staging groups are dropped and rows are reconciled with the groups present, so
an interrupted write never shows up as an entry. If the file itself was damaged (a kill in the
middle of an HDF5 write), it is moved aside and rebuilt: the batch reruns the missing jobs, which
reproduces them; a stored trajectory that fails its checksums (fletcher32) is dropped and rerun. A
format 1 file (zoco 0.1) is upgraded in place when a batch next writes to it: its jobs table gains
the robot and optimizer columns and stores gait offsets as JSON.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import h5py
import numpy as np

FORMAT = "zoco-dataset"
FORMAT_VERSION = 2


def is_timing(name: str) -> bool:
    """Whether a metric, history or table field measures the run (durations ``*_s``, rates
    ``*_per_second``, the host) rather than the trajectory: those alone differ between two runs."""
    return name.endswith(("_s", "_per_second")) or name == "host"


_STR = h5py.string_dtype()
JOB_COLUMNS = np.dtype([
    ("job_id", _STR), ("status", _STR), ("task", _STR), ("robot", _STR), ("optimizer", _STR), ("gait", _STR),
    ("plan_file", _STR), ("period", "f8"), ("duty", "f8"), ("offsets", _STR), ("v_des", "f8", (3,)), ("seed", "i8"),
    ("samples", "i8"), ("iterations", "i8"), ("horizon", "i8"), ("knots", "i8"),
    ("final_cost", "f8"), ("mean_contact_error", "f8"), ("contact_errors", "i8"), ("forward_distance_m", "f8"),
    ("distance_m", "f8"), ("final_height_m", "f8"), ("min_height_m", "f8"), ("wall_time_s", "f8"),
    ("host", _STR), ("error", _STR), ("params", _STR), ("config", _STR),
])
"""The `/jobs` table. status: pending, done or failed; gait: the preset name, "custom", or "file"
(a plan file); offsets: the gait's phase offsets (JSON, null for a plan file); metrics are NaN (-1
for counts) until the job is done; params, config: JSON."""

JSON_COLUMNS = ("offsets", "params", "config")
METRIC_COLUMNS = ("final_cost", "mean_contact_error", "contact_errors", "forward_distance_m", "distance_m",
                  "final_height_m", "min_height_m", "wall_time_s")
ARRAYS = ("time", "qpos", "qvel", "ctrl", "knots", "knots_normalized", "planned_patch", "realized_patch",
          "touching", "robot_contacts")
"""The arrays of every trajectory group (shapes in the module docstring)."""


@dataclass
class Entry:
    """One job's outcome, as a worker hands it to the writer.

    Attributes:
        job_id: the job's content hash (see `zoco.batch.Job`).
        status: "done" or "failed".
        config: the resolved config as JSON data (threads left unset: results do not depend on it).
        params: the job's grid values.
        metrics: `zoco.metrics.summarize` of the solve (done only).
        arrays: the arrays listed in the module docstring (done only).
        history: `(K,)` structured array, one row per iteration (done only).
        plan: the contact plan as a plan-file mapping (done only).
        patch_names: scene patch names the patch indices refer to.
        error: why the job failed.
        host: machine that ran the job.
    """

    job_id: str
    status: str
    config: dict[str, Any]
    params: dict[str, Any]
    metrics: dict[str, Any] = field(default_factory=dict)
    arrays: dict[str, np.ndarray] = field(default_factory=dict)
    history: np.ndarray | None = None
    plan: dict[str, Any] | None = None
    patch_names: list[str] = field(default_factory=list)
    error: str = ""
    host: str = ""


def history_table(history: Sequence[dict[str, float]]) -> np.ndarray:
    """`(K,)` structured array of the solver's per-iteration records."""
    if not history:
        return np.zeros(0, dtype=[("iteration", "i8")])
    dtype = [(k, "i8" if isinstance(v, (int, np.integer)) else "f8") for k, v in history[0].items()]
    return np.array([tuple(r.values()) for r in history], dtype=dtype)


def open_file(path: str | Path, mode: str = "r", wait_s: float = 300.0) -> h5py.File:
    """`h5py.File(path, mode)`, waiting up to `wait_s` while another process holds a conflicting
    HDF5 file lock (the batch writer appending, or a reader open while the writer wants in)."""
    deadline = time.monotonic() + wait_s
    while True:
        try:
            return h5py.File(path, mode)
        except BlockingIOError:
            if time.monotonic() > deadline:
                raise BlockingIOError(f"{path} stays locked by another process (an open Dataset or h5py "
                                      f"reader?); close it") from None
            time.sleep(0.05)


def decoded(value: Any) -> str:
    """An HDF5 string (bytes or str) as str."""
    return value.decode() if isinstance(value, bytes) else str(value)
