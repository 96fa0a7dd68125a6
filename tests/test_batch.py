"""zoco batch: grid expansion, resuming after interruptions, dead workers, Ray."""

import functools
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from zoco.batch import Job, load_spec, parse_spec, parts_dir, run_batch, solve_job, split_cores
from zoco.cli import app
from zoco.config import ConfigError
from zoco.gaits import GAITS
from zoco.outputs.dataset import Entry, is_timing
from zoco.outputs.dataset_reader import Dataset
from zoco.robots.go2_constants import FEET

TINY = {"task": "trot", "base": {"horizon": 30, "knots": 4, "optimizer": {"samples": 8, "iterations": 2}},
        "grid": {"gait": ["trot", "pronk", "bound"], "seed": 0}}
"""Three jobs of a fraction of a second each."""
runner = CliRunner()


def tiny_spec(tmp_path: Path, **changes) -> Path:
    path = tmp_path / "spec.yaml"
    path.write_text(yaml.safe_dump({**TINY, **changes}))
    return path


def dataset_content(path: Path) -> tuple[list, dict]:
    """The jobs table and every trajectory of a dataset, without the fields that time the run."""
    with Dataset(path) as ds:
        jobs = [{k: v for k, v in row.items() if not is_timing(k)} for row in ds.jobs()]
        trajectories = {}
        for t in ds:
            history = {name: t.history[name] for name in t.history.dtype.names if not is_timing(name)}
            metrics = {k: v for k, v in t.metrics.items() if not is_timing(k)}
            trajectories[t.job_id] = (t.arrays, history, metrics, t.params, t.config, t.plan)
    return jobs, trajectories


