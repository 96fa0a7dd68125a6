"""Trot, pronk and bound at the paper's settings (Section IV-B: N = 1024, K = 200, v_des = 0.5 m/s).

Prints, per gait: mean contact error (paper: 0.02 / 0.02 / 0.06), distance travelled, final cost,
wall time and rollouts/s, then how the contact error falls with the iterations. Every run is
saved as a normal result directory under --out, with a summary.md / summary.json beside them.

    python benchmarks/paper_gaits.py [--gaits trot pronk bound] [-n 1024] [-k 200] [--seed 0]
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
from zoco.config import read_config_file
from zoco.outputs.results import write_result
from zoco.rollout.base import default_threads

PAPER = {"trot": 0.02, "pronk": 0.02, "bound": 0.06}
CHECKPOINTS = (1, 10, 25, 50, 100, 150, 200, 300, 500, 1000)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--gaits", nargs="+", default=list(PAPER))
    parser.add_argument("-n", "--samples", type=int, default=1024)
    parser.add_argument("-k", "--iterations", type=int, default=200)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=default_threads())
    parser.add_argument("--config", type=Path, help="YAML config changes applied to every gait")
    parser.add_argument("--out", type=Path, default=Path("runs/paper_gaits"))
    args = parser.parse_args()
    changes = read_config_file(args.config) if args.config else {}

    rows, curves = [], {}
    for gait in args.gaits:
        config = zoco.get_task(gait).default_config().updated(changes)
        config = apply_overrides(config, {"samples": args.samples, "iterations": args.iterations,
                                                 "seed": args.seed, "threads": args.threads})
        result = solver.run(zoco.build_problem(config))
        summary = write_result(result, args.out / gait)
        rows.append({"gait": gait, **{k: summary[k] for k in (
            "mean_contact_error", "distance_m", "final_cost", "wall_time_s", "rollouts_per_second")}})
        curves[gait] = {k: result.history[k - 1]["mean_contact_error"] for k in CHECKPOINTS
                        if k <= len(result.history)}
        print(f"{gait}: mean contact error {summary['mean_contact_error']:.3f}", flush=True)

    machine = f"{platform.machine()}, {args.threads} rollout threads, MuJoCo {mujoco.__version__}"
    lines = [f"N = {args.samples}, K = {args.iterations}, seed {args.seed}; {machine}", "",
             "| gait | mean contact error | paper | distance (m) | final cost | wall time (s) | rollouts/s |",
             "|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['gait']} | {r['mean_contact_error']:.3f} | {PAPER.get(r['gait'], float('nan')):.2f} | "
                     f"{r['distance_m']:.2f} | {r['final_cost']:.1f} | {r['wall_time_s']:.0f} | "
                     f"{r['rollouts_per_second']:.0f} |")
    checkpoints = sorted({k for c in curves.values() for k in c})
    lines += ["", "mean contact error of the best trajectory after k iterations:", "",
              "| gait | " + " | ".join(f"k={k}" for k in checkpoints) + " |",
              "|---|" + "---|" * len(checkpoints)]
    for gait, curve in curves.items():
        lines.append(f"| {gait} | " + " | ".join(f"{curve[k]:.3f}" if k in curve else "" for k in checkpoints) + " |")
    text = "\n".join(lines)
    print(text)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "summary.md").write_text(text + "\n")
    (args.out / "summary.json").write_text(json.dumps({"rows": rows, "curves": curves, "machine": machine}, indent=1))


if __name__ == "__main__":
    main()
