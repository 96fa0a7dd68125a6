"""Batches of solves: a spec of jobs, run in parallel on local processes or Ray, into a dataset.

A spec is YAML (see ``examples/batch/small.yaml`` and ``docs/batch.md``)::

    name: small                          # optional, defaults to the file name
    task: trot                           # task of every job (scene and default settings)
    base:                                # config fields for every job, as in a config file
      horizon: 100
      cem: {samples: 32, iterations: 3}
    grid:                                # every combination of these values is one job
      gait: [trot, pronk]                # gait presets, or {preset: trot, period: 0.4, ...}
      gait.duty: [0.5, 0.6]              # a dotted key sets one nested field
      v_des: {linspace: [0.2, 0.6, 3]}   # a number is the forward speed (v, 0, 0)
      seed: {range: 4}                   # range: N | [start, stop] | [start, stop, step]

Each grid key takes a list of choices, a ``range``/``linspace``, or one value; a list-valued field
takes a list of lists (``gait.offsets: [[0, 0.5, 0.5, 0]]``). ``grid`` may also be a list of such
mappings, whose jobs are concatenated. Values apply in this order: the task's defaults, ``base``,
the grid; a ``gait`` preset replaces the whole gait before ``gait.*`` fields change it;
``plan_file`` (relative to the spec's folder) replaces the gait. ``task`` may be a grid key too.

Resuming: a job's identity is a hash of its resolved config (and plan file content), so rerunning a
spec skips the jobs already in the dataset. Each job runs in its own process (or Ray task), which
writes its outcome atomically to ``DATASET.parts/<job_id>.npz``; this process alone appends it to
the HDF5 file (`zoco.dataset.DatasetWriter`) and then deletes the part. A kill at any moment leaves
either a part (committed on the next run) or nothing (the job reruns, reproducing the same result).
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import multiprocessing as mp
import os
import signal
import socket
import tempfile
import threading
import time
import traceback
from collections import deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from itertools import product
from multiprocessing.connection import wait as wait_for
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import yaml

from zoco import tasks
from zoco.config import ConfigError, GaitConfig, SolveConfig, _validate
from zoco.dataset import ARRAYS, DatasetWriter, Entry, history_table, read_part, write_part
from zoco.files import read_data_file
from zoco.plan import GAITS, ContactPlan, PlanError
from zoco.rollout.base import default_threads

_SPEC_KEYS = {"name", "task", "base", "grid"}


@dataclass(frozen=True)
class Job:
    """One solve of a batch.

    Attributes:
        index: position in the spec's job order.
        job_id: 16 hex digits of SHA-256 over the config (threads aside: they do not change the
            result) with a plan file's content in place of its path; the job's key in a dataset.
        config: the resolved config; threads unset, `plan_file` as written in the spec.
        params: the grid values that define this job.
        plan: a plan file's content (plan-file mapping), shipped with the job so that workers need
            no access to the spec's files; None for gaits.
    """

    index: int
    job_id: str
    config: SolveConfig
    params: dict[str, Any]
    plan: dict[str, Any] | None = None

    def label(self) -> str:
        return " ".join(f"{k}={_short(v)}" for k, v in self.params.items()) or self.job_id


@dataclass(frozen=True)
class BatchSpec:
    """An expanded spec: its jobs in order, how many grid points repeated an earlier job, and the
    spec's YAML text (stored in the dataset)."""

    name: str
    jobs: list[Job]
    duplicates: int = 0
    text: str = ""


def load_spec(path: str | Path) -> BatchSpec:
    """Read and expand a spec file (plan files are resolved relative to its folder)."""
    path = Path(path)
    data, text = read_data_file(path, "spec", ConfigError)
    return parse_spec(data, path.parent, text, default_name=path.stem)


