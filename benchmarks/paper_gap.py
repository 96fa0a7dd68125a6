"""Paper Section IV-C: contact-explicit vs contact-implicit on the gap task.

For every seed, solves `gap` with its shipped contact plan (or `--plan FILE`; w_C = 7.5) and as the
contact-implicit baseline (w_C = 0, floor contacts penalized with w_floor = 7.5), everything else
equal, and prints one table row per run plus a summary per mode: goal reached, each foot's share of
the last 0.1 s on `goal`, floor contacts, mean contact error (always measured against that plan)
and wall time. Each run's result directory (config, plan, trajectory, metrics, contact chart) goes
under --out; the table also goes to --out/summary.md and the rows to --out/summary.json. Ctrl-C
or SIGTERM stops the current run after its iteration, saves it, and ends with the table of the
runs so far (the stopped one marked, and left out of its mode's summary row).

The paper's N and K (the defaults) take many hours on a few CPU cores; a quick check (the task's
second phase, N 256 and K 100, still runs after each search; `--refine 0` skips it):

    python benchmarks/paper_gap.py --samples 128 --iterations 50 --seeds 0 1 --threads 1

The task's defaults are off the paper's cost in three measured ways (README, gap section): l2
norms, a faster v_des and a running base-position term (`--help` shows their values); `--v-des 0.5
--position 0` gives the paper's v_des and Table II's terms; `--rest-on-arrival` asks the base to
come to rest once the plan's last foot has landed (`cost.rest_on_arrival`) in the search too;
`--refine F` sets how many of the last knots the second phase searches (`refine.free_knots`; 0: no
second phase, as the paper); `--preset paper` gives Table I's white noise and implicitfast instead of
the task's blue noise under Euler (the results in docs/gap.md before 2026-12-23 ran on it). For probes,
`--warm-bound V` first solves the flat `bound` task at v_des = V (same N, seed and threads,
`--warm-iterations` K) and starts every gap solve of that seed from its best knots (README, gap
section).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from zoco import solver
from zoco.api import apply_overrides
from zoco.cli.terminal import sigterm_as_ctrl_c
from zoco.config import PRESETS
from zoco.errors import ConfigError, PlanError
from zoco.outputs.results import write_result
from zoco.problem import build_problem
from zoco.rollout.base import default_threads
from zoco.tasks import get_task

MODES = ("explicit", "implicit")


def run_one(mode: str, seed: int, samples: int, iterations: int, threads: int | None, out: Path,
            v_des: float | None = None, position: float | None = None, warm_start: Path | None = None,
            plan: Path | None = None, rest_on_arrival: bool = False, refine: dict | None = None,
            every: int = 50, preset: str | None = None) -> dict:
    """One gap solve; `refine`: changes to the task's `refine` (e.g. {"free_knots": 0}), None: none."""
    config = get_task("gap").default_config().updated({"preset": preset})
    if mode == "implicit":
        config = get_task("gap").contact_implicit_config(config)
    weights = {"rest_on_arrival": rest_on_arrival, **({} if position is None else {"position": position})}
    config = config.updated({"cost": weights, "refine": refine or {}})
    config = apply_overrides(config, {"samples": samples, "iterations": iterations, "seed": seed,
                                             "threads": threads, "v_des": None if v_des is None else (v_des, 0.0, 0.0),
                                             "warm_start": str(warm_start) if warm_start else None,
                                             "plan_file": str(plan.resolve()) if plan else None})
    total = config.total_iterations

    def report(record: dict) -> None:  # a progress line every `every` iterations: runs take hours
        k = record["iteration"] + 1
        if k % every == 0 or k in (iterations, total):
            print(f"  {mode} seed {seed}: k {k}/{total}, best cost {record['best_cost']:.1f}, mean contact "
                  f"error {record['mean_contact_error']:.3f}, {record['elapsed_s']:.0f} s", flush=True)

    result = solver.run(build_problem(config), on_iteration=report)
    metrics = write_result(result, out / f"{mode}-seed{seed}")
    return {"mode": mode, "seed": seed, **{k: metrics[k] for k in (
        "goal_reached", "goal_contact_end", "floor_contacts", "mean_contact_error", "wall_time_s",
        "forward_distance_m", "interrupted", "iterations")}}


def solve_flat_bound(v_des: float, seed: int, samples: int, iterations: int, threads: int | None,
                     out: Path, preset: str | None = None) -> tuple[Path, dict]:
    """The warm start of `--warm-bound`: the flat bound at `v_des`; its result directory and metrics."""
    config = apply_overrides(get_task("bound").default_config().updated({"preset": preset}), {  # the gap's physics
        "samples": samples, "iterations": iterations, "seed": seed, "threads": threads, "v_des": (v_des, 0.0, 0.0)})
    directory = out / f"bound-v{v_des:g}-seed{seed}"
    metrics = write_result(solver.run(build_problem(config)), directory)
    return directory, metrics


