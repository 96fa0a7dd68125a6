"""The solve loop (the paper's Algorithm 1): the optimizer samples knots, a backend rolls them out,
the cost scores them, the optimizer updates; the best sample ever seen is the result."""

from __future__ import annotations

import functools
import os
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from zoco import cost
from zoco.optimizers.registry import get_optimizer
from zoco.problem import Problem, refinement
from zoco.result import Best, SolveResult
from zoco.rollout.base import RolloutBackend, RolloutResult, default_threads
from zoco.rollout.registry import create_backend

ProgressCallback = Callable[[dict[str, float]], None]
STAGES = ("sample", "spline", "stepping", "contact_extraction", "cost", "update")
"""Stages of one iteration timed in `SolveResult.stage_time_s` (stepping: the backend's simulation
call alone; contact_extraction: the rest of the backend's rollout)."""


class SampleBlocks:
    """Runs a stage on contiguous blocks of the N samples, one per thread, so that the spline and
    the cost use every core as the rollouts do (numpy releases the GIL in its loops). Samples are
    independent, so the results are bit-identical for any number of blocks."""

    def __init__(self, n: int, threads: int):
        bounds = np.linspace(0, n, min(threads, n) + 1).astype(int)
        self.slices = [slice(int(a), int(b)) for a, b in zip(bounds[:-1], bounds[1:])]
        self._pool = ThreadPoolExecutor(len(self.slices)) if len(self.slices) > 1 else None

    def map(self, stage: Callable[[slice], Any]) -> list[Any]:
        if self._pool is None:
            return [stage(self.slices[0])]
        return list(self._pool.map(stage, self.slices))

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown()


def run(problem: Problem, backend: RolloutBackend | None = None,
        on_iteration: ProgressCallback | None = None) -> SolveResult:
    """Optimize `problem`: the optimizer over all knots, then, with `refine.free_knots`, a second
    phase over the end of the best trajectory (`zoco.problem.refinement`). History rows number the
    iterations of both phases in one sequence, with their `phase` (0: the search, 1: the
    refinement); a refinement with its own cost (`refine.cost`) scores from scratch, so its best
    cost is under that cost. Ctrl-C stops after the current iteration's rollouts and returns the
    best result so far (with `interrupted` set; an interrupted first phase skips the second)."""
    config = problem.config
    check_memory(problem)
    own_backend = backend is None
    if own_backend:
        backend = create_backend(config.backend, problem.compiled, problem.stance, config.horizon, config.threads)
    start = time.perf_counter()
    try:
        phases = [_phase(problem, backend, 0, Best(), 0, start, on_iteration)]
        if config.refine.free_knots and not phases[0].interrupted:
            first = phases[0]
            carried = Best() if config.refine.cost else first.best  # a cost under other weights is no bar to beat
            phases.append(_phase(refinement(problem, first.best.knots), backend, 1, carried,
                                 first.iterations_done, start, on_iteration))
    finally:
        if own_backend:
            backend.close()
    best = next((phase.best for phase in reversed(phases) if phase.best.knots is not None), None)
    if best is None:
        raise KeyboardInterrupt("interrupted before the first iteration finished")
    stage_time = {name: sum(phase.stage_time[name] for phase in phases) for name in STAGES}
    return SolveResult(problem, best, [row for phase in phases for row in phase.history],
                       time.perf_counter() - start, stage_time, sum(phase.iterations_done for phase in phases),
                       phases[-1].interrupted, backend.describe(), [phase.summary() for phase in phases],
                       [phase.wall_time_s for phase in phases])


MEMORY_SHARE = "ZOCO_MEMORY_SHARE"
"""The environment variable of the share of available memory a solve may plan to use (default 0.8)."""


def check_memory(problem: Problem) -> None:
    """MemoryError, with the estimate, when the solve's largest arrays would not fit: per sample,
    the rollout buffers (states, sensor values, controls: T + 1 rows each), the knots and the cost's
    temporaries, for the larger of the two phases' N."""
    config, model = problem.config, problem.model
    n = max(config.optimizer.samples, config.refine.samples if config.refine.free_knots else 0)
    state = mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    per_sample = 8 * ((config.horizon + 1) * (state + model.nsensordata + model.nu + 3 * (model.nq + model.nv))
                      + config.knots * model.nu)
    need = n * per_sample
    share = float(os.environ.get(MEMORY_SHARE, "0.8"))
    available = _available_memory()
    if available is not None and need > share * available:
        raise MemoryError(f"the solve would need about {need / 1e9:,.1f} GB of memory (N={n} samples of T="
                          f"{config.horizon} steps, {per_sample / 1e6:.2f} MB each); {available / 1e9:.1f} GB are "
                          f"available and a solve plans to use at most {share:.0%} of it ({MEMORY_SHARE}): fewer "
                          "samples or a shorter horizon")


def _available_memory() -> int | None:
    """Bytes of memory available to new allocations (Linux's MemAvailable), or None if unknown."""
    try:
        with open("/proc/meminfo") as f:
            return next(int(line.split()[1]) * 1024 for line in f if line.startswith("MemAvailable:"))
    except (OSError, StopIteration, ValueError):
        return None