def parse_spec(data: Any, base_dir: str | Path = ".", text: str = "", default_name: str = "batch") -> BatchSpec:
    """Expand spec `data` (the mapping of a spec file) into jobs."""
    if not isinstance(data, dict):
        raise ConfigError("spec: expected a mapping with keys task, base, grid")
    unknown = sorted(set(data) - _SPEC_KEYS)
    if unknown:
        raise ConfigError(f"spec: unknown key(s) {unknown}; known keys: {sorted(_SPEC_KEYS)}")
    base = data.get("base") or {}
    if not isinstance(base, dict):
        raise ConfigError("spec base: expected a mapping of config fields")
    if "task" in base:
        raise ConfigError("spec base: set the task at the top level (or as a grid key), not in base")
    grids = data.get("grid") or [{}]
    grids = [grids] if isinstance(grids, dict) else grids
    if not isinstance(grids, list) or not all(isinstance(g, dict) for g in grids):
        raise ConfigError("spec grid: expected a mapping of keys to values, or a list of such mappings")
    base_pairs = list(_flatten(base))
    jobs: list[Job] = []
    seen: set[str] = set()
    duplicates = 0
    for grid in grids:
        axes = [(key, _choices(key, raw)) for key, raw in grid.items()]
        for combo in product(*(values for _, values in axes)):
            params = {key: value for (key, _), value in zip(axes, combo)}
            job = _make_job(len(jobs), data.get("task"), base_pairs, params, Path(base_dir))
            if job.job_id in seen:
                duplicates += 1
                continue
            seen.add(job.job_id)
            jobs.append(job)
    return BatchSpec(str(data.get("name") or default_name), jobs, duplicates,
                     text or yaml.safe_dump(data, sort_keys=False))


def _flatten(mapping: dict[str, Any], prefix: str = "") -> Iterator[tuple[str, Any]]:
    """Nested base fields as dotted keys; a gait preset mapping and scene_params stay whole."""
    for key, value in mapping.items():
        path = f"{prefix}{key}"
        if isinstance(value, dict) and path != "scene_params" and not (path == "gait" and "preset" in value):
            yield from _flatten(value, path + ".")
        else:
            yield path, value


def _choices(key: str, raw: Any) -> list[Any]:
    if isinstance(raw, dict) and len(raw) == 1 and next(iter(raw)) in ("range", "linspace"):
        kind, args = next(iter(raw.items()))
        args = args if isinstance(args, list) else [args]
        if not args or not all(isinstance(a, (int, float)) and not isinstance(a, bool) for a in args):
            raise ConfigError(f"spec grid {key!r}: {kind} takes numbers, got {args!r}")
        if kind == "linspace":
            if len(args) != 3 or not isinstance(args[2], int) or args[2] < 1:
                raise ConfigError(f"spec grid {key!r}: linspace takes [first, last, count]")
            values = [round(float(v), 12) for v in np.linspace(*args)]
        else:
            if len(args) > 3:
                raise ConfigError(f"spec grid {key!r}: range takes N, [start, stop] or [start, stop, step]")
            start, stop, step = ([0, *args, 1] if len(args) == 1 else [*args, 1])[:3]
            if step == 0:
                raise ConfigError(f"spec grid {key!r}: range step must not be 0")
            if all(isinstance(a, int) for a in (start, stop, step)):
                values = list(range(start, stop, step))
            else:
                count = max(0, int(np.ceil((stop - start) / step - 1e-9)))
                values = [round(start + i * step, 12) for i in range(count)]
    elif isinstance(raw, list):
        values = raw
    else:
        values = [raw]
    if not values:
        raise ConfigError(f"spec grid {key!r}: no values")
    return values