def table(rows: list[dict]) -> str:
    lines = ["| mode | seed | goal reached | on goal, last 0.1 s (FL FR RL RR) | floor contacts | mean contact error | "
             "forward distance (m) | wall time (s) |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        seed = f"{r['seed']} (stopped at k = {r['iterations']})" if r["interrupted"] else r["seed"]
        lines.append(f"| {r['mode']} | {seed} | {'yes' if r['goal_reached'] else 'no'} | "
                     f"{' '.join(f'{f:.1f}' for f in r['goal_contact_end'])} | {r['floor_contacts']} | "
                     f"{r['mean_contact_error']:.3f} | {r['forward_distance_m']:.2f} | {r['wall_time_s']:.1f} |")
    for mode in MODES:
        # A stopped run has fewer iterations than the rest: its row stands, the summary leaves it out.
        rs = [r for r in rows if r["mode"] == mode and not r["interrupted"]]
        if not rs:
            continue
        err = np.array([r["mean_contact_error"] for r in rs])
        lines.append(f"| **{mode}** | all {len(rs)} finished | {sum(r['goal_reached'] for r in rs)}/{len(rs)} | | "
                     f"{np.mean([r['floor_contacts'] for r in rs]):.1f} (mean) | {err.mean():.3f} +- {err.std():.3f} | "
                     f"{np.mean([r['forward_distance_m'] for r in rs]):.2f} | "
                     f"{np.mean([r['wall_time_s'] for r in rs]):.1f} (mean) |")
    return "\n".join(lines)


def run_all(args: argparse.Namespace) -> list[dict]:
    """Every (seed, mode) run of `args` in turn; the rows so far once one is interrupted."""
    rows = []
    try:
        with sigterm_as_ctrl_c():
            for row in runs(args):
                rows.append(row)
                if row["interrupted"]:  # it is saved; the runs after it are not started
                    break
    except KeyboardInterrupt:  # before a run's first iteration finished: that run has nothing to save
        print("interrupted before a run's first iteration finished: the table has the runs before it", flush=True)
    return rows


def runs(args: argparse.Namespace) -> Iterator[dict]:
    """The row of each (seed, mode) run of `args`, solved as it is asked for."""
    for seed in args.seeds:
        warm_start = None
        if args.warm_bound is not None:
            warm_start, flat = solve_flat_bound(args.warm_bound, seed, args.samples, args.warm_iterations,
                                                args.threads, args.out, args.preset)
            print(f"flat bound at {args.warm_bound:g} m/s, seed {seed}: mean contact error "
                  f"{flat['mean_contact_error']:.3f}, distance {flat['distance_m']:.2f} m, {flat['wall_time_s']:.0f} s",
                  flush=True)
            if flat["interrupted"]:
                return
        for mode in args.modes:
            row = run_one(mode, seed, args.samples, args.iterations, args.threads, args.out, args.v_des,
                          args.position, warm_start, args.plan, args.rest_on_arrival,
                          None if args.refine is None else {"free_knots": args.refine}, preset=args.preset)
            print(f"{mode} seed {seed}: {json.dumps(row)}", flush=True)
            yield row


def main() -> None:
    gap = get_task("gap").default_config()
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--samples", "-n", type=int, default=1024, help="N, samples per iteration")
    parser.add_argument("--iterations", "-k", type=int, default=1000, help="K, CEM iterations")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--threads", type=int, default=None, help="rollout threads [default: all cores]")
    parser.add_argument("--modes", nargs="+", choices=MODES, default=list(MODES))
    parser.add_argument("--out", type=Path, default=Path("runs/paper_gap"))
    parser.add_argument("--v-des", type=float, default=None,
                        help=f"the gap's forward v_des (m/s) [default: the task's, {gap.v_des[0]:g}; paper: 0.5]")
    parser.add_argument("--position", type=float, default=None,
                        help=f"w_position, running base-position weight [default: the task's, {gap.cost.position:g}; "
                             "Table II: 0]")
    parser.add_argument("--rest-on-arrival", action="store_true",
                        help="cost.rest_on_arrival in the search too (the task's refinement has it): the desired "
                             "velocity is 0 once the plan's last foot has landed on the patch it ends on (1.73 s on "
                             "the shipped plan) [default: off: Table II's constant v_des]")
    parser.add_argument("--refine", type=int, default=None, metavar="F",
                        help="refine.free_knots: after the K iterations, a second phase over the last F knots "
                             f"({gap.refine.describe()}); 0: none, as the paper [default: the task's, "
                             f"{gap.refine.free_knots}]")
    parser.add_argument("--plan", type=Path, default=None, metavar="FILE",
                        help="contact plan file of both modes [default: the shipped plan]")
    parser.add_argument("--warm-bound", type=float, default=None, metavar="V",
                        help="warm-start each seed from a flat bound solved at v_des = V [default: no warm start]")
    parser.add_argument("--warm-iterations", type=int, default=100, help="K of the flat bound solve")
    parser.add_argument("--preset", choices=sorted(PRESETS), help="paper: Table I's white noise and implicitfast "
                        "[default: the task's blue noise under Euler]")
    args = parser.parse_args()
    if args.plan is not None:  # a bad plan file fails here, not after a flat warm-up solve or a first run
        try:
            build_problem(gap.updated({"plan_file": str(args.plan.resolve())}))
        except (ConfigError, PlanError) as err:
            parser.error(str(err))

    rows = run_all(args)
    machine = f"{os.cpu_count()}-core {platform.machine()} CPU, {args.threads or default_threads()} rollout thread(s)"
    variant = (f", v_des {gap.v_des[0] if args.v_des is None else args.v_des:g} m/s, w_position "
               f"{gap.cost.position if args.position is None else args.position:g}")
    if args.rest_on_arrival:
        variant += ", rest on arrival"
    refine = gap.refine if args.refine is None else gap.refine.model_copy(update={"free_knots": args.refine})
    variant += f", then refining the {refine.describe()}" if refine.free_knots else ", no refinement"
    if args.plan is not None:
        variant += f", plan {args.plan}"
    if args.preset is not None:
        variant += f", preset {args.preset}"
    if args.warm_bound is not None:
        variant += f", warm start: flat bound at {args.warm_bound:g} m/s, K = {args.warm_iterations}"
    text = f"gap, N = {args.samples}, K = {args.iterations}{variant}, {machine}\n\n{table(rows)}\n"
    print("\n" + text)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "summary.md").write_text(text)
    (args.out / "summary.json").write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
