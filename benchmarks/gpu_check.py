"""The five-minute GPU check (issue 32): zoco's MJX and Warp backends measured on one machine.

    python benchmarks/gpu_check.py [OUT] [--small] [--backends cpu mjx warp] [--parts iteration ...]

Parts (docs/backends.md, "GPU run kit"), each with a budget (`BUDGETS`, 280 s together, inside
gpu_check.sh's `timeout 300`): iteration (one CEM iteration per backend, N 1024, T 200), equivalence
(the backend tests' rollouts on each backend's own device against the CPU backend), scaling (N 256
to 16384), trot (the paper-settings trot on the fastest GPU backend) and tests (pytest
tests/test_backends_gpu.py in its own process, on the CPU devices the tests are written for). A
compilation cannot be cut short, so a part may overrun and leave the rest less; a part or backend
that fails is reported and the check goes on. gpu_check.json and gpu_check.md go to OUT (default
$OUT, else .) after every part. `--small` (N <= 256, T 20, trot K 2) runs the same code on a CPU.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import time
from dataclasses import dataclass, replace
from functools import partial
from pathlib import Path

import numpy as np

import zoco  # zoco imports no JAX until a backend is resolved: main() sets XLA's flags first
from gpu_check_report import Report  # beside this file: on sys.path when it runs as a script
from zoco import solver
from zoco.rollout.registry import create_backend, resolve_backend

ROOT = Path(__file__).resolve().parents[1]
BUDGETS = {"iteration": 60, "equivalence": 20, "scaling": 70, "trot": 70, "tests": 60}
CPU_TROT = {"mean_contact_error": 0.00125, "wall_time_s": 464.0, "machine": "2-core x86_64 VM, idle, 2 threads"}
"""The paper-settings trot (seed 0) on the CPU backend (docs/results.md, README)."""
TOLERANCES = {"x64": (1e-9, 1e-7), "float32": (1e-5, 1e-3)}
"""qpos / qvel over 20 steps in tests/test_backends_gpu.py: MJX in x64 and, for float32, Warp."""


@dataclass(frozen=True)
class Sizes:
    samples: int = 1024
    horizon: int = 200
    knots: int | None = None  # None: the trot's default
    sweep: tuple[int, ...] = (256, 1024, 4096, 16384)
    trot_samples: int = 1024
    trot_iterations: int = 200
    timed: int = 3  # iterations timed after the warm-up one
    threads: int | None = None  # CPU threads (CPU backend, spline, cost); None: all cores


SMALL = Sizes(64, 20, 4, (64, 256), 256, 2, 2)


def trot(sizes: Sizes, samples: int, iterations: int):
    update = {"optimizer": {"samples": samples, "iterations": iterations}, "horizon": sizes.horizon,
              "threads": sizes.threads, "seed": 0, "preset": "paper"}  # Table I, as CPU_TROT ran
    return zoco.build_problem(zoco.get_task("trot").default_config().updated(
        update | ({"knots": sizes.knots} if sizes.knots else {})))


def backend_for(name: str, problem, sizes: Sizes):
    return create_backend(name, problem.compiled, problem.stance, problem.config.horizon, sizes.threads)


def timed_solve(problem, backend, deadline: float):
    """`solver.run` and its per-iteration (wall, stepping) seconds; stops after the iteration ending past `deadline`."""
    marks = [(time.perf_counter(), backend.stepping_time)]

    def on_iteration(record):
        marks.append((time.perf_counter(), backend.stepping_time))
        if marks[-1][0] > deadline:
            raise KeyboardInterrupt  # solver.run keeps the best so far and returns it

    result = solver.run(problem, backend=backend, on_iteration=on_iteration)
    wall, stepping = np.diff(np.array(marks), axis=0).T
    return result, wall, stepping


def peak_memory(backend) -> float | None:
    """Peak device MiB so far in this process: JAX's allocator (MJX), Warp's memory pool; None on a CPU."""
    peak = None
    if backend.name == "mjx":
        peak = (sys.modules["jax"].devices()[0].memory_stats() or {}).get("peak_bytes_in_use")
    elif backend.name == "warp" and backend.device.is_cuda:
        peak = sys.modules["warp"].get_mempool_used_mem_high(backend.device)
    return None if peak is None else round(peak / 2**20, 1)


def measure(name: str, sizes: Sizes, n: int, deadline: float) -> dict:
    """One warm-up and up to `sizes.timed` CEM iterations of the trot on backend `name` at N = `n`
    (at least 10 s of iterations, whatever the deadline; `iterations` 0: the warm-up's time)."""
    problem = trot(sizes, n, 1 + sizes.timed)
    with backend_for(name, problem, sizes) as backend:
        compile_s = backend.compile(n) if hasattr(backend, "compile") else 0.0
        if name == "warp":  # its compile() includes one rollout; report the compilation alone
            compile_s = max(compile_s - backend.stepping_time, 0.0)
        _, wall, stepping = timed_solve(problem, backend, max(deadline, time.perf_counter() + 10))
        row = {"backend": name, "device": backend.describe(), "samples": n, "compile_s": round(compile_s, 2),
               "first_iteration_s": round(float(wall[0]), 3), "iterations": len(wall) - 1,
               "peak_device_mib": peak_memory(backend)}
    timed, steps = (wall[1:], stepping[1:]) if len(wall) > 1 else (wall, stepping)
    ms = 1e3 * float(np.median(timed))
    return row | {"ms": round(ms, 1), "stepping_ms": round(1e3 * float(np.median(steps)), 1),
                  "rollouts_s": round(n / ms * 1e3)}


def attempt(name: str, n: int, work) -> dict:
    """`work()`, or a row saying why it failed: one backend's error must not cost the other rows."""
    try:
        return work()
    except Exception as err:  # reported in its row
        return {"backend": name, "samples": n, "status": f"error: {type(err).__name__}: {err}"}


def compare(name: str, problem, sizes: Sizes, ctrl: np.ndarray, cpu) -> dict:
    """Backend `name`'s rollout of `ctrl` against the CPU backend's `cpu` (its first 8 rows)."""
    steps = min(20, sizes.horizon)
    with backend_for(name, problem, sizes) as backend:
        out = backend.rollout(ctrl)
        tq, tv = TOLERANCES["x64" if getattr(backend, "x64", False) else "float32"]
        dq, dv, dq_all = (float(np.abs(a[:8, :t] - b[:, :t]).max()) for a, b, t in
                          ((out.qpos, cpu.qpos, steps), (out.qvel, cpu.qvel, steps), (out.qpos, cpu.qpos, None)))
        same = bool((out.touching[:8, :steps] == cpu.touching[:, :steps]).all())
        return {"backend": name, "device": backend.describe(), "steps": steps, "max_dqpos": dq, "max_dqvel": dv,
                "contacts_equal": same, "tolerances": [tq, tv], "within": dq <= tq and dv <= tv and same,
                "max_dqpos_all_steps": dq_all,
                "contacts_equal_all_steps": float((out.touching[:8] == cpu.touching).mean())}


def part_equivalence(gpu: list[str], sizes: Sizes, deadline: float) -> dict:
    problem = trot(sizes, sizes.samples, 2)
    stance = problem.stance
    ctrl = np.broadcast_to(stance.ctrl, (sizes.samples, sizes.horizon, len(stance.ctrl))).copy()
    ctrl[1, :, 1], ctrl[1, :, 2] = 1.6, -2.5  # as in the tests: the stance, a lifted front-left foot, noise
    ctrl[2:8] += 0.3 * np.random.default_rng(0).standard_normal(ctrl[2:8].shape)
    with backend_for("cpu", problem, sizes) as backend:
        cpu = backend.rollout(ctrl[:8])
    rows = [attempt(name, sizes.samples, partial(compare, name, problem, sizes, ctrl, cpu))
            if time.perf_counter() < deadline else {"backend": name, "status": "skipped: out of time"} for name in gpu]
    return {"status": "ok", "rows": rows}


def part_scaling(gpu: list[str], sizes: Sizes, known: dict, deadline: float) -> dict:
    """ms per iteration over `sizes.sweep`, the iteration part's N reused, the sizes above it first;
    a size whose estimated cost (from the last one measured) would pass the deadline is skipped."""
    order = sorted(sizes.sweep, key=lambda n: (n < sizes.samples, n))
    rows, notes = [], {}
    for i, name in enumerate(gpu):
        end = time.perf_counter() + (deadline - time.perf_counter()) / (len(gpu) - i)
        last = None
        for n in order:
            row = known.get((name, n))
            if row is None and last is not None:
                guess = last["compile_s"] + (2 + sizes.timed) * last["ms"] * n / last["samples"] / 1e3
                if time.perf_counter() + guess > end:
                    rows.append({"backend": name, "samples": n, "status": f"skipped: ~{guess:.0f} s, no time left"})
                    continue
            row = row or attempt(name, n, partial(measure, name, sizes, n, end))
            rows.append(row)
            last = row if "ms" in row else last
        notes[name] = growth(name, sorted((r for r in rows if r["backend"] == name and "ms" in r),
                                          key=lambda r: r["samples"]))
    return {"status": "ok", "rows": rows, "growth": notes}


def growth(name: str, rows: list[dict]) -> str:
    """Where ms/iteration stops growing sub-linearly in N: the first step within 10 % of proportional."""
    if len(rows) < 2:
        return f"{name}: fewer than two sizes measured"
    for a, b in zip(rows, rows[1:]):
        ratio, factor = b["samples"] / a["samples"], b["ms"] / a["ms"]
        if factor >= 0.9 * ratio:
            return f"{name}: sub-linear up to N={a['samples']}; N x{ratio:g} to {b['samples']} costs x{factor:.2f}"
    return f"{name}: still sub-linear at N={rows[-1]['samples']}, the largest measured"


def part_trot(name: str, sizes: Sizes, small: bool, deadline: float) -> dict:
    problem = trot(sizes, sizes.trot_samples, sizes.trot_iterations)
    pairs = problem.config.horizon * problem.plan.patch.shape[1]
    with backend_for(name, problem, sizes) as backend:
        compile_s = backend.compile(sizes.trot_samples) if hasattr(backend, "compile") else 0.0
        start = time.perf_counter()
        result, wall, _ = timed_solve(problem, backend, deadline)
        wall_s, device = time.perf_counter() - start, backend.describe()
    best = result.best
    with backend_for("cpu", problem, sizes) as cpu:
        replayed = solver.score(problem, cpu.rollout(best.ctrl[None]), best.ctrl[None]).contact_errors[0]
    return {"status": "stopped at the time budget" if result.interrupted else "ok", "backend": name,
            "device": device, "samples": sizes.trot_samples, "iterations": sizes.trot_iterations,
            "iterations_done": result.iterations_done, "compile_s": round(compile_s, 2),
            "wall_time_s": round(wall_s, 1),
            "ms_per_iteration": round(1e3 * float(np.median(wall)), 1), "final_cost": round(best.cost, 2),
            "mean_contact_error": best.contact_errors / pairs, "cpu_replay_mean_contact_error": replayed / pairs,
            "cpu_reference": CPU_TROT, "comparable": not small and result.iterations_done == 200}


def part_tests(small: bool, deadline: float) -> dict:
    """The equivalence tests in their own process: they fix XLA's flags and x64 for the process."""
    args = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "tests/test_backends_gpu.py"]
    if small:  # the tests without an MJX compilation: seconds instead of minutes on a CPU
        args += ["-k", "contact_matching or auto or missing_extra"]
    flags = os.environ.get("XLA_FLAGS", "")  # this process's (zoco's MJX import added one): keep the tests' -O0
    env = {**os.environ, "JAX_PLATFORMS": "cpu", "XLA_FLAGS": f"--xla_backend_optimization_level=0 {flags}"}
    start = time.perf_counter()
    try:
        done = subprocess.run(args, cwd=ROOT, env=env, capture_output=True, text=True, timeout=deadline - start)
    except subprocess.TimeoutExpired:
        return {"status": f"timed out after {time.perf_counter() - start:.0f} s"}
    lines = done.stdout.strip().splitlines()
    summary = next((line for line in reversed(lines) if re.search(r"\d+ (passed|failed|error)", line)), "")
    return {"status": "ok" if done.returncode == 0 else f"failed (exit {done.returncode})", "summary": summary,
            "wall_s": round(time.perf_counter() - start, 1), "tail": lines[-15:] if done.returncode else []}


