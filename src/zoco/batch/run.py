"""Running a batch: the jobs a dataset does not hold yet, in parallel, each appended as it finishes.

`run_batch` expands nothing itself (see `zoco.batch.spec`); it starts an executor
(`zoco.batch.executors`), commits each finished job to the dataset through the single writer
(`zoco.outputs.dataset_writer.DatasetWriter`) and reports progress. Resuming is rerunning: jobs already in
the dataset are skipped, parts left by an interruption are committed first.
"""

from __future__ import annotations

import fcntl
import json
import os
import socket
import tempfile
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from zoco import solver
from zoco.batch.executors import JobFunction, LocalPool, Pool, RayPool
from zoco.batch.parts import parts_dir, read_part
from zoco.batch.robustness import measure
from zoco.batch.spec import BatchSpec, Job, load_spec
from zoco.metrics import summarize
from zoco.outputs.dataset import ARRAYS, Entry, history_table
from zoco.outputs.dataset_writer import DatasetWriter
from zoco.plan import ContactPlan
from zoco.problem import build_problem
from zoco.rollout.base import default_threads


def solve_job(job: Job, threads: int) -> Entry:
    """Solve `job` with `threads` rollout threads; the default job function of `run_batch`."""
    cpu_start = time.process_time()
    config = job.config.updated({"threads": threads})
    with tempfile.TemporaryDirectory(prefix="zoco-job-") as tmp:
        if job.plan is not None:
            path = Path(tmp) / "plan.yaml"
            ContactPlan.from_dict(job.plan).save(path)
            config = config.updated({"plan_file": str(path)})
        problem = build_problem(config)
    result = solver.run(problem)
    if result.interrupted:
        raise KeyboardInterrupt
    traj = result.trajectory()
    metrics = json.loads(json.dumps(summarize(result), default=lambda o: o.item()))
    if job.robustness is not None:
        metrics["robustness"] = measure(job.robustness, problem, traj["ctrl"])
    metrics["cpu_time_s"] = time.process_time() - cpu_start  # all threads; vs wall time: cores the job got
    return Entry(job.job_id, "done", job.config.model_dump(mode="json"), job.params, metrics,
                 {name: traj[name] for name in ARRAYS}, history_table(result.history), problem.plan.to_dict(),
                 list(problem.compiled.patch_names), host=socket.gethostname())


