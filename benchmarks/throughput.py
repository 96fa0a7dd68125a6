"""How close a zoco iteration comes to MuJoCo's own stepping speed.

In one run, for the same model, N, T and thread count, alternating:
  (b) a full zoco iteration (sample, spline, rollout, contact extraction, cost, update);
  (a) MuJoCo stepping alone: `mujoco.rollout` of the controls that iteration just rolled out,
      from the same state, with no sensors, T steps, and nothing done with the output;
and prints the median of each in steps/s, their ratio, and (b)'s breakdown by stage. Then a
scaling table over N and T: time per iteration, steps/s and peak memory of the rollout buffers
(tracemalloc sees numpy's allocations). The last line is ``ratio <value>`` for N = 1024, T = 200.

    python benchmarks/throughput.py [--threads 2] [--iterations 5] [--quick] [--no-scaling]

On a shared VM the speed of the same call drifts by 5-10 % within seconds, so one run's ratio is
noisy: repeat the run (``--no-scaling``) and look at the spread.

`--steps-only` times (a) alone on controls like a first iteration's (best of 3), which compares
models across versions: ``PYTHONPATH=OLD_CHECKOUT/src python benchmarks/throughput.py --steps-only``
against the same command without PYTHONPATH, alternated.
"""

from __future__ import annotations

import argparse
import time
import tracemalloc

import mujoco
import numpy as np
from mujoco import rollout as mj_rollout

import zoco
from zoco import solver
from zoco.problem import Problem, build_problem
from zoco.result import SolveResult
from zoco.rollout import create_backend
from zoco.rollout.base import default_threads
from zoco.stance import STATE_SPEC


def _config(task: str, n: int, horizon: int, iterations: int, threads: int, model: dict | None = None):
    changes = {"optimizer": {"samples": n, "iterations": iterations}, "horizon": horizon, "threads": threads,
               "knots": min(20, horizon), "preset": "paper"}  # Table I's implicitfast, as docs/backends.md measured
    if model:
        changes["model"] = model
    return zoco.get_task(task).default_config().updated(changes)


def zoco_iterations(problem: Problem) -> SolveResult:
    return solver.run(problem)


class SteppingAlone:
    """(a): MuJoCo stepping `ctrl (N, T, nu)` from the stance with sensors disabled, into output
    buffers and a thread pool kept from call to call, as zoco's CPU backend keeps its own."""

    def __init__(self, problem: Problem, n: int, horizon: int, threads: int):
        model = self.model = problem.model
        self.initial = np.tile(problem.stance.state, (n, 1))
        self.warmstart = np.tile(problem.stance.warmstart, (n, 1))
        # zeros, not empty: the pages are touched here, not on the first timed call
        self.state = np.zeros((n, horizon, mujoco.mj_stateSize(model, STATE_SPEC)))
        self.sensordata = np.zeros((n, horizon, model.nsensordata))
        self.datas = [mujoco.MjData(model) for _ in range(threads)]
        self.pool = mj_rollout.Rollout(nthread=threads)

    def seconds(self, ctrl: np.ndarray, repeats: int = 1) -> float:
        """Best of `repeats`."""
        model, (n, horizon, _) = self.model, ctrl.shape
        saved = model.opt.disableflags
        model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_SENSOR
        best = np.inf
        try:
            for _ in range(repeats):
                start = time.perf_counter()
                self.pool.rollout([model] * n, self.datas, self.initial, ctrl, skip_checks=True, nstep=horizon,
                                  control_spec=mujoco.mjtState.mjSTATE_CTRL.value,
                                  initial_warmstart=self.warmstart, state=self.state, sensordata=self.sensordata)
                best = min(best, time.perf_counter() - start)
        finally:
            model.opt.disableflags = saved
        return best

    def close(self) -> None:
        self.pool.close()