def parse(argv: list[str] | None) -> tuple[argparse.Namespace, Sizes]:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("out", nargs="?", default=os.environ.get("OUT", "."), type=Path)
    parser.add_argument("--small", action="store_true", help="CPU-sized: N <= 256, T 20, trot K 2")
    parser.add_argument("--backends", nargs="+", default=["cpu", "mjx", "warp"])
    parser.add_argument("--parts", nargs="+", choices=list(BUDGETS), default=list(BUDGETS))
    for flag in ("samples", "horizon", "trot-samples", "trot-iterations", "threads"):
        parser.add_argument(f"--{flag}", type=int)
    parser.add_argument("--sweep", type=int, nargs="+")
    args = parser.parse_args(argv)
    flags = os.environ.get("XLA_FLAGS", "")
    if args.small and "optimization_level" not in flags:  # unoptimized XLA CPU code compiles ~2x faster
        os.environ["XLA_FLAGS"] = f"{flags} --xla_backend_optimization_level=0".strip()
    os.environ.setdefault("XLA_PYTHON_CLIENT_PREALLOCATE", "false")  # else JAX takes 75 % of the GPU from Warp
    given = {k: v for k, v in vars(args).items() if k in Sizes.__dataclass_fields__ and v is not None}
    sizes = replace(SMALL if args.small else Sizes(), **given | ({"sweep": tuple(args.sweep)} if args.sweep else {}))
    return args, sizes