def _make_job(index: int, task: Any, base_pairs: list[tuple[str, Any]], params: dict[str, Any],
              base_dir: Path) -> Job:
    where = f"spec job {index} ({', '.join(f'{k}={_short(v)}' for k, v in params.items()) or 'base'})"
    task = params.get("task", task)
    if not isinstance(task, str):
        raise ConfigError(f"{where}: no task; set `task:` at the top level of the spec or as a grid key")
    default = tasks.get_task(task).default_config()
    data = default.model_dump(mode="json")
    pairs = base_pairs + [(k, v) for k, v in params.items() if k != "task"]
    # A gait preset replaces the whole gait, so it goes before fields that change it.
    for key, value in sorted(pairs, key=lambda kv: kv[0] != "gait"):
        _assign(data, key, value, where)
    config = _validate(data, where)
    plan = None
    scene = tasks.get_task(task).build_scene(config.scene_params)
    checked = config
    if config.plan_file is not None:
        resolved = base_dir / config.plan_file
        checked = config.model_copy(update={"plan_file": str(resolved)})
        try:
            plan = ContactPlan.load(resolved).to_dict()
        except PlanError as err:
            raise ConfigError(f"{where}: {err}") from None
    try:
        tasks.contact_plan(checked, scene)
    except (PlanError, ConfigError) as err:
        raise ConfigError(f"{where}: {err}") from None
    return Job(index, _job_id(config, plan), config, params, plan)


def _assign(data: dict[str, Any], key: str, value: Any, where: str) -> None:
    if key == "threads":
        raise ConfigError(f"{where}: threads are chosen at run time (zoco batch --threads), not in the spec")
    if key == "gait":
        data["gait"] = _gait(value, data.get("gait"), where)
        return
    if key == "v_des" and isinstance(value, (int, float)) and not isinstance(value, bool):
        value = [float(value), 0.0, 0.0]
    *parents, leaf = key.split(".")
    node = data
    for i, part in enumerate(parents):
        if not isinstance(node.get(part), dict):
            missing = ".".join(parents[:i + 1])
            hint = " (the task has no gait: set gait to a preset first)" if missing == "gait" else ""
            raise ConfigError(f"{where}: {key!r}: {missing!r} is not a config section{hint}")
        node = node[part]
    if leaf not in node and parents != ["scene_params"]:
        raise ConfigError(f"{where}: unknown config field {key!r}")
    node[leaf] = value


def _gait(value: Any, current: dict[str, Any] | None, where: str) -> dict[str, Any] | None:
    if value is None:
        return None
    if isinstance(value, str):
        preset, changes = value, {}
    elif isinstance(value, dict):
        changes = dict(value)
        preset = changes.pop("preset", None)
    else:
        raise ConfigError(f"{where}: gait must be a preset name or a mapping, got {value!r}")
    if preset is not None:
        if preset not in GAITS:
            raise ConfigError(f"{where}: unknown gait preset {preset!r}; presets: {', '.join(GAITS)}")
        gait = GaitConfig.of(GAITS[preset]).model_dump(mode="json")
    elif current is not None:
        gait = dict(current)
    else:
        raise ConfigError(f"{where}: a gait mapping without preset needs a task with a gait")
    gait.update(changes)
    return gait


def _job_id(config: SolveConfig, plan: dict[str, Any] | None) -> str:
    data = config.model_dump(mode="json")
    del data["threads"]
    if plan is not None:
        data["plan_file"] = plan
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:16]


def _short(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, (list, tuple)):
        return "[" + ",".join(_short(v) for v in value) + "]"
    return str(value)


# ---- jobs ----------------------------------------------------------------------------------------
JobFunction = Callable[[Job, int], Entry]
"""Solves a job with the given number of rollout threads (see `solve_job`)."""


