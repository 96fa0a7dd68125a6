"""The single process that appends to a dataset (format: `zoco.outputs.dataset`)."""

from __future__ import annotations

import json
import os
import time
from collections.abc import Sequence
from importlib.metadata import version
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from zoco.config import GaitConfig, validate
from zoco.gaits import GAITS
from zoco.outputs.dataset import ARRAYS, FORMAT, FORMAT_VERSION, JOB_COLUMNS, METRIC_COLUMNS, Entry, decoded, open_file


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
        damaged = [job_id for job_id, group in groups.items() if not _intact(group)]
        for job_id in damaged:
            del groups[job_id]
        if damaged:
            self.notes.append(f"{len(damaged)} stored trajectories failed their checksums and rerun: {damaged[:5]}")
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


def _intact(group: h5py.Group) -> bool:
    """Whether every array and the attributes of a stored trajectory read back (fletcher32 checksums)."""
    try:
        for name in (*ARRAYS, "history"):
            group[name][()]
        _entry_data(group)
    except (OSError, KeyError, ValueError, TypeError):
        return False
    return True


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


def _zoco_version() -> str:
    return version("zoco")