def assert_same_dataset(a: Path, b: Path) -> None:
    jobs_a, traj_a = dataset_content(a)
    jobs_b, traj_b = dataset_content(b)
    assert jobs_a == jobs_b
    assert traj_a.keys() == traj_b.keys()
    for job_id, (arrays, history, *rest) in traj_a.items():
        arrays_b, history_b, *rest_b = traj_b[job_id]
        assert arrays.keys() == arrays_b.keys()
        for name in arrays:
            np.testing.assert_array_equal(arrays[name], arrays_b[name], err_msg=f"{job_id} {name}")
        for name in history:
            np.testing.assert_array_equal(history[name], history_b[name], err_msg=f"{job_id} history {name}")
        assert rest == rest_b


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The tiny spec run without interruption."""
    tmp = tmp_path_factory.mktemp("reference")
    out = tmp / "ref.h5"
    report = run_batch(tiny_spec(tmp), out, workers=2, threads=1)
    assert (report.done, report.failed, report.skipped) == (3, 0, 0)
    return out


# ---- grid expansion ------------------------------------------------------------------------------
def test_grid_is_the_product_of_its_axes_in_order():
    spec = parse_spec({"task": "trot", "base": {"horizon": 50, "cem": {"samples": 16}},
                       "grid": {"gait": ["trot", "pronk", "bound"], "v_des": {"linspace": [0.2, 0.6, 5]},
                                "seed": {"range": 4}}})
    assert len(spec.jobs) == 3 * 5 * 4 and spec.duplicates == 0
    assert [j.index for j in spec.jobs] == list(range(60))
    assert len({j.job_id for j in spec.jobs}) == 60
    first, second, last = spec.jobs[0], spec.jobs[1], spec.jobs[-1]
    assert first.params == {"gait": "trot", "v_des": 0.2, "seed": 0}
    assert second.params == {"gait": "trot", "v_des": 0.2, "seed": 1}  # the last axis varies fastest
    assert last.params == {"gait": "bound", "v_des": 0.6, "seed": 3}
    assert last.config.v_des == (0.6, 0.0, 0.0) and last.config.seed == 3
    assert last.config.gait.offsets == GAITS["bound"].offsets
    assert last.config.horizon == 50 and last.config.optimizer.samples == 16
    assert last.config.optimizer.iterations == 200  # untouched fields keep the task's defaults
    assert [j.config.v_des[0] for j in spec.jobs[:20:4]] == [0.2, 0.3, 0.4, 0.5, 0.6]


def test_gait_fields_ranges_union_of_grids_and_duplicates():
    spec = parse_spec({"task": "trot", "base": {"gait": {"duty": 0.5}},
                       "grid": [{"gait": ["pronk", {"preset": "trot", "period": 0.4}], "gait.duty": [0.55, 0.7]},
                                {"gait.offsets": [[0.0, 0.25, 0.5, 0.75]], "seed": {"range": [1, 7, 3]}},
                                {"gait.duty": 0.55, "gait": "pronk"}]})
    jobs = spec.jobs
    assert len(jobs) == 4 + 2 and spec.duplicates == 1  # the last grid repeats job 0
    assert jobs[0].config.gait.duty == 0.55 and jobs[0].config.gait.offsets == GAITS["pronk"].offsets
    assert jobs[2].config.gait.period == 0.4 and jobs[2].config.gait.duty == 0.55
    assert [j.config.seed for j in jobs[4:]] == [1, 4]
    # base's gait.duty applies to the task's gait; grid values override it.
    assert jobs[4].config.gait.duty == 0.5 and jobs[4].config.gait.offsets == (0.0, 0.25, 0.5, 0.75)
    floats = parse_spec({"task": "trot", "grid": {"v_des": {"range": [0.1, 0.4, 0.1]}}})
    assert [j.config.v_des[0] for j in floats.jobs] == [0.1, 0.2, 0.3]


@pytest.mark.parametrize("spec, message", [
    ({"task": "trot", "grid": {"seeds": [1]}}, "unknown config field 'seeds'"),
    ({"task": "trot", "grid": {"threads": [1, 2]}}, "threads are chosen at run time"),
    ({"task": "trot", "grid": {"gait": ["gallop"]}}, "unknown gait preset 'gallop'"),
    ({"task": "trot", "grid": {"optimizer.samples": [1]}},
     "optimizer.samples: Input should be greater than or equal to 2"),
    ({"task": "trot", "grid": {"cem.samples": [1]}}, "cem.samples: Input should be greater than or equal to 2"),
    ({"task": "trot", "grid": {"optimizer.name": ["annealing"]}},
     "unknown optimizer 'annealing'; available optimizers: cem"),
    ({"task": "trot", "grid": {"seed": {"range": [0, 4, 0]}}}, "step must not be 0"),
    ({"task": "trot", "grid": {"seed": []}}, "no values"),
    ({"grid": {"seed": [0]}}, "no task"),
    ({"task": "trot", "jobs": []}, "unknown key(s) ['jobs']"),
])
def test_spec_errors_name_the_problem(spec, message):
    with pytest.raises(ConfigError) as err:
        parse_spec(spec)
    assert message in str(err.value)


def test_plan_files_are_resolved_next_to_the_spec_and_identified_by_content(tmp_path):
    (tmp_path / "plans").mkdir()
    GAITS["trot"].plan(30, 0.01, FEET).save(tmp_path / "plans" / "a.yaml")
    GAITS["trot"].plan(30, 0.01, FEET).save(tmp_path / "plans" / "b.yaml")
    GAITS["pronk"].plan(30, 0.01, FEET).save(tmp_path / "plans" / "c.yaml")
    path = tmp_path / "spec.yaml"
    path.write_text(yaml.safe_dump({"task": "trot", "base": {"horizon": 30},
                                    "grid": {"plan_file": ["plans/a.yaml", "plans/b.yaml", "plans/c.yaml"]}}))
    spec = load_spec(path)
    assert spec.duplicates == 1 and len(spec.jobs) == 2  # a.yaml and b.yaml hold the same plan
    assert spec.jobs[0].config.plan_file == "plans/a.yaml"  # as written: no machine paths in the data
    assert spec.jobs[0].plan["feet"] != spec.jobs[1].plan["feet"]
    path.write_text(yaml.safe_dump({"task": "trot", "grid": {"plan_file": ["plans/a.yaml"]}}))
    with pytest.raises(ConfigError, match="30 steps but the solver horizon is 200"):
        load_spec(path)


def test_job_identity_ignores_threads_and_default_split_fills_the_cores():
    job = parse_spec({"task": "trot", "grid": {"seed": 3}}).jobs[0]
    assert job.config.threads is None
    assert parse_spec({"task": "trot", "base": {"seed": 3}}).jobs[0].job_id == job.job_id
    assert split_cores(10, cores=2) == (2, 1)
    assert split_cores(1, cores=4) == (1, 4)  # spare cores become rollout threads
    assert split_cores(10, threads=2, cores=4) == (2, 2)
    assert split_cores(10, workers=1, cores=2) == (1, 2)


def test_job_ids_of_a_zoco_0_1_spec_are_the_ids_0_1_gave():
    # recorded with zoco 0.1: settings added since (e.g. cem.keep_elites) must not enter the hash at their defaults
    spec = parse_spec({"task": "trot", "base": {"cem": {"samples": 8, "iterations": 2}},
                       "grid": {"seed": [0, 1], "gait": ["pronk", "bound"]}})
    assert [j.job_id for j in spec.jobs] == ["0e93cbc8a0e1c561", "0a2d78f3c3caee3a", "ff3df7aee9f6da08",
                                             "a5792333b5e2d25d"]
    kept = parse_spec({"task": "trot", "base": {"cem": {"samples": 8, "iterations": 2, "keep_elites": 0.5}},
                       "grid": {"seed": [0]}})
    assert kept.jobs[0].job_id != spec.jobs[0].job_id
    damped = parse_spec({"task": "trot", "base": {"cem": {"samples": 8, "iterations": 2},
                                                  "model": {"contact_dampratio": 3.0}}, "grid": {"seed": [0]}})
    assert damped.jobs[0].job_id != spec.jobs[0].job_id


def test_job_ids_of_zoco_0_2_optimizer_specs_are_the_ids_0_2_gave():
    def ids(optimizer):
        spec = parse_spec({"task": "trot", "base": {"preset": "paper", "optimizer": {
            "name": "cmaes", "samples": 8, "iterations": 2, **optimizer}}, "grid": {"seed": [0, 1]}})
        return [j.job_id for j in spec.jobs]

    assert ids({}) == ["6be67f0b291caab2", "786b081f49a4bc40"]  # recorded with 0.2, before cmaes.elite_fraction
    assert ids({"elite_fraction": 0.05})[0] not in ids({}) and ids({"parents": 26})[0] not in ids({})
    # recorded before noise_exponent: at its default it is not hashed, for cem (above), mcem and mppi
    assert ids({"name": "mcem"}) == ["2a891c884e71eb66", "5eb96afff8340ed8"]
    assert ids({"name": "mppi"}) == ["1670f3a80e2d8bf1", "7f1767d5f6c54151"]
    assert ids({"name": "mcem", "noise_exponent": 2.0})[0] not in ids({"name": "mcem"})
    assert ids({"name": "cem", "noise_exponent": 2.0})[0] != ids({"name": "cem"})[0]
    annealed = {"noise_exponent": 2.0, "anneal_color": True}
    assert ids({"name": "cem", **annealed})[0] != ids({"name": "cem", "noise_exponent": 2.0})[0]
    assert ids({"name": "mppi", **annealed})[0] != ids({"name": "mppi", "noise_exponent": 2.0})[0]


def test_a_preset_in_a_spec_sets_the_paper_settings_and_not_the_job_id():
    spec = parse_spec({"task": "trot", "base": {"optimizer": {"samples": 8, "iterations": 2}},
                       "grid": {"preset": [None, "paper"]}})
    tuned, paper = (j.config for j in spec.jobs)
    assert (tuned.model.integrator, tuned.optimizer.noise_exponent) == ("euler", -1.0)
    assert (paper.preset, paper.model.integrator, paper.optimizer.noise_exponent) == ("paper", "implicitfast", 0.0)
    explicit = parse_spec({"task": "trot", "base": {"optimizer": {"samples": 8, "iterations": 2, "noise_exponent": 0.0,
                                                                  "min_elites": 1},
                                                    "model": {"integrator": "implicitfast"}}})
    assert explicit.jobs[0].job_id == spec.jobs[1].job_id != spec.jobs[0].job_id
    with pytest.raises(ConfigError, match=r"^spec job 0 \(preset=papr\): preset: unknown preset 'papr'; choose paper$"):
        parse_spec({"task": "trot", "grid": {"preset": ["papr"]}})


def test_a_pronk_spec_naming_the_earlier_settings_resumes_the_ids_of_the_pronks_defaults_before():
    def job_id(base):
        return parse_spec({"task": "pronk", "base": base, "grid": {"seed": [0]}}).jobs[0].job_id

    # recorded on the pronk's defaults of earlier on 2026-12-24, with an empty base: 30 knots, no floor on
    # the elites, at noise_exponent -1, then -0.5; then 25 knots with a floor of 26, unmirrored
    unmirrored = {"mirror": False}
    first = {**unmirrored, "knots": 30, "optimizer": {"noise_exponent": -1.0, "min_elites": 1}}
    assert job_id(first) == "7bc368d4420be0a4"
    assert job_id({**unmirrored, "knots": 30, "optimizer": {"min_elites": 1}}) == "29f9b173f5cc8e36"
    assert job_id(unmirrored) == "602819fe430fb1ff" != job_id({})
    assert job_id({"knots": 25, "mirror": True, "optimizer": {"noise_exponent": -0.5, "min_elites": 26}}) == job_id({})


def test_example_spec_is_a_handful_of_short_jobs():
    spec = load_spec(Path(__file__).parents[1] / "examples" / "batch" / "small.yaml")
    assert 4 <= len(spec.jobs) <= 16
    budgets = [j.config.horizon * j.config.optimizer.samples * j.config.optimizer.iterations for j in spec.jobs]
    assert max(budgets) <= 100_000


def test_cli_lists_runs_and_resumes(tmp_path):
    spec, out = tiny_spec(tmp_path), tmp_path / "ds.h5"
    result = runner.invoke(app, ["batch", str(spec), "--out", str(out), "--dry-run"])
    assert result.exit_code == 0 and "gait=bound seed=0" in result.output and not out.exists()
    result = runner.invoke(app, ["batch", str(spec), "10.0.0.1:6379", "--out", str(out)])
    assert result.exit_code == 2 and "without --ray" in result.output
    result = runner.invoke(app, ["batch", str(spec), "--out", str(out), "-q", "-j", "1"])
    assert result.exit_code == 0, result.output
    assert "3 done, 0 failed, 0 already in" in result.output and "local: 1 x 2 threads" in result.output
    result = runner.invoke(app, ["batch", str(spec), "--out", str(out), "-q"])
    assert result.exit_code == 0 and "all 3 jobs are already in" in result.output


def test_cli_spec_errors_print_their_brackets(tmp_path):
    """Rich would read "[x]" in a message as markup and drop it."""
    spec = tmp_path / "bad.yaml"
    spec.write_text(yaml.safe_dump({"task": "trot", "grid": {"bogus": [["x"]]}}))
    result = runner.invoke(app, ["batch", str(spec), "--out", str(tmp_path / "ds.h5")])
    assert result.exit_code == 2
    assert "spec job 0 (bogus=[x]): unknown config field 'bogus'" in result.output


# ---- interruptions -------------------------------------------------------------------------------
def interrupting_job(sig: int, main_pid: int, marker: str, job: Job, threads: int) -> Entry:
    """Solve jobs as usual, but in the middle of the second one send `sig` to the batch process
    and stall (the worker is to notice the interruption and exit)."""
    if job.index == 1:
        Path(marker).write_text(str(os.getpid()))
        os.kill(main_pid, sig)
        time.sleep(60)
    return solve_job(job, threads)


def _gone(pid: int, timeout: float = 10.0) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            if Path(f"/proc/{pid}/stat").read_text().split(")")[-1].split()[0] == "Z":
                return True
        except FileNotFoundError:
            return True
        time.sleep(0.05)
    return False


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGINT], ids=["kill-9", "ctrl-c"])
def test_resume_after_interruption_mid_job_equals_uninterrupted_run(tmp_path, reference, sig):
    spec, out, marker = tiny_spec(tmp_path), tmp_path / "ds.h5", tmp_path / "worker.pid"
    # Ctrl-C as in a terminal: a test run started in the background inherits SIGINT ignored
    script = (f"import functools, os, signal, sys\nsignal.signal(signal.SIGINT, signal.default_int_handler)\n"
              f"sys.path.insert(0, {str(Path(__file__).parent)!r})\n"
              f"from test_batch import interrupting_job\nfrom zoco.batch import run_batch\n"
              f"run_batch({str(spec)!r}, {str(out)!r}, workers=1, threads=1, job_fn=functools.partial("
              f"interrupting_job, {int(sig)}, os.getpid(), {str(marker)!r}))\n")
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert proc.returncode == -sig, proc.stderr  # Python dies of an unhandled SIGINT too
    assert _gone(int(marker.read_text())), "the interrupted job's worker outlived the batch"
    with Dataset(out) as ds:
        assert [row["status"] for row in ds.jobs()] == ["done", "pending", "pending"]
        assert len(ds) == 1
    assert not list(parts_dir(out).glob("*.npz"))

    report = run_batch(spec, out, workers=2, threads=1)
    assert (report.skipped, report.done, report.failed) == (1, 2, 0)
    assert not parts_dir(out).exists()
    assert_same_dataset(out, reference)


def dies_once(markers: str, job: Job, threads: int) -> Entry:
    """Kill the worker on a job's first attempt (as the OOM killer would), solve it on the next."""
    marker = Path(markers) / job.job_id
    if not marker.exists():
        marker.touch()
        os.kill(os.getpid(), signal.SIGKILL)
    return solve_job(job, threads)