def split_cores(jobs: int, workers: int | None = None, threads: int | None = None,
                cores: int | None = None) -> tuple[int, int]:
    """(parallel jobs, rollout threads per job) for `jobs` pending jobs on `cores` cores.

    Default: one rollout thread per job and as many jobs as cores; with fewer jobs than cores the
    spare cores go to rollout threads. Given one of the two, the other fills the cores. Measured
    on the shared 2-core machine (benchmarks/batch_throughput.py): the same CPU time per job for
    2 jobs x 1 thread and 1 x 2, and a job's serial parts (building the problem, cost, optimizer update,
    ~5 % of it) leave a rollout thread idle but not a second job.
    """
    cores = cores or default_threads()
    if workers is None and threads is None:
        workers = max(1, min(cores, jobs))
    if threads is None:
        threads = max(1, cores // workers)
    if workers is None:
        workers = max(1, min(jobs, cores // threads))
    return workers, threads


@dataclass
class BatchReport:
    """Progress and totals of one `run_batch` call (jobs skipped were done before it).

    Times: `startup_s` starting the executor (the Ray instance, the fork server); `solve_time_s`
    the jobs' own wall times summed; `write_time_s` spent appending to the dataset.
    """

    total: int
    skipped: int = 0
    done: int = 0
    failed: int = 0
    running: int = 0
    executor: str = "local"
    workers: int = 0
    threads: int = 0
    startup_s: float = 0.0
    solve_time_s: float = 0.0
    write_time_s: float = 0.0
    notes: list[str] = field(default_factory=list)
    _start: float = field(default_factory=time.perf_counter, repr=False)
    _end: float | None = field(default=None, repr=False)

    @property
    def elapsed_s(self) -> float:
        """Since the jobs started (after `startup_s`)."""
        return (self._end or time.perf_counter()) - self._start

    @property
    def remaining(self) -> int:
        return self.total - self.skipped - self.done - self.failed

    @property
    def jobs_per_hour(self) -> float:
        finished = self.done + self.failed
        return 3600.0 * finished / self.elapsed_s if finished else float("nan")

    @property
    def eta_s(self) -> float:
        return self.remaining * 3600.0 / self.jobs_per_hour if self.done + self.failed else float("nan")


def run_batch(spec: BatchSpec | str | Path, out: str | Path, *, workers: int | None = None,
              threads: int | None = None, ray: bool = False, ray_address: str | None = None, retries: int = 2,
              job_fn: JobFunction = solve_job,
              on_update: Callable[[BatchReport, Entry | None], None] | None = None) -> BatchReport:
    """Run the jobs of `spec` that `out` does not hold yet, appending each to `out`.

    Args:
        spec: a spec file or an expanded spec.
        out: the dataset file (HDF5), created if missing.
        workers: jobs in parallel (local) or at most in flight (Ray); see `split_cores`.
        threads: rollout threads per job; see `split_cores` (Ray: default 1).
        ray: run on Ray: the cluster at `ray_address` ("auto": the one this machine belongs to;
            "ray://host:10001": Ray Client), or a new local instance when None.
        retries: reruns of a job whose worker died.
        job_fn: what solves a job (picklable by reference).
        on_update: called after each finished job (with its entry) and about twice a second (None).

    Ctrl-C stops the workers and raises KeyboardInterrupt; finished jobs are kept in the dataset.
    """
    spec = spec if isinstance(spec, BatchSpec) else load_spec(spec)
    out = Path(out).resolve()  # one lock and one parts folder whatever path or link names the dataset
    parts = parts_dir(out)
    parts.mkdir(parents=True, exist_ok=True)
    lock = _lock(parts, out)
    report = BatchReport(total=len(spec.jobs), executor="ray" if ray else "local")
    try:
        for tmp in parts.glob(".*.tmp"):  # a worker killed while writing its part
            tmp.unlink()
        writer = DatasetWriter(out, [job.entry() for job in spec.jobs], spec.text)
        report.notes = writer.notes
        for part in sorted(parts.glob("*.npz")):  # finished before an interruption, not yet appended
            writer.commit(read_part(part))
            part.unlink()
        todo = deque(j for j in spec.jobs if writer.status(j.job_id) != "done")
        report.skipped = report.total - len(todo)
        if on_update:
            on_update(report, None)
        if todo:
            _run(todo, writer, parts, report, workers, threads, ray, ray_address, retries, job_fn, on_update)
    finally:
        report._end = time.perf_counter()
        os.close(lock)
        if not any(parts.iterdir()):
            parts.rmdir()
    return report


def _run(todo: deque[Job], writer: DatasetWriter, parts: Path, report: BatchReport, workers: int | None,
         threads: int | None, ray: bool, ray_address: str | None, retries: int, job_fn: JobFunction,
         on_update: Callable[[BatchReport, Entry | None], None] | None) -> None:
    t0 = time.perf_counter()
    pool: Pool
    if ray:
        threads = threads or 1
        pool = RayPool(ray_address, workers, threads, job_fn, retries)
    else:
        workers, threads = split_cores(len(todo), workers, threads)
        pool = LocalPool(workers, threads, job_fn, parts, retries)
    report.startup_s = time.perf_counter() - t0
    report.workers, report.threads = pool.capacity, threads
    report._start = time.perf_counter()
    try:
        while todo or pool.running:
            while todo and pool.running < pool.capacity:
                pool.submit(todo.popleft())
            report.running = pool.running
            for entry in pool.poll(timeout=0.5):
                t1 = time.perf_counter()
                writer.commit(entry)
                (parts / f"{entry.job_id}.npz").unlink(missing_ok=True)
                report.write_time_s += time.perf_counter() - t1
                if entry.status == "done":
                    report.done += 1
                    report.solve_time_s += entry.metrics["wall_time_s"]
                else:
                    report.failed += 1
                report.running = pool.running
                if on_update:
                    on_update(report, entry)
            if on_update:
                on_update(report, None)
    finally:
        pool.shutdown()
        report.running = 0


def _lock(parts: Path, out: str | Path) -> int:
    """Hold an exclusive lock on the parts folder, so two batches never write one dataset."""
    fd = os.open(parts, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        raise RuntimeError(f"another zoco batch is writing {out}") from None
    return fd
