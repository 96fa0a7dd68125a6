"""The HDF5 dataset: round trip through the loader, plain-h5py layout, crash repair, info."""

import json

import h5py
import numpy as np
import pytest
from typer.testing import CliRunner

import zoco
from zoco import solver
from zoco.batch import parse_spec, run_batch
from zoco.batch.parts import read_part, write_part
from zoco.cli import app
from zoco.config import SolveConfig
from zoco.gaits import GAITS
from zoco.outputs.dataset import ARRAYS, Entry, history_table
from zoco.outputs.dataset_reader import Dataset, summary
from zoco.outputs.dataset_writer import DatasetWriter
from zoco.plan import ContactPlan
from zoco.robots.go2_constants import FEET

runner = CliRunner()
SPEC = {"task": "trot", "base": {"horizon": 30, "knots": 4, "optimizer": {"samples": 8, "iterations": 2}},
        "grid": {"gait": ["trot", "pronk"], "v_des": [0.4]}}


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    out = tmp_path_factory.mktemp("ds") / "small.h5"
    spec = parse_spec(SPEC)
    run_batch(spec, out, workers=2, threads=1)
    return spec, out


def test_round_trip_through_the_loader_reproduces_the_solves(small):
    spec, out = small
    with Dataset(out) as ds:
        assert len(ds) == 2 and ds.ids == [j.job_id for j in spec.jobs]
        rows = ds.jobs()
        assert [r["gait"] for r in rows] == ["trot", "pronk"] and all(r["status"] == "done" for r in rows)
        for job, traj in zip(spec.jobs, ds):
            assert traj.params == job.params == {"gait": job.params["gait"], "v_des": 0.4}
            assert SolveConfig.model_validate(traj.config) == job.config
            assert traj["qpos"].shape == (31, 19) and traj["ctrl"].shape == (30, 12)
            assert traj["knots"].shape == (4, 12) and traj["touching"].shape == (30, 4, 1)
            assert len(traj.history) == 2 and traj.history["best_cost"][-1] == traj.cost
            plan = ContactPlan.from_dict(traj.plan)
            np.testing.assert_array_equal(plan.patch, traj["planned_patch"])
            assert traj.mean_contact_error == (traj["realized_patch"] != traj["planned_patch"]).mean()
            # Same config and seed, any thread count: the same trajectory as a direct solve.
            direct = solver.run(zoco.build_problem(job.config.updated({"threads": 2}))).trajectory()
            for name in ARRAYS:
                np.testing.assert_array_equal(traj[name], direct[name], err_msg=name)
        assert ds[rows[1]["job_id"]].job_id == ds[1].job_id


def test_layout_is_readable_with_plain_h5py(small):
    _, out = small
    with h5py.File(out, "r") as f:
        assert f.attrs["format"] == "zoco-dataset" and f.attrs["format_version"] == 2
        jobs = f["jobs"][:]
        assert jobs.shape == (2,) and jobs["status"].tolist() == [b"done", b"done"]
        np.testing.assert_array_equal(jobs["v_des"][:, 0], [0.4, 0.4])
        g = f["trajectories"][jobs["job_id"][1].decode()]
        assert g["qvel"].shape == (31, 18) and g["realized_patch"].dtype == np.int64
        assert json.loads(g.attrs["params"])["gait"] == "pronk"
        assert list(g.attrs["feet"]) == ["FL", "FR", "RL", "RR"] and list(g.attrs["patch_names"]) == ["floor"]
        assert g.attrs["mean_contact_error"] == jobs["mean_contact_error"][1]


# ---- the writer on synthetic entries --------------------------------------------------------------
def _jobs(n: int):
    return parse_spec({"task": "trot", "base": {"horizon": 10}, "grid": {"seed": {"range": n}}}).jobs


def _pending(jobs):
    return [job.entry() for job in jobs]


