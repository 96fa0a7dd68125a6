"""Gait tasks at the paper's settings (Section IV-B: N = 1024, K = 200, v_des = 0.5 m/s), on any robot.

Prints, per gait and seed: mean contact error (the paper's Go2: trot 0.02, pronk 0.02, bound 0.06),
distance travelled, whether the base fell (below 70 % of its standing height), final cost, wall
time and rollouts/s, then how the contact error falls with the iterations. Every run is saved as a
normal result directory under --out, with a summary.md / summary.json beside them.

    python benchmarks/paper_gaits.py [--gaits trot pronk bound] [--robot NAME|FILE] [--seeds 0 1 2] [--preset paper]
        [-n 1024] [-k 200]
    python benchmarks/paper_gaits.py --robot examples/robots/humanoid.yaml --gaits walk hop --seeds 0 1 2
"""

from __future__ import annotations

import argparse
import json
import platform
from pathlib import Path

import mujoco

import zoco
from zoco import solver
from zoco.api import apply_overrides
from zoco.config import PRESETS, read_config_file
from zoco.outputs.results import write_result
from zoco.rollout.base import default_threads

PAPER = {"trot": 0.02, "pronk": 0.02, "bound": 0.06}
CHECKPOINTS = (1, 10, 25, 50, 100, 150, 200, 300, 500, 1000)
COLUMNS = ("mean_contact_error", "distance_m", "fell", "final_cost", "wall_time_s", "rollouts_per_second")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--gaits", nargs="+", default=list(PAPER))
    parser.add_argument("--robot", default=None, help="robot name or robot file [default: the task's, go2]")
    parser.add_argument("-n", "--samples", type=int, default=1024)
    parser.add_argument("-k", "--iterations", type=int, default=200)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0])
    parser.add_argument("--threads", type=int, default=default_threads())
    parser.add_argument("--preset", choices=sorted(PRESETS), help="paper: Table I exactly [default: the gait "
                        "tasks' defaults, blue noise under Euler]")
    parser.add_argument("--config", type=Path, help="YAML config changes applied to every gait")
    parser.add_argument("--out", type=Path, default=Path("runs/paper_gaits"))
    args = parser.parse_args()
    changes = {"preset": args.preset, **(read_config_file(args.config) if args.config else {})}
    robot = str(Path(args.robot).resolve()) if args.robot and args.robot.endswith((".yaml", ".yml")) else args.robot

    rows, curves = [], {}
    for gait in args.gaits:
        for seed in args.seeds:
            config = apply_overrides(zoco.get_task(gait).default_config().updated(changes), {
                "samples": args.samples, "iterations": args.iterations, "seed": seed, "threads": args.threads,
                "robot": robot})
            result = solver.run(zoco.build_problem(config))
            summary = write_result(result, args.out / f"{gait}-seed{seed}")
            rows.append({"gait": gait, "seed": seed, **{k: summary[k] for k in COLUMNS}})
            curves[f"{gait} seed {seed}"] = {k: result.history[k - 1]["mean_contact_error"] for k in CHECKPOINTS
                                             if k <= len(result.history)}
            print(f"{gait} seed {seed}: mean contact error {summary['mean_contact_error']:.3f}", flush=True)
    machine = f"{platform.machine()}, {args.threads} rollout threads, MuJoCo {mujoco.__version__}"
    text = table(rows, curves, f"robot {config.robot}, N = {args.samples}, K = {args.iterations}; {machine}")
    print(text)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "summary.md").write_text(text + "\n")
    (args.out / "summary.json").write_text(json.dumps({"rows": rows, "curves": curves, "machine": machine}, indent=1))


def table(rows: list[dict], curves: dict[str, dict[int, float]], title: str) -> str:
    lines = [title, "", "| gait | seed | mean contact error | paper (Go2) | distance (m) | fell | final cost | "
             "wall time (s) | rollouts/s |", "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        paper = f"{PAPER[r['gait']]:.2f}" if r["gait"] in PAPER else "-"
        lines.append(f"| {r['gait']} | {r['seed']} | {r['mean_contact_error']:.3f} | {paper} | {r['distance_m']:.2f} | "
                     f"{'yes' if r['fell'] else 'no'} | {r['final_cost']:.1f} | {r['wall_time_s']:.0f} | "
                     f"{r['rollouts_per_second']:.0f} |")
    checkpoints = sorted({k for c in curves.values() for k in c})
    lines += ["", "mean contact error of the best trajectory after k iterations:", "",
              "| run | " + " | ".join(f"k={k}" for k in checkpoints) + " |", "|---|" + "---|" * len(checkpoints)]
    for run, curve in curves.items():
        lines.append(f"| {run} | " + " | ".join(f"{curve[k]:.3f}" if k in curve else "" for k in checkpoints) + " |")
    return "\n".join(lines)


if __name__ == "__main__":
    main()
