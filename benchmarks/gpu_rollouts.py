"""One CEM iteration at N = 1024, T = 200 on every available rollout backend, side by side.

For each backend (default: cpu and every installed GPU backend, on whatever device it finds):
build the trot problem, compile (MJX: ahead-of-time XLA compilation; Warp: kernel compilation or
cache load, CUDA graph capture and one warm-up rollout), then run `--iterations` full CEM
iterations (sample, spline, rollout, contact extraction, cost, update) and report the fastest.

    python benchmarks/gpu_rollouts.py [--samples 1024] [--horizon 200] [--iterations 2]
                                      [--backends cpu mjx mjx-f32 mjx-x64 warp]

`mjx` uses the backend's default precision (x64 on a CPU, float32 on a GPU); `mjx-f32` and
`mjx-x64` force one. Target (issue 6): under 100 ms per iteration on an H100-class GPU.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

import zoco
from zoco import solver
from zoco.rollout.base import default_threads
from zoco.rollout.registry import backend_installed, create_backend

_VARIANTS = {"cpu": ("cpu", {}), "mjx": ("mjx", {}), "mjx-f32": ("mjx", {"x64": False}),
             "mjx-x64": ("mjx", {"x64": True}), "warp": ("warp", {})}


def measure(variant: str, n: int, horizon: int, iterations: int, threads: int | None) -> dict:
    name, options = _VARIANTS[variant]
    config = zoco.get_task("trot").default_config().updated(
        {"optimizer": {"samples": n, "iterations": iterations}, "horizon": horizon, "threads": threads,
         "preset": "paper"})  # Table I's implicitfast, as docs/backends.md measured
    problem = zoco.build_problem(config)
    with create_backend(name, problem.compiled, problem.stance, horizon, threads, **options) as backend:
        compile_s = backend.compile(n) if hasattr(backend, "compile") else 0.0
        marks = [(time.perf_counter(), backend.stepping_time)]
        solver.run(problem, backend=backend,
                   on_iteration=lambda record: marks.append((time.perf_counter(), backend.stepping_time)))
        describe = backend.describe()
    wall, stepping = np.diff(np.array(marks), axis=0).T  # per iteration, (K,) each
    fastest = int(np.argmin(wall))
    best, stepping = float(wall[fastest]), float(stepping[fastest])
    if name == "warp":  # its compile() includes one rollout: report the compilation alone
        compile_s = max(compile_s - stepping, 0.0)
    return {"backend": variant, "device": describe, "ms": 1e3 * best, "stepping_ms": 1e3 * stepping,
            "rollouts_s": n / best, "steps_s": n * horizon / best, "compile_s": compile_s}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--samples", type=int, default=1024)
    parser.add_argument("--horizon", type=int, default=200)
    parser.add_argument("--iterations", type=int, default=2, help="timed CEM iterations per backend (fastest reported)")
    parser.add_argument("--threads", type=int, default=None, help="CPU backend threads [all cores]")
    parser.add_argument("--backends", nargs="+", choices=sorted(_VARIANTS), default=None)
    args = parser.parse_args()
    variants = args.backends or [v for v in ("cpu", "mjx", "warp") if backend_installed(_VARIANTS[v][0])]
    print(f"# N={args.samples} T={args.horizon}, fastest of {args.iterations} CEM iteration(s); "
          f"{platform.processor() or platform.machine()}, {default_threads()} cores usable, "
          f"os.cpu_count={os.cpu_count()}")
    rows = []
    for variant in variants:
        start = time.perf_counter()
        rows.append(measure(variant, args.samples, args.horizon, args.iterations, args.threads))
        print(f"# {variant} done in {time.perf_counter() - start:.0f} s", flush=True)
    header = ("backend", "device", "ms/iteration", "stepping ms", "rollouts/s", "steps/s", "compile s")
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for r in rows:
        print(f"| {r['backend']} | {r['device']} | {r['ms']:.0f} | {r['stepping_ms']:.0f} | {r['rollouts_s']:.0f} "
              f"| {r['steps_s']:.3g} | {r['compile_s']:.1f} |")
    print("# stepping: the backend's simulation call alone. compile: mjx, XLA compilation for this (N, T); warp, "
          "warm-up minus one rollout (kernel compilation, ~0 when Warp's kernel cache has them, and CUDA graph "
          "capture)")


if __name__ == "__main__":
    main()