def test_dead_workers_jobs_are_retried_and_written_once(tmp_path, reference):
    spec, out = tiny_spec(tmp_path), tmp_path / "ds.h5"
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    job_fn = functools.partial(dies_once, str(tmp_path / "a"))
    report = run_batch(spec, out, workers=2, threads=1, retries=0, job_fn=job_fn)
    assert (report.done, report.failed) == (0, 3)
    with Dataset(out) as ds:
        assert len(ds) == 0
        assert all(r["status"] == "failed" and "worker died (exit code -9)" in r["error"] for r in ds.jobs())
    report = run_batch(spec, out, job_fn=job_fn)  # a rerun retries failed jobs
    assert (report.skipped, report.done, report.failed) == (0, 3, 0)
    assert_same_dataset(out, reference)

    other = tmp_path / "retried.h5"
    report = run_batch(spec, other, workers=2, threads=1, retries=1, job_fn=functools.partial(
        dies_once, str(tmp_path / "b")))
    assert (report.done, report.failed) == (3, 0)
    assert_same_dataset(other, reference)


def test_exceptions_fail_the_job_with_its_message(tmp_path):
    spec = tiny_spec(tmp_path, grid={"seed": 0, "cost.forbidden_patches": [["lava"]]})
    report = run_batch(spec, tmp_path / "ds.h5", workers=1, threads=1)
    assert (report.done, report.failed) == (0, 1)
    with Dataset(tmp_path / "ds.h5") as ds:
        assert "ValueError: forbidden_patches ['lava']" in ds.jobs()[0]["error"]


# ---- Ray -----------------------------------------------------------------------------------------
def test_small_batch_on_local_ray_matches_local_processes(tmp_path, reference):
    pytest.importorskip("ray")
    out = tmp_path / "ray.h5"
    report = run_batch(tiny_spec(tmp_path), out, ray=True, workers=2, threads=1)
    assert report.executor == "ray" and (report.done, report.failed) == (3, 0)
    assert_same_dataset(out, reference)
    assert run_batch(tiny_spec(tmp_path), out, ray=True).skipped == 3  # nothing written twice
