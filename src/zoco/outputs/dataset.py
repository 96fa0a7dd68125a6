"""Trajectory datasets in HDF5: the format, and the single writer that `zoco batch` appends with.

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

or with `zoco.outputs.dataset_reader.Dataset`. Timing fields (`is_timing`) naturally differ between two runs of the
same spec; everything else is identical (a seed fixes a trajectory).

Crash safety: the single writer opens the file only to append one entry, writes it under
``/staging``, moves it into ``/trajectories`` once complete, then marks its row done. On
reopening, leftover staging groups are dropped and rows are reconciled with the groups present, so
an interrupted write never shows up as an entry. If the file itself was damaged (a kill in the
middle of an HDF5 write), it is moved aside and rebuilt: the batch reruns the missing jobs, which
reproduces them. A format 1 file (zoco 0.1) is upgraded in place when a batch next writes to it:
its jobs table gains the robot and optimizer columns and stores gait offsets as JSON.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from importlib.metadata import version
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from zoco.config import GaitConfig, validate
from zoco.gaits import GAITS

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


class DatasetWriter:
    """The single process that appends to a dataset file.

    The file is open only while a job is appended, so that readers (``zoco dataset info``, a
    `Dataset`) can look at it during a batch, and so that a kill between two appends, by far the
    likeliest moment, finds it closed and consistent.

    Args:
        path: the HDF5 file (created if missing).
        jobs: the spec's jobs as pending entries; those without a row get one, in this order.
        spec_text: the spec, stored in the root attributes.

    Attributes:
        notes: what opening repaired, for the user.
    """

    def __init__(self, path: str | Path, jobs: Sequence[Entry], spec_text: str = ""):
        self.path = Path(path)
        self.notes: list[str] = []
        with self._open() as f:
            f.attrs["spec"] = spec_text
            rows = f["jobs"][:]
            self._row = {decoded(r["job_id"]): i for i, r in enumerate(rows)}
            self._status = {decoded(r["job_id"]): decoded(r["status"]) for r in rows}
            self._reconcile(f)
            new = [j for j in jobs if j.job_id not in self._row]
            if new:
                start = len(self._row)
                f["jobs"].resize((start + len(new),))
                f["jobs"][start:] = np.concatenate([_row(_entry_row(j)) for j in new])
                for i, j in enumerate(new):
                    self._row[j.job_id] = start + i
                    self._status[j.job_id] = "pending"

    def _open(self) -> h5py.File:
        if self.path.exists():
            if not h5py.is_hdf5(self.path):
                raise ValueError(f"{self.path} exists and is not a zoco dataset; choose another --out")
            try:
                f = open_file(self.path, "a")
            except BlockingIOError:
                raise
            except OSError as err:
                self._set_aside(str(err))
            else:
                if f.attrs.get("format") != FORMAT:
                    f.close()
                    raise ValueError(f"{self.path} exists and is not a zoco dataset; choose another --out")
                if "jobs" in f and "trajectories" in f:
                    if f["jobs"].dtype != JOB_COLUMNS:
                        self._upgrade(f)
                    return f
                f.close()
                self._set_aside("its jobs table or trajectories group is missing")
        # Created under a temporary name, so a crash here never leaves a file without its layout.
        self.path.parent.mkdir(parents=True, exist_ok=True)
        tmp = self.path.with_name(f".{self.path.name}.{os.getpid()}.tmp")
        with h5py.File(tmp, "w") as f:
            f.attrs.update(format=FORMAT, format_version=FORMAT_VERSION, zoco_version=_zoco_version())
            f.create_dataset("jobs", shape=(0,), maxshape=(None,), dtype=JOB_COLUMNS, chunks=(256,))
            f.create_group("trajectories")
        os.replace(tmp, self.path)
        return open_file(self.path, "a")

    def _upgrade(self, f: h5py.File) -> None:
        """Rewrite an older jobs table in the current columns (module docstring)."""
        old = f["jobs"][:]
        rows = [_row({**{name: decoded(r[name]) for name in ("job_id", "status", "host", "error")},
                      "config": json.loads(decoded(r["config"])), "params": json.loads(decoded(r["params"])),
                      "metrics": {name: r[name] for name in METRIC_COLUMNS}}) for r in old]
        del f["jobs"]
        f.create_dataset("jobs", data=np.concatenate(rows) if rows else np.zeros(0, JOB_COLUMNS), maxshape=(None,),
                         dtype=JOB_COLUMNS, chunks=(256,))
        f.attrs["format_version"] = FORMAT_VERSION
        self.notes.append(f"upgraded {self.path} to dataset format {FORMAT_VERSION} (robot and optimizer columns)")

    def _set_aside(self, why: str) -> None:
        aside = self.path.with_name(f"{self.path.name}.damaged-{time.strftime('%Y%m%d-%H%M%S')}")
        os.replace(self.path, aside)
        self.notes.append(f"{self.path} is damaged ({why}); moved it to {aside} and started a new dataset "
                          f"(finished jobs whose entries were lost are rerun)")

    def _reconcile(self, f: h5py.File) -> None:
        """Drop half-written entries; make rows agree with the entries present."""
        if "staging" in f:
            self.notes.append(f"dropped {len(f['staging'])} half-written entr(ies)")
            del f["staging"]
        groups = f["trajectories"]
        for job_id, group in groups.items():
            if self._status.get(job_id) != "done":
                self._set_row(f, _entry_data(group))
        for job_id, status in list(self._status.items()):
            if status == "done" and job_id not in groups:
                row = f["jobs"][self._row[job_id]]
                self._set_row(f, {"job_id": job_id, "status": "pending", "config": json.loads(decoded(row["config"])),
                                  "params": json.loads(decoded(row["params"]))})

    def status(self, job_id: str) -> str:
        """pending, done or failed."""
        return self._status[job_id]

    def commit(self, entry: Entry) -> bool:
        """Add `entry` (a trajectory, or a failed job's row); False if the job was already done."""
        if self._status.get(entry.job_id) == "done":
            return False
        with open_file(self.path, "a") as f:
            if entry.status == "done":
                # Complete under /staging first: only a finished entry ever appears in /trajectories.
                _write_group(f.require_group("staging").create_group(entry.job_id), entry)
                f.move(f"staging/{entry.job_id}", f"trajectories/{entry.job_id}")
                del f["staging"]
            self._set_row(f, {"job_id": entry.job_id, "status": entry.status, "config": entry.config,
                              "params": entry.params, "metrics": entry.metrics, "error": entry.error,
                              "host": entry.host})
        return True

    def _set_row(self, f: h5py.File, data: dict[str, Any]) -> None:
        job_id, table = data["job_id"], f["jobs"]
        if job_id not in self._row:
            self._row[job_id] = len(self._row)
            table.resize((len(self._row),))
        table[self._row[job_id]] = _row(data)[0]
        self._status[job_id] = data["status"]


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


def _write_group(group: h5py.Group, entry: Entry) -> None:
    for name in ARRAYS:
        value = np.asarray(entry.arrays[name])
        # gzip (in every HDF5 build) shrinks the int/bool arrays; fletcher32 makes damage loud.
        group.create_dataset(name, data=value, compression="gzip" if value.size else None,
                             fletcher32=bool(value.size))
    group.create_dataset("history", data=entry.history)
    m = entry.metrics
    group.attrs.update(
        job_id=entry.job_id, task=entry.config["task"], final_cost=m["final_cost"],
        mean_contact_error=m["mean_contact_error"], feet=list(entry.plan["feet"]), patch_names=entry.patch_names,
        config=json.dumps(entry.config), params=json.dumps(entry.params), metrics=json.dumps(m),
        plan=json.dumps(entry.plan), host=entry.host)


def _entry_data(group: h5py.Group) -> dict[str, Any]:
    a = group.attrs
    return {"job_id": decoded(a["job_id"]), "status": "done", "config": json.loads(a["config"]),
            "params": json.loads(a["params"]), "metrics": json.loads(a["metrics"]), "host": decoded(a["host"])}


def _entry_row(entry: Entry) -> dict[str, Any]:
    return {"job_id": entry.job_id, "status": entry.status, "config": entry.config, "params": entry.params,
            "metrics": entry.metrics, "error": entry.error, "host": entry.host}


def _row(data: dict[str, Any]) -> np.ndarray:
    """`(1,)` table row from a job's id, status, config (any format's: it is read as a
    `SolveConfig`), params and (when done) metrics."""
    c, m = validate(data["config"], f"job {data['job_id']}").model_dump(mode="json"), data.get("metrics") or {}
    row = np.zeros(1, dtype=JOB_COLUMNS)[0]
    gait = c.get("gait")
    if c.get("plan_file"):
        row["gait"], row["period"], row["duty"], row["offsets"] = "file", np.nan, np.nan, "null"
    else:
        row["gait"] = next((name for name, g in GAITS.items() if gait == GaitConfig.of(g).model_dump(mode="json")),
                           "custom")
        row["period"], row["duty"], row["offsets"] = gait["period"], gait["duty"], json.dumps(gait["offsets"])
    row["job_id"], row["status"], row["task"] = data["job_id"], data["status"], c["task"]
    row["robot"], row["optimizer"] = c["robot"], c["optimizer"]["name"]
    row["plan_file"] = c.get("plan_file") or ""
    row["v_des"], row["seed"], row["horizon"], row["knots"] = c["v_des"], c["seed"], c["horizon"], c["knots"]
    row["samples"], row["iterations"] = c["optimizer"]["samples"], c["optimizer"]["iterations"]
    for name in METRIC_COLUMNS:
        row[name] = m.get(name, -1 if name == "contact_errors" else np.nan)
    row["host"], row["error"] = data.get("host", ""), data.get("error", "")
    row["params"], row["config"] = json.dumps(data["params"]), json.dumps(c)
    return np.array([row], dtype=JOB_COLUMNS)


def decoded(value: Any) -> str:
    """An HDF5 string (bytes or str) as str."""
    return value.decode() if isinstance(value, bytes) else str(value)


def _zoco_version() -> str:
    return version("zoco")
