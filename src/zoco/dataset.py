"""Trajectory datasets in HDF5: the writer `zoco batch` uses, and the loader.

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
        history              (K,) table, one row per CEM iteration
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

or with `Dataset` below. Timing fields (`is_timing`) naturally differ between two runs of the
same spec; everything else is identical (a seed fixes a trajectory).

Crash safety: the single writer opens the file only to append one entry, writes it under
``/staging``, moves it into ``/trajectories`` once complete, then marks its row done. On
reopening, leftover staging groups are dropped and rows are reconciled with the groups present, so
an interrupted write never shows up as an entry. If the file itself was damaged (a kill in the
middle of an HDF5 write), it is moved aside and rebuilt: the batch reruns the missing jobs, which
reproduces them.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import h5py
import numpy as np

if TYPE_CHECKING:
    from zoco.batch import Job

FORMAT = "zoco-dataset"
FORMAT_VERSION = 1


def is_timing(name: str) -> bool:
    """Whether a metric, history or table field measures the run (durations ``*_s``, rates
    ``*_per_second``, the host) rather than the trajectory: those alone differ between two runs."""
    return name.endswith(("_s", "_per_second")) or name == "host"


_STR = h5py.string_dtype()
JOB_COLUMNS = np.dtype([
    ("job_id", _STR), ("status", _STR), ("task", _STR), ("gait", _STR), ("plan_file", _STR),
    ("period", "f8"), ("duty", "f8"), ("offsets", "f8", (4,)), ("v_des", "f8", (3,)), ("seed", "i8"),
    ("samples", "i8"), ("iterations", "i8"), ("horizon", "i8"), ("knots", "i8"),
    ("final_cost", "f8"), ("mean_contact_error", "f8"), ("contact_errors", "i8"), ("forward_distance_m", "f8"),
    ("distance_m", "f8"), ("final_height_m", "f8"), ("min_height_m", "f8"), ("wall_time_s", "f8"),
    ("host", _STR), ("error", _STR), ("params", _STR), ("config", _STR),
])
"""The `/jobs` table. status: pending, done or failed; gait: the preset name, "custom", or "file"
(a plan file); metrics are NaN (-1 for counts) until the job is done; params, config: JSON."""

_METRIC_COLUMNS = ("final_cost", "mean_contact_error", "contact_errors", "forward_distance_m", "distance_m",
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
        history: `(K,)` structured array, one row per CEM iteration (done only).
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


# ---- per-job part files --------------------------------------------------------------------------
def write_part(parts_dir: Path, entry: Entry) -> Path:
    """Write `entry` to ``parts_dir/<job_id>.npz`` atomically (a temporary file renamed into place),
    so a reader sees either no part or a complete one."""
    final = parts_dir / f"{entry.job_id}.npz"
    tmp = parts_dir / f".{entry.job_id}.{os.getpid()}.tmp"
    meta = {"job_id": entry.job_id, "status": entry.status, "config": entry.config, "params": entry.params,
            "metrics": entry.metrics, "plan": entry.plan, "patch_names": entry.patch_names,
            "error": entry.error, "host": entry.host}
    extra = {"__meta__": np.array(json.dumps(meta))}
    if entry.history is not None:
        extra["__history__"] = entry.history
    with tmp.open("wb") as f:
        np.savez(f, **entry.arrays, **extra)
    os.replace(tmp, final)
    return final


def read_part(path: Path) -> Entry:
    with np.load(path, allow_pickle=False) as data:
        meta = json.loads(str(data["__meta__"]))
        history = data["__history__"] if "__history__" in data else None
        arrays = {k: data[k] for k in data.files if not k.startswith("__")}
    return Entry(meta["job_id"], meta["status"], meta["config"], meta["params"], meta["metrics"], arrays,
                 history, meta["plan"], meta["patch_names"], meta["error"], meta["host"])


# ---- writer --------------------------------------------------------------------------------------
class DatasetWriter:
    """The single process that appends to a dataset file.

    The file is open only while a job is appended, so that readers (``zoco dataset info``, a
    `Dataset`) can look at it during a batch, and so that a kill between two appends, by far the
    likeliest moment, finds it closed and consistent.

    Args:
        path: the HDF5 file (created if missing).
        jobs: the spec's jobs; those without a row get a pending one, in this order.
        spec_text: the spec, stored in the root attributes.

    Attributes:
        notes: what opening repaired, for the user.
    """

    def __init__(self, path: str | Path, jobs: Sequence["Job"], spec_text: str = ""):
        self.path = Path(path)
        self.notes: list[str] = []
        with self._open() as f:
            f.attrs["spec"] = spec_text
            rows = f["jobs"][:]
            self._row = {_text(r["job_id"]): i for i, r in enumerate(rows)}
            self._status = {_text(r["job_id"]): _text(r["status"]) for r in rows}
            self._reconcile(f)
            new = [j for j in jobs if j.job_id not in self._row]
            if new:
                start = len(self._row)
                f["jobs"].resize((start + len(new),))
                f["jobs"][start:] = np.concatenate([_row(_job_data(j)) for j in new])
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
                self._set_row(f, {"job_id": job_id, "status": "pending", "config": json.loads(_text(row["config"])),
                                  "params": json.loads(_text(row["params"]))})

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
    return {"job_id": _text(a["job_id"]), "status": "done", "config": json.loads(a["config"]),
            "params": json.loads(a["params"]), "metrics": json.loads(a["metrics"]), "host": _text(a["host"])}


def _job_data(job: "Job") -> dict[str, Any]:
    return {"job_id": job.job_id, "status": "pending", "config": job.config.model_dump(mode="json"),
            "params": job.params}


def _row(data: dict[str, Any]) -> np.ndarray:
    """`(1,)` table row from a job's id, status, config, params and (when done) metrics."""
    from zoco.config import GaitConfig
    from zoco.plan import GAITS

    c, m = data["config"], data.get("metrics") or {}
    row = np.zeros(1, dtype=JOB_COLUMNS)[0]
    gait = c.get("gait")
    if c.get("plan_file"):
        row["gait"], row["period"], row["duty"], row["offsets"] = "file", np.nan, np.nan, np.nan
    else:
        row["gait"] = next((name for name, g in GAITS.items() if gait == GaitConfig.of(g).model_dump(mode="json")),
                           "custom")
        row["period"], row["duty"], row["offsets"] = gait["period"], gait["duty"], gait["offsets"]
    row["job_id"], row["status"], row["task"] = data["job_id"], data["status"], c["task"]
    row["plan_file"] = c.get("plan_file") or ""
    row["v_des"], row["seed"], row["horizon"], row["knots"] = c["v_des"], c["seed"], c["horizon"], c["knots"]
    row["samples"], row["iterations"] = c["cem"]["samples"], c["cem"]["iterations"]
    for name in _METRIC_COLUMNS:
        row[name] = m.get(name, -1 if name == "contact_errors" else np.nan)
    row["host"], row["error"] = data.get("host", ""), data.get("error", "")
    row["params"], row["config"] = json.dumps(data["params"]), json.dumps(c)
    return np.array([row], dtype=JOB_COLUMNS)


