"""Open-loop robustness of solved trajectories: each replayed on perturbed plants (`zoco.plant`).

For every trajectory (a result directory of `zoco solve`, or every finished job of a `zoco batch`
dataset) its servo targets run open loop on the nominal plant (which must give the solve's own
contact error: the replay is bit for bit the solve's rollout), under each single perturbation of
CASES, under all of them at once, and on --draws plants drawn from FAMILY (seeded). Prints a
markdown table of realized contact error (and F where the robot fell), and the share of
trajectories that survive every draw.

    python benchmarks/robustness.py RESULT_DIR_OR_DATASET... [--draws 8] [--seed 0] [--push-time 1.0]
"""

from __future__ import annotations

import argparse
import platform
from pathlib import Path

import mujoco
import numpy as np

import zoco
from zoco.outputs.dataset_reader import Dataset
from zoco.outputs.results import load_result
from zoco.plant import PerturbConfig, outcome, replay, robustness


def cases(push_time: float) -> dict[str, PerturbConfig]:
    """The issue's perturbations one at a time and together: a 20 % payload, friction 0.6x and a 5 N s
    lateral push on the base."""
    push = {"time": push_time, "impulse": [0.0, 5.0, 0.0]}
    return {"payload 20 %": PerturbConfig(payload=0.2), "friction 0.6x": PerturbConfig(friction={"floor": 0.6}),
            f"push 5 N s at {push_time:g} s": PerturbConfig(pushes=[push]),
            "all three": PerturbConfig(payload=0.2, friction={"floor": 0.6}, pushes=[push])}


def family(push_time: float) -> PerturbConfig:
    """Up to the cases' sizes: payload 0-20 %, friction 0.6-1.0x, a lateral push of up to 5 N s either way."""
    return PerturbConfig(payload=(0.0, 0.2), friction={"floor": (0.6, 1.0)},
                         pushes=[{"time": (0.5 * push_time, 1.5 * push_time), "impulse": [0.0, (-5.0, 5.0), 0.0]}])


def trajectories(sources: list[Path]):
    """(label, problem, ctrl, the solve's contact error) of every result directory or dataset job."""
    for source in sources:
        if source.is_dir():
            loaded = load_result(source)
            yield source.name, loaded.problem, loaded.traj["ctrl"], loaded.metrics["mean_contact_error"]
            continue
        with Dataset(source) as dataset:
            for traj in dataset:
                config = zoco.SolveConfig.model_validate(traj.config)
                label = " ".join(f"{k}={v}" for k, v in traj.params.items())
                yield label, zoco.build_problem(config), traj["ctrl"], traj.mean_contact_error


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("sources", type=Path, nargs="+")
    parser.add_argument("--draws", type=int, default=8)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--push-time", type=float, default=1.0, help="seconds from the start [1.0: mid-trajectory]")
    args = parser.parse_args()
    named = cases(args.push_time)
    print(f"{platform.machine()}, MuJoCo {mujoco.__version__}; realized contact error (F: fell); "
          f"{args.draws} draws of payload 0-20 %, friction 0.6-1.0x, push up to 5 N s at "
          f"{0.5 * args.push_time:g}-{1.5 * args.push_time:g} s, seed {args.seed}\n")
    print("| trajectory | solve | nominal | " + " | ".join(named) + " | draws survived | draws' mean error |")
    print("|---" * (len(named) + 5) + "|")
    survivors = total = 0
    for label, problem, ctrl, own in trajectories(args.sources):
        cells = [f"{own:.4f}"]
        for perturb in [PerturbConfig(), *named.values()]:
            result = outcome(problem, replay(problem, ctrl, perturb))
            cells.append(f"{result['realized_contact_error']:.4f}{' F' if result['fell'] else ''}")
        drawn = robustness(problem, ctrl, family(args.push_time), args.draws, args.seed)
        survived = sum(not r["fell"] for r in drawn)
        survivors, total = survivors + (survived == args.draws), total + 1
        mean = np.mean([r["realized_contact_error"] for r in drawn])
        print(f"| {label} | " + " | ".join(cells) + f" | {survived}/{args.draws} | {mean:.4f} |")
    print(f"\n{survivors} of {total} trajectories survive all {args.draws} draws without falling")


if __name__ == "__main__":
    main()