def main(argv: list[str] | None = None) -> dict:
    args, sizes = parse(argv)
    backends = {}
    for name in args.backends:  # first: zoco's MJX import sets the XLA flag it needs before JAX starts
        try:
            resolve_backend(name)
            backends[name] = "installed"
        except Exception as err:  # ValueError for a missing extra; anything a broken install raises
            backends[name] = f"skipped: {err}"
    report = Report(args.out, sizes, args.small, BUDGETS)
    report.data["backends"] = backends
    ready = [n for n in args.backends if backends[n] == "installed"]
    gpu, parts, known = [n for n in ready if n != "cpu"], args.parts, {}
    if "iteration" in parts:
        done = report.run("iteration", lambda d: {"status": "ok", "rows": [
            attempt(n, sizes.samples, partial(measure, n, sizes, sizes.samples, d)) for n in ready]})
        known = {(r["backend"], r["samples"]): r for r in done.get("rows", []) if "ms" in r}
    if "equivalence" in parts:
        report.run("equivalence", lambda d: part_equivalence(gpu, sizes, d))
    if "scaling" in parts:
        report.run("scaling", lambda d: part_scaling(gpu, sizes, known, d))
    if "trot" in parts:
        timed = [r for r in known.values() if r["backend"] in gpu] or [{"backend": n, "ms": 0} for n in gpu[:1]]
        fastest = min(timed, key=lambda r: r["ms"])["backend"] if timed else None
        report.run("trot", lambda d: part_trot(fastest, sizes, args.small, d) if fastest
                   else {"status": "skipped: no GPU backend installed"})
    if "tests" in parts:
        report.run("tests", lambda d: part_tests(args.small, d))
    print((args.out / "gpu_check.md").read_text())
    return report.data


if __name__ == "__main__":
    main()