def _entry(job, contact_error: float = 0.0, status: str = "done") -> Entry:
    if status != "done":
        return Entry(job.job_id, status, job.config.model_dump(mode="json"), job.params, error="boom")
    t = job.config.horizon
    planned = GAITS["trot"].plan(t, 0.01, FEET).patch
    arrays = {"time": np.arange(t + 1) * 0.01, "qpos": np.ones((t + 1, 19)), "qvel": np.zeros((t + 1, 18)),
              "ctrl": np.zeros((t, 12)), "knots": np.zeros((4, 12)), "knots_normalized": np.zeros((4, 12)),
              "planned_patch": planned, "realized_patch": planned, "touching": np.zeros((t, 4, 1), bool),
              "robot_contacts": np.zeros((t, 0), np.int64)}
    metrics = {"final_cost": 1.0 + contact_error, "mean_contact_error": contact_error, "contact_errors": 0,
               "wall_time_s": 0.5}
    return Entry(job.job_id, "done", job.config.model_dump(mode="json"), job.params, metrics, arrays,
                 history_table([{"iteration": 0, "best_cost": 1.0}]), GAITS["trot"].plan(t, 0.01, FEET).to_dict(),
                 ["floor"], host="test")


def test_parts_round_trip_and_commits_happen_once(tmp_path):
    jobs = _jobs(2)
    entry = _entry(jobs[0], 0.25)
    part = write_part(tmp_path, entry)
    assert part.name == f"{jobs[0].job_id}.npz" and not list(tmp_path.glob(".*"))
    back = read_part(part)
    assert back.metrics == entry.metrics and back.plan == entry.plan and back.history.tolist() == [(0, 1.0)]
    np.testing.assert_array_equal(back.arrays["planned_patch"], entry.arrays["planned_patch"])
    writer = DatasetWriter(tmp_path / "ds.h5", _pending(jobs))
    assert writer.commit(back) and not writer.commit(back)
    writer = DatasetWriter(tmp_path / "ds.h5", _pending(jobs))  # reopened, as a rerun does
    assert writer.status(jobs[0].job_id) == "done" and writer.status(jobs[1].job_id) == "pending"
    assert not writer.commit(entry)
    with Dataset(tmp_path / "ds.h5") as ds:
        assert len(ds) == 1 and len(ds.jobs()) == 2


def test_reopening_drops_half_written_entries_and_repairs_rows(tmp_path):
    jobs, path = _jobs(3), tmp_path / "ds.h5"
    writer = DatasetWriter(path, _pending(jobs))
    writer.commit(_entry(jobs[0]))
    writer.commit(_entry(jobs[1]))
    with h5py.File(path, "a") as f:
        # Killed while writing job 2, and after moving job 1 into place but before its row said so.
        f.create_group("staging").create_group(jobs[2].job_id).create_dataset("qpos", data=np.zeros(3))
        table = f["jobs"]
        row = table[1]
        row["status"] = "pending"
        table[1] = row
    writer = DatasetWriter(path, _pending(jobs))
    assert any("half-written" in note for note in writer.notes)
    assert [writer.status(j.job_id) for j in jobs] == ["done", "done", "pending"]
    with Dataset(path) as ds:
        assert ds.ids == [jobs[0].job_id, jobs[1].job_id]
        assert ds.jobs()[1]["final_cost"] == 1.0
    with h5py.File(path, "r") as f:
        assert "staging" not in f


def test_a_damaged_file_is_moved_aside_and_rebuilt(tmp_path):
    jobs, path = _jobs(1), tmp_path / "ds.h5"
    DatasetWriter(path, _pending(jobs)).commit(_entry(jobs[0]))
    data = bytearray(path.read_bytes())
    data[64:] = bytes(len(data) - 64)  # keep the HDF5 signature, wipe the rest
    path.write_bytes(bytes(data))
    writer = DatasetWriter(path, _pending(jobs))
    assert "damaged" in writer.notes[0] and len(list(tmp_path.glob("ds.h5.damaged-*"))) == 1
    assert writer.status(jobs[0].job_id) == "pending"  # the batch reruns it
    (tmp_path / "notes.txt").write_text("not a dataset")
    with pytest.raises(ValueError, match="not a zoco dataset"):
        DatasetWriter(tmp_path / "notes.txt", _pending(jobs))


