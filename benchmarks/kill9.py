"""kill -9 at random moments of solves and of a batch: nothing that a later command trusts wrongly.

Solves: `zoco solve trot` (small N, K) is killed after a random delay, again and again; after each
kill the result directory must be absent or complete (its manifest verifies and `load_result`
reads it), and an earlier complete result at the same place must survive a killed `--force`
rewrite or be replaced whole. Batch: one spec is run under repeated kills until it completes, and
the dataset must equal an uninterrupted run's in every field but the timings.

    python benchmarks/kill9.py [--kills 20] [--seed 0]
"""

from __future__ import annotations

import argparse
import json
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

from zoco.manifest import verify
from zoco.outputs.dataset import is_timing
from zoco.outputs.dataset_reader import Dataset
from zoco.outputs.results import load_result

ZOCO = [sys.executable, "-c", "from zoco.cli import main; main()"]
SPEC = {"task": "trot", "base": {"horizon": 40, "knots": 6, "optimizer": {"samples": 16, "iterations": 8}},
        "grid": {"gait": ["trot", "pronk", "bound"], "seed": {"range": 8}}}


def kill_after(argv: list[str], delay: float) -> int | None:
    """Run `argv`, SIGKILL it after `delay` s; its exit status if it finished first, else None."""
    process = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        return process.wait(timeout=delay)
    except subprocess.TimeoutExpired:
        process.send_signal(signal.SIGKILL)
        process.wait()
        return None


def solves(folder: Path, kills: int, rng: random.Random) -> dict[str, int]:
    """Kill solves writing to one directory (with --force after the first success); check it each time."""
    out, counts = folder / "run", {"killed": 0, "finished": 0, "absent": 0, "complete": 0}
    argv = [*ZOCO, "solve", "trot", "-n", "8", "-k", "8", "--threads", "1", "--quiet", "-o", str(out)]
    while counts["killed"] < kills:
        previous = (out / "manifest.json").read_text() if out.exists() else None
        status = kill_after(argv + (["--force"] if out.exists() else []), rng.uniform(1.0, 6.0))
        counts["killed" if status is None else "finished"] += 1
        if not out.exists():
            assert previous is None, "a killed --force rewrite lost the previous result"
            counts["absent"] += 1
            continue
        verify(out)  # complete, or refused: never trusted half-written
        load_result(out)
        counts["complete"] += 1
    return counts


def _table(path: Path) -> tuple[list, dict]:
    with Dataset(path) as ds:
        rows = [{k: v for k, v in r.items() if not is_timing(k)} for r in ds.jobs()]
        arrays = {j: {name: ds[j][name] for name in ("qpos", "ctrl", "realized_patch")} for j in ds.ids}
    return rows, arrays


def batch(folder: Path, kills: int, rng: random.Random) -> dict[str, int]:
    """Kill a batch `kills` times, resume it to the end, compare with an uninterrupted run."""
    spec = folder / "spec.yaml"
    spec.write_text(yaml.safe_dump(SPEC))
    reference, data = folder / "reference.h5", folder / "killed.h5"
    subprocess.run([*ZOCO, "batch", str(spec), "-o", str(reference), "--quiet"], check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    counts = {"killed": 0, "finished early": 0}
    for _ in range(kills):
        status = kill_after([*ZOCO, "batch", str(spec), "-o", str(data), "--quiet"], rng.uniform(2.0, 8.0))
        counts["killed" if status is None else "finished early"] += 1
    subprocess.run([*ZOCO, "batch", str(spec), "-o", str(data), "--quiet"], check=True, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL)
    (want_rows, want), (got_rows, got) = _table(reference), _table(data)
    assert got_rows == want_rows and all(r["status"] == "done" for r in got_rows)
    for job, arrays in want.items():
        for name, value in arrays.items():
            np.testing.assert_array_equal(got[job][name], value, err_msg=f"{job} {name}")
    return counts


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--kills", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    rng = random.Random(args.seed)
    with tempfile.TemporaryDirectory(prefix="zoco-kill9-") as tmp:
        t0 = time.perf_counter()
        solve_counts = solves(Path(tmp), args.kills, rng)
        batch_counts = batch(Path(tmp), args.kills, rng)
        leftovers = sorted(p.name for p in Path(tmp).iterdir() if p.name.startswith("."))
    print(json.dumps({"solves": solve_counts, "batch": batch_counts, "staging folders left by kills": len(leftovers),
                      "seconds": round(time.perf_counter() - t0)}, indent=1))
    print("every killed solve left its directory absent or complete; the killed batch, resumed, equals the "
          "uninterrupted one")


if __name__ == "__main__":
    main()
