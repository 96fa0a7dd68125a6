"""Batch throughput: jobs per hour of a fixed small spec on local processes and on a local Ray
instance, 1 vs 2 parallel jobs, and how the cores are best split between jobs and rollout threads.

    python benchmarks/batch_throughput.py            # 8 jobs x 5 configurations x 3 rounds, ~4 min
    python benchmarks/batch_throughput.py --iterations 2 --samples 16 --repeat 1    # quicker

Every configuration runs the same 8 jobs into a fresh dataset, in one process, one after the other
and interleaved over rounds (the best round of each counts: the machine may be shared), so the
ratios printed at the end are measured side by side. Per job: `solve` is the solver's own
wall time; `overhead` is what the rest costs per job (process start, building the problem, moving
the result, appending it), (elapsed x parallel jobs - total solve time) / jobs, as a fraction of
the mean solve; `write` is the time spent appending to the HDF5 file, same fraction; `cores used`
is the jobs' CPU time over the elapsed time (below the cores given: other processes took the rest),
and `jobs/core-h` the rate per core actually used, which compares configurations on a busy machine.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from zoco.batch import parse_spec, run_batch
from zoco.outputs.dataset_reader import Dataset


def spec(samples: int, iterations: int, horizon: int):
    return parse_spec({"task": "trot", "base": {"horizon": horizon, "knots": 8,
                                                "optimizer": {"samples": samples, "iterations": iterations}},
                       "grid": {"gait": ["trot", "pronk"], "v_des": [0.3, 0.5], "seed": [0, 1]}})


def trajectories(path: Path) -> tuple[dict, float]:
    """Job id -> trajectory bytes, and the jobs' CPU time summed."""
    with Dataset(path) as ds:
        return ({t.job_id: t["qpos"].tobytes() + t["ctrl"].tobytes() for t in ds},
                sum(t.metrics["cpu_time_s"] for t in ds))


def _import_zoco() -> None:
    import zoco.solver  # noqa: F401


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=64)
    parser.add_argument("--iterations", type=int, default=8)
    parser.add_argument("--horizon", type=int, default=100)
    parser.add_argument("--repeat", type=int, default=3, help="rounds; each configuration's best counts")
    parser.add_argument("--no-ray", action="store_true", help="local processes only")
    args = parser.parse_args()
    batch = spec(args.samples, args.iterations, args.horizon)
    configs = [("local", 1, 1), ("local", 2, 1), ("local", 1, 2)]
    with tempfile.TemporaryDirectory(prefix="zoco-bench-") as tmp:  # start the fork server outside the timings
        local_start = run_batch(spec(8, 1, 10), Path(tmp) / "warmup.h5", workers=1).startup_s
    ray_start = None if args.no_ray else _start_ray()
    if ray_start is not None:
        configs += [("ray", 1, 1), ("ray", 2, 1)]
    n = len(batch.jobs)
    print(f"{n} jobs: N={args.samples} K={args.iterations} T={args.horizon}, "
          f"{args.samples * args.iterations * args.horizon} simulated steps each; "
          f"best of {args.repeat} interleaved rounds")
    header = (f"{'executor':8s} {'jobs':>4s} {'thr':>3s} {'elapsed s':>9s} {'jobs/h':>7s} {'solve s/job':>11s} "
              f"{'overhead':>8s} {'write':>6s} {'cores used':>10s} {'jobs/core-h':>11s}")
    print(header)
    best, results = {}, {}
    with tempfile.TemporaryDirectory(prefix="zoco-bench-") as tmp:
        for round_ in range(args.repeat):
            for executor, workers, threads in configs:
                out = Path(tmp) / f"{executor}-{workers}x{threads}-{round_}.h5"
                r = run_batch(batch, out, workers=workers, threads=threads, ray=executor == "ray")
                assert r.done == n, f"{executor} {workers}x{threads}: {r.failed} jobs failed"
                solve = r.solve_time_s / n
                results[executor, workers, threads, round_], cpu = trajectories(out)
                row = {"elapsed": r.elapsed_s, "rate": r.jobs_per_hour, "solve": solve,
                       "overhead": (r.elapsed_s * workers - r.solve_time_s) / n / solve,
                       "write": r.write_time_s / r.solve_time_s, "cores": cpu / r.elapsed_s}
                key = executor, workers, threads
                if key not in best or row["rate"] > best[key]["rate"]:
                    best[key] = row
                print(_row(key, row) + f"   (round {round_ + 1})")
    print("best:")
    print(header)
    for key, row in best.items():
        print(_row(key, row))
    print(f"startup: fork server {local_start:.1f} s, Ray instance with 2 warm workers "
          + (f"{ray_start:.1f} s" if ray_start is not None else "-"))
    first = next(iter(results.values()))
    print(f"identical trajectories in every configuration and round: {all(v == first for v in results.values())}")
    _print_ratios({key: row["rate"] for key, row in best.items()})


def _start_ray() -> float | None:
    """Seconds to start a Ray instance with two warm workers; None without Ray."""
    try:
        import ray
    except ImportError:
        print("ray is not installed (pip install -e '.[ray]'): local processes only")
        return None
    t0 = time.perf_counter()
    ray.init(num_cpus=2, include_dashboard=False, logging_level="warning", log_to_driver=False)
    # Start both Ray workers and import zoco in them once, as the fork server does locally.
    ray.get([ray.remote(_import_zoco).options(num_cpus=1).remote() for _ in range(2)])
    return time.perf_counter() - t0


def _print_ratios(rate: dict[tuple[str, int, int], float]) -> None:
    print("ratios of jobs/h (best rounds):")
    print(f"  local, 2 jobs x 1 thread vs 1 x 1 (ideal 2): {rate['local', 2, 1] / rate['local', 1, 1]:.2f}")
    print(f"  local, 2 jobs x 1 thread vs 1 job x 2 threads: {rate['local', 2, 1] / rate['local', 1, 2]:.2f}")
    if ("ray", 2, 1) in rate:
        print(f"  ray, 2 jobs vs 1 job (ideal 2): {rate['ray', 2, 1] / rate['ray', 1, 1]:.2f}")
        print(f"  ray vs local, 2 jobs x 1 thread: {rate['ray', 2, 1] / rate['local', 2, 1]:.2f}")
        print(f"  ray vs local, 1 job x 1 thread: {rate['ray', 1, 1] / rate['local', 1, 1]:.2f}")


def _row(key: tuple[str, int, int], row: dict[str, float]) -> str:
    executor, workers, threads = key
    return (f"{executor:8s} {workers:4d} {threads:3d} {row['elapsed']:9.1f} {row['rate']:7.0f} {row['solve']:11.2f} "
            f"{row['overhead']:8.1%} {row['write']:6.1%} {row['cores']:10.2f} {row['rate'] / row['cores']:11.0f}")


if __name__ == "__main__":
    main()