def solve_job(job: Job, threads: int) -> Entry:
    """Solve `job` with `threads` rollout threads; the default job function of `run_batch`."""
    from zoco import solver
    from zoco.metrics import summarize

    cpu_start = time.process_time()
    config = job.config.updated({"threads": threads})
    with tempfile.TemporaryDirectory(prefix="zoco-job-") as tmp:
        if job.plan is not None:
            path = Path(tmp) / "plan.yaml"
            ContactPlan.from_dict(job.plan).save(path)
            config = config.updated({"plan_file": str(path)})
        problem = solver.build_problem(config)
    result = solver.run(problem)
    if result.interrupted:
        raise KeyboardInterrupt
    traj = result.trajectory()
    metrics = json.loads(json.dumps(summarize(result), default=lambda o: o.item()))
    metrics["cpu_time_s"] = time.process_time() - cpu_start  # all threads; vs wall time: cores the job got
    return Entry(job.job_id, "done", job.config.model_dump(mode="json"), job.params, metrics,
                 {name: traj[name] for name in ARRAYS}, history_table(result.history), problem.plan.to_dict(),
                 list(problem.compiled.patch_names), host=socket.gethostname())


def failed_entry(job: Job, error: str) -> Entry:
    return Entry(job.job_id, "failed", job.config.model_dump(mode="json"), job.params, error=error,
                 host=socket.gethostname())


def _error_text(err: BaseException) -> str:
    return "".join(traceback.format_exception_only(type(err), err)).strip()