@dataclass
class _Phase:
    """What one optimizer phase did."""

    samples: int
    best: Best
    history: list[dict[str, float]]
    stage_time: dict[str, float]
    iterations_done: int
    interrupted: bool
    wall_time_s: float

    def summary(self) -> dict[str, Any]:
        found = self.best.knots is not None  # else interrupted before its first iteration, with a cost of its own
        return {"samples": self.samples, "iterations": self.iterations_done,
                "best_cost": self.best.cost if found else None,
                "contact_errors": self.best.contact_errors if found else None}


def _phase(problem: Problem, backend: RolloutBackend, phase: int, best: Best, first_iteration: int,
           start: float, on_iteration: ProgressCallback | None) -> _Phase:
    """The optimizer of `problem.config` from `problem`'s start knots; `best` is the best sample seen
    before it, history rows are numbered from `first_iteration` with elapsed time from `start`."""
    config = problem.config
    settings = config.optimizer
    optimizer = get_optimizer(settings.name)(settings)
    rng = np.random.default_rng(config.seed)
    n = settings.samples
    blocks = SampleBlocks(n, config.threads or default_threads())
    mean = problem.start_knots()
    frozen = np.clip(mean[:settings.frozen_knots], -1.0, 1.0)
    state = optimizer.init(mean)
    knots = np.empty((n, config.knots, problem.model.nu))
    ctrl = backend.control_buffer(n)
    history: list[dict[str, float]] = []
    stage_time = dict.fromkeys(STAGES, 0.0)
    clock = time.perf_counter
    phase_start = clock()
    interrupted = False
    done = 0
    try:
        for k in range(settings.iterations):
            t0 = clock()
            optimizer.sample(state, rng, out=knots)
            knots[:, :settings.frozen_knots] = frozen  # whatever the optimizer drew there
            if problem.mirror is not None:
                problem.mirror.project(knots)
            t1 = clock()
            blocks.map(lambda b: problem.controls.to_ctrl(knots[b], out=ctrl[b]))
            t2 = clock()
            stepping_before = backend.stepping_time
            result = backend.rollout(ctrl)
            t3 = clock()
            scores = cost.CostBreakdown.concatenate(blocks.map(functools.partial(score, problem, result, ctrl)))
            t4 = clock()
            i = int(np.argmin(scores.total))
            if scores.total[i] < best.cost:
                best = _best_of(scores, i, knots, ctrl, result, first_iteration + k)
            state = optimizer.update(state, knots, scores.total)
            t5 = clock()
            stepping = backend.stepping_time - stepping_before
            for name, dt in zip(STAGES, (t1 - t0, t2 - t1, stepping, t3 - t2 - stepping, t4 - t3, t5 - t4)):
                stage_time[name] += dt
            done = k + 1
            record = _record(problem, phase, first_iteration + k, best, scores, i) | optimizer.record(state)
            record["elapsed_s"] = clock() - start
            history.append(record)
            if on_iteration is not None:
                on_iteration(record)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        blocks.close()
    return _Phase(n, best, history, stage_time, done, interrupted, clock() - phase_start)


def _best_of(scores: cost.CostBreakdown, i: int, knots: np.ndarray, ctrl: np.ndarray, result: RolloutResult,
             iteration: int) -> Best:
    return Best(float(scores.total[i]), knots[i].copy(), ctrl[i].copy(), result.qpos[i].copy(), result.qvel[i].copy(),
                result.touching[i].copy(), result.robot_contacts[i].copy(), scores.as_dict(i),
                int(scores.contact_errors[i]), iteration)


def _record(problem: Problem, phase: int, iteration: int, best: Best, scores: cost.CostBreakdown,
            i: int) -> dict[str, float]:
    """The history row of an iteration, before the optimizer's own numbers and the elapsed time."""
    pairs = problem.config.horizon * problem.plan.patch.shape[1]
    return {
        "iteration": iteration,
        "phase": phase,
        "best_cost": best.cost,
        "iteration_best_cost": float(scores.total[i]),
        "mean_contact_error": best.contact_errors / pairs,
        "iteration_mean_contact_error": float(scores.contact_errors[i]) / pairs,
        "diverged": int(np.count_nonzero(~np.isfinite(scores.total))),
    }


def score(problem: Problem, rollout: RolloutResult, ctrl: np.ndarray,
          rows: slice = slice(None)) -> cost.CostBreakdown:
    """Cost of the rolled-out samples `rows` under `problem`'s plan, references and weights;
    `ctrl (N, T, nu)` are the controls that produced `rollout`."""
    r = rollout
    names = problem.compiled.scene.robot_contact_patches
    cols = [names.index(p) for p in problem.config.cost.forbidden_patches]
    forbidden = r.robot_contacts[rows][..., cols].sum(-1)  # (n, T) robot bodies touching a forbidden patch
    return cost.evaluate(r.qpos[rows], r.qvel[rows], ctrl[rows], r.touching[rows], forbidden, r.diverged[rows],
                         problem.plan, problem.reference, problem.config.cost)

