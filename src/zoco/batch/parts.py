"""The part-file protocol between a batch's job processes and its single dataset writer.

A job process writes its outcome atomically to ``DATASET.parts/<job_id>.npz`` (a temporary file
renamed into place), so that the writer, the only process that opens the HDF5 file, sees either no
part or a complete one; the writer appends it and then deletes it. A kill at any moment leaves
either a part (committed on the next run) or nothing (the job reruns, reproducing the same result).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from zoco.outputs.dataset import Entry


def parts_dir(out: str | Path) -> Path:
    """Where jobs leave their outcomes before they are in the dataset: ``DATASET.parts``."""
    out = Path(out)
    return out.with_name(out.name + ".parts")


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
        history = data.get("__history__")
        arrays = {k: data[k] for k in data.files if not k.startswith("__")}
    return Entry(meta["job_id"], meta["status"], meta["config"], meta["params"], meta["metrics"], arrays,
                 history, meta["plan"], meta["patch_names"], meta["error"], meta["host"])