def representative_controls(problem: Problem, n: int, seed: int = 0) -> np.ndarray:
    """Controls like those of a first CEM iteration: `(N, T, nu)`."""
    c = problem.config.optimizer
    rng = np.random.default_rng(seed)
    mean = problem.controls.normalize(problem.stance.ctrl)
    knots = np.clip(mean + c.init_std * rng.standard_normal((n, problem.config.knots, len(mean))), -1, 1)
    return problem.controls.to_ctrl(knots)


def compare(task: str, n: int, horizon: int, iterations: int, threads: int, model: dict | None = None):
    """(b) and (a) alternating, on the same controls; returns (median steps/s of a, of b, result of b)."""
    problem = build_problem(_config(task, n, horizon, iterations, threads, model))
    stepping = SteppingAlone(problem, n, horizon, threads)
    try:
        with create_backend("cpu", problem.compiled, problem.stance, horizon, threads) as backend:
            ctrl = backend.control_buffer(n)  # the solver writes every iteration's controls here
            marks, alone = [time.perf_counter()], []

            def between_iterations(record: dict) -> None:
                marks.append(time.perf_counter())  # (b) ends
                alone.append(stepping.seconds(ctrl))
                marks.append(time.perf_counter())  # the next (b) starts

            result = solver.run(problem, backend=backend, on_iteration=between_iterations)
    finally:
        stepping.close()
    zoco = np.array(marks[1::2]) - np.array(marks[:-1:2])
    return n * horizon / np.median(alone), n * horizon / np.median(zoco), result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--task", default="trot")
    parser.add_argument("--threads", type=int, default=default_threads())
    parser.add_argument("--iterations", type=int, default=5)
    parser.add_argument("--quick", action="store_true", help="smaller scaling table")
    parser.add_argument("--steps-only", action="store_true", help="only (a), N = 1024, T = 200 (module docstring)")
    parser.add_argument("--no-scaling", action="store_true", help="only the ratio and the breakdown")
    args = parser.parse_args()

    print(f"task {args.task}, {args.threads} threads, MuJoCo {mujoco.__version__}")
    if args.steps_only:
        problem = build_problem(_config(args.task, 1024, 200, 1, args.threads))
        stepping = SteppingAlone(problem, 1024, 200, args.threads)
        seconds = stepping.seconds(representative_controls(problem, 1024), repeats=3)
        stepping.close()
        print(f"(a) MuJoCo stepping alone : {1024 * 200 / seconds:10.0f} steps/s  ({zoco.__file__})")
        return
    a, b, result = compare(args.task, 1024, 200, args.iterations, args.threads)
    total = sum(result.stage_time_s.values())
    print(f"median of {args.iterations} alternating iterations")
    print(f"(a) MuJoCo stepping alone : {a:10.0f} steps/s")
    print(f"(b) zoco iteration        : {b:10.0f} steps/s   ({1024 * 200 / b:.2f} s per iteration)")
    print("breakdown of (b):")
    for name, seconds in result.stage_time_s.items():
        print(f"  {name:20s} {1000 * seconds / result.iterations_done:9.1f} ms  {100 * seconds / total:5.1f} %")
    ratio = b / a
    if args.no_scaling:
        print(f"\nratio {ratio:.3f}")
        return

    sizes = [64, 256, 1024] if args.quick else [64, 256, 1024, 4096]
    horizons = [50, 200] if args.quick else [50, 200, 400]
    print("\nscaling (zoco iteration):")
    print(f"{'N':>6} {'T':>5} {'s/iter':>8} {'steps/s':>10} {'peak MB':>9}")
    for horizon in horizons:
        for n in sizes:
            problem = build_problem(_config(args.task, n, horizon, 1, args.threads))
            tracemalloc.start()
            res = zoco_iterations(problem)
            peak = tracemalloc.get_traced_memory()[1]
            tracemalloc.stop()
            print(f"{n:6d} {horizon:5d} {res.wall_time_s:8.3f} {n * horizon / res.wall_time_s:10.0f} "
                  f"{peak / 2**20:9.1f}")
    print(f"\nratio {ratio:.3f}")


if __name__ == "__main__":
    main()