def _text(value: Any) -> str:
    return value.decode() if isinstance(value, bytes) else str(value)


def _zoco_version() -> str:
    from zoco import __version__

    return __version__


# ---- loader --------------------------------------------------------------------------------------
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
        history: `(K,)` structured array, one row per CEM iteration.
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


class Dataset:
    """Read a dataset that `zoco batch` wrote.

    Example:
        >>> from zoco.dataset import Dataset
        >>> with Dataset("runs/small.h5") as ds:
        ...     print(len(ds), ds.jobs()[0]["status"])
        ...     for traj in ds:                     # finished jobs, in spec order
        ...         states, controls = traj["qpos"], traj["ctrl"]
        ...     good = [t for t in ds if t.mean_contact_error <= 0.1]
    """

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self._file = open_file(self.path, "r")
        if self._file.attrs.get("format") != FORMAT:
            self._file.close()
            raise ValueError(f"{self.path} is not a zoco dataset")
        self._rows = self._file["jobs"][:]
        groups = self._file["trajectories"]
        self.ids: list[str] = [j for j in (_text(r["job_id"]) for r in self._rows) if j in groups]
        """Job ids of the finished trajectories, in spec order."""

    def jobs(self) -> list[dict[str, Any]]:
        """The jobs table as one dict per job (strings decoded, params and config parsed)."""
        out = []
        for r in self._rows:
            row = {name: _text(r[name]) if JOB_COLUMNS[name] == _STR else r[name].tolist()
                   for name in JOB_COLUMNS.names}
            row["params"], row["config"] = json.loads(row["params"]), json.loads(row["config"])
            out.append(row)
        return out

    def __len__(self) -> int:
        return len(self.ids)

    def __iter__(self) -> Iterator[Trajectory]:
        return (self[j] for j in self.ids)

    def __getitem__(self, key: int | str) -> Trajectory:
        """The trajectory at position `key` of `ids`, or of job id `key`."""
        job_id = self.ids[key] if isinstance(key, int) else key
        g = self._file["trajectories"][job_id]
        a = g.attrs
        return Trajectory(job_id, json.loads(a["params"]), json.loads(a["config"]), json.loads(a["metrics"]),
                          json.loads(a["plan"]), [_text(p) for p in a["patch_names"]],
                          {name: g[name][()] for name in ARRAYS}, g["history"][()])

    @property
    def attrs(self) -> dict[str, Any]:
        return {k: _text(v) if isinstance(v, (bytes, str)) else v for k, v in self._file.attrs.items()}

    def close(self) -> None:
        self._file.close()

    def __enter__(self) -> "Dataset":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def summary(path: str | Path, max_contact_error: float = 0.1, bins: int = 10) -> dict[str, Any]:
    """What ``zoco dataset info`` shows: job counts by status, task and gait, success rate (done with
    mean contact error <= `max_contact_error`, over all jobs that ran), contact-error histogram
    (`bins` equal bins over [0, max]), cost spread, errors of failed jobs."""
    with Dataset(path) as ds:
        jobs = ds.jobs()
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
    }


def _spread(values: np.ndarray) -> dict[str, float]:
    if not values.size:
        return {"min": float("nan"), "median": float("nan"), "max": float("nan")}
    return {"min": float(values.min()), "median": float(np.median(values)), "max": float(values.max())}
