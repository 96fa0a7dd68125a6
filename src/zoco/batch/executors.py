"""Where a batch's jobs run: each in its own local process (`LocalPool`), or as Ray tasks (`RayPool`).

Both hand finished jobs back as `Entry` objects; a local job process writes its entry as a part
file (`zoco.batch.parts`) and the pool reads it when the process ends.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import os
import signal
import threading
import time
import traceback
from collections.abc import Callable
from multiprocessing.connection import wait as wait_for
from pathlib import Path
from typing import Any, Protocol

from zoco.batch.parts import read_part, write_part
from zoco.batch.spec import Job
from zoco.outputs.dataset import Entry
from zoco.rollout.base import default_threads

JobFunction = Callable[[Job, int], Entry]
"""Solves a job with the given number of rollout threads (see `solve_job`)."""


def _error_text(err: BaseException) -> str:
    return "".join(traceback.format_exception_only(type(err), err)).strip()


class Pool(Protocol):
    """What `zoco.batch.run` needs of an executor."""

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
        self._ctx.set_forkserver_preload(["zoco.batch.run", "zoco.solver", "zoco.metrics", "zoco.rollout.cpu",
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
                out.append(job.entry("failed", f"worker died (exit code {proc.exitcode}) on all "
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
        entry = job.entry("failed", _error_text(err))
    write_part(Path(parts_dir), entry)


def _exit_with_parent(alive) -> None:
    with contextlib.suppress(EOFError):
        alive.recv()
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
                out.append(job.entry("failed", _error_text(err.cause) if err.cause else str(err)))
            except self._ray.exceptions.RayError as err:
                out.append(job.entry("failed", f"Ray task lost after retries: {type(err).__name__}: {err}"))
        return out

    def shutdown(self) -> None:
        for ref in self._refs:
            self._ray.cancel(ref, force=True)
        self._refs.clear()
        if self._own:
            self._ray.shutdown()


def _ray_task(job_fn: JobFunction, job: Job, threads: int) -> Entry:
    return job_fn(job, threads)