def test_info_reports_success_rate_histogram_and_failures(tmp_path):
    jobs, path = _jobs(5), tmp_path / "ds.h5"
    writer = DatasetWriter(path, _pending(jobs))
    for job, error in zip(jobs, [0.0, 0.05, 0.3, 0.4]):
        writer.commit(_entry(job, error))
    writer.commit(_entry(jobs[4], status="failed"))
    s = summary(path, max_contact_error=0.1, bins=4)
    assert s["status"] == {"done": 4, "failed": 1, "pending": 0}
    assert s["successes"] == 2 and s["success_rate"] == pytest.approx(2 / 5)
    assert s["histogram"]["counts"] == [2, 0, 1, 1] and s["histogram"]["edges"][-1] == pytest.approx(0.4)
    result = runner.invoke(app, ["dataset", "info", str(path), "--bins", "4"])
    assert result.exit_code == 0, result.output
    assert "5 jobs, 4 done, 1 failed, 0 pending" in result.output
    assert "success (done, mean contact error <= 0.1): 2/5 (40.0%)" in result.output
    assert "0.300-0.400" in result.output and f"failed {jobs[4].job_id}: boom" in result.output


# ---- datasets written by zoco 0.1 (format 1) ---------------------------------------------------------
_STR = h5py.string_dtype()
FORMAT_1_COLUMNS = np.dtype([
    ("job_id", _STR), ("status", _STR), ("task", _STR), ("gait", _STR), ("plan_file", _STR),
    ("period", "f8"), ("duty", "f8"), ("offsets", "f8", (4,)), ("v_des", "f8", (3,)), ("seed", "i8"),
    ("samples", "i8"), ("iterations", "i8"), ("horizon", "i8"), ("knots", "i8"),
    ("final_cost", "f8"), ("mean_contact_error", "f8"), ("contact_errors", "i8"), ("forward_distance_m", "f8"),
    ("distance_m", "f8"), ("final_height_m", "f8"), ("min_height_m", "f8"), ("wall_time_s", "f8"),
    ("host", _STR), ("error", _STR), ("params", _STR), ("config", _STR),
])
"""zoco 0.1's jobs table."""


def _format_1_config(config: dict) -> str:
    """A config as zoco 0.1 wrote it: CEM's settings under `cem`, no robot."""
    old = {k: v for k, v in config.items() if k != "robot"}
    old["cem"] = {k: v for k, v in old.pop("optimizer").items() if k != "name"}
    return json.dumps(old)


def _as_format_1(path):
    """Rewrite a dataset as zoco 0.1 left it."""
    with h5py.File(path, "a") as f:
        new = f["jobs"][:]
        old = np.zeros(len(new), FORMAT_1_COLUMNS)
        for name in FORMAT_1_COLUMNS.names:
            old[name] = [json.loads(v) for v in new[name]] if name == "offsets" else new[name]
        old["config"] = [_format_1_config(json.loads(c)) for c in new["config"]]
        del f["jobs"]
        f.create_dataset("jobs", data=old, maxshape=(None,), chunks=(256,))
        for group in f["trajectories"].values():
            group.attrs["config"] = _format_1_config(json.loads(group.attrs["config"]))
        f.attrs["format_version"] = 1


def test_a_format_1_dataset_reads_and_is_upgraded_when_its_batch_resumes(small, tmp_path):
    spec, out = small
    with Dataset(out) as ds:
        current = ds.jobs()
    copy = tmp_path / "v1.h5"
    copy.write_bytes(out.read_bytes())
    _as_format_1(copy)
    with Dataset(copy) as ds:
        rows = ds.jobs()
        assert [r["offsets"] for r in rows] == [list(GAITS["trot"].offsets), list(GAITS["pronk"].offsets)]
        assert "cem" in rows[0]["config"] and "robot" not in rows[0] and len(ds) == 2
    report = run_batch(spec, copy, workers=1, threads=1)
    assert (report.skipped, report.done) == (2, 0)  # the same job ids: nothing reruns
    assert report.notes == [f"upgraded {copy} to dataset format 2 (robot and optimizer columns)"]
    with Dataset(copy) as ds:
        assert ds.attrs["format_version"] == 2
        assert ds.jobs() == current