def split_cores(jobs: int, workers: int | None = None, threads: int | None = None,
                cores: int | None = None) -> tuple[int, int]:
    """(parallel jobs, rollout threads per job) for `jobs` pending jobs on `cores` cores.

    Default: one rollout thread per job and as many jobs as cores; with fewer jobs than cores the
    spare cores go to rollout threads. Given one of the two, the other fills the cores. Measured
    on the shared 2-core machine (benchmarks/batch_throughput.py): the same CPU time per job for
    2 jobs x 1 thread and 1 x 2, and a job's serial parts (building the problem, cost, CEM update,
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


# ---- executors -----------------------------------------------------------------------------------
class _Pool(Protocol):
    capacity: int
    running: int

    def submit(self, job: Job) -> None: ...

    def poll(self, timeout: float) -> list[Entry]: ...

    def shutdown(self) -> None: ...


class LocalPool:
    """Each job in its own process, forked from a server that has zoco imported (cheap, and free of
    this process's threads and open HDF5 file). A process that dies without writing its outcome
    (killed, out of memory, crashed) has its job started again, at most `retries` more times."""

    def __init__(self, workers: int, threads: int, job_fn: JobFunction, parts_dir: Path, retries: int):
        self._ctx = mp.get_context("forkserver")
        # zoco.cli too: a child re-runs the `zoco` script as its __main__, which imports it.
        self._ctx.set_forkserver_preload(["zoco.batch", "zoco.solver", "zoco.metrics", "zoco.rollout.cpu",
                                          "zoco.cli"])
        warmup = self._ctx.Process(target=time.sleep, args=(0,))  # returns once the server has imported zoco
        warmup.start()
        warmup.join()
        # Workers watch the read end: it reports EOF once this process is gone, even after kill -9.
        self._alive_r, self._alive_w = self._ctx.Pipe(duplex=False)
        self.capacity, self._threads, self._job_fn = workers, threads, job_fn
        self._parts_dir, self._retries = parts_dir, retries
        self._procs: dict[int, tuple[Any, Job]] = {}
        self._attempts: dict[str, int] = {}

    @property
    def running(self) -> int:
        return len(self._procs)

    def submit(self, job: Job) -> None:
        self._attempts[job.job_id] = self._attempts.get(job.job_id, 0) + 1
        proc = self._ctx.Process(target=_local_worker, name=f"zoco-job-{job.job_id}",
                                 args=(self._job_fn, job, self._threads, str(self._parts_dir), self._alive_r))
        proc.start()
        self._procs[proc.sentinel] = (proc, job)

    def poll(self, timeout: float) -> list[Entry]:
        out = []
        for sentinel in wait_for(list(self._procs), timeout):
            proc, job = self._procs.pop(sentinel)
            proc.join()
            part = self._parts_dir / f"{job.job_id}.npz"
            if part.exists():
                out.append(read_part(part))
            elif self._attempts[job.job_id] <= self._retries:
                self.submit(job)
            else:
                out.append(failed_entry(job, f"worker died (exit code {proc.exitcode}) on all "
                                             f"{self._attempts[job.job_id]} attempts"))
        return out

    def shutdown(self) -> None:
        for proc, _ in self._procs.values():
            proc.kill()
        for proc, _ in self._procs.values():
            proc.join()
        self._procs.clear()


def _local_worker(job_fn: JobFunction, job: Job, threads: int, parts_dir: str, alive) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C reaches the whole group; the parent stops us.
    threading.Thread(target=_exit_with_parent, args=(alive,), daemon=True).start()
    try:
        entry = job_fn(job, threads)
    except Exception as err:
        entry = failed_entry(job, _error_text(err))
    write_part(Path(parts_dir), entry)


def _exit_with_parent(alive) -> None:
    try:
        alive.recv()
    except EOFError:
        pass
    os._exit(1)


class RayPool:
    """One Ray task per job, `threads` CPUs each. Ray reruns the task of a worker that dies, at most
    `retries` times; an exception inside the job is final (it would repeat). Results return to
    this process, so the workers need zoco installed but no shared file system."""

    def __init__(self, address: str | None, workers: int | None, threads: int, job_fn: JobFunction, retries: int):
        import ray

        self._ray = ray
        self._own = not ray.is_initialized()
        if self._own:
            local_cpus = None if address else workers * threads if workers else default_threads()
            ray.init(address=address, num_cpus=local_cpus, include_dashboard=False, logging_level="warning",
                     log_to_driver=False)
        self._task = ray.remote(_ray_task).options(num_cpus=threads, max_retries=retries, retry_exceptions=False)
        self._threads, self._job_fn = threads, job_fn
        self._refs: dict[Any, Job] = {}
        self._workers = workers

    @property
    def capacity(self) -> int:
        cpus = int(self._ray.cluster_resources().get("CPU", 1) // self._threads)
        return max(1, min(cpus, self._workers) if self._workers else cpus)

    @property
    def running(self) -> int:
        return len(self._refs)

    def submit(self, job: Job) -> None:
        self._refs[self._task.remote(self._job_fn, job, self._threads)] = job

    def poll(self, timeout: float) -> list[Entry]:
        if not self._refs:
            return []
        ready, _ = self._ray.wait(list(self._refs), num_returns=1, timeout=timeout)
        out = []
        for ref in ready:
            job = self._refs.pop(ref)
            try:
                out.append(self._ray.get(ref))
            except self._ray.exceptions.RayTaskError as err:
                out.append(failed_entry(job, _error_text(err.cause) if err.cause else str(err)))
            except self._ray.exceptions.RayError as err:
                out.append(failed_entry(job, f"Ray task lost after retries: {type(err).__name__}: {err}"))
        return out

    def shutdown(self) -> None:
        for ref in self._refs:
            self._ray.cancel(ref, force=True)
        self._refs.clear()
        if self._own:
            self._ray.shutdown()


def _ray_task(job_fn: JobFunction, job: Job, threads: int) -> Entry:
    return job_fn(job, threads)


# ---- the batch -----------------------------------------------------------------------------------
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


def parts_dir(out: str | Path) -> Path:
    """Where jobs leave their outcomes before they are in the dataset: ``DATASET.parts``."""
    out = Path(out)
    return out.with_name(out.name + ".parts")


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
    parts = parts_dir(out)
    parts.mkdir(parents=True, exist_ok=True)
    lock = _lock(parts, out)
    report = BatchReport(total=len(spec.jobs), executor="ray" if ray else "local")
    try:
        for tmp in parts.glob(".*.tmp"):  # a worker killed while writing its part
            tmp.unlink()
        writer = DatasetWriter(out, spec.jobs, spec.text)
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
    pool: _Pool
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
