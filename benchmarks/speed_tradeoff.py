"""Does the cost or the optimizer make the robot walk slower than v_des?

Solves a task at its own v_des and at faster ones (same N, K, seed), then rolls every solution out
again and scores it under the task's own cost (its v_des). If a faster solution scored lower there,
CEM would be missing better motions; if it scores higher, the cost itself prefers the slower walk,
and the per-term differences say which terms pay for speed.

    python benchmarks/speed_tradeoff.py                    # trot, v_des 0.5 and 1.0, N 256, K 100
    python benchmarks/speed_tradeoff.py --speeds 0.5 0.75 1.0 -n 512 -k 150
"""

from __future__ import annotations

import argparse

import numpy as np

from zoco import cost, metrics, solver
from zoco.api import apply_overrides
from zoco.problem import build_problem
from zoco.rollout import create_backend
from zoco.tasks import get_task


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("task", nargs="?", default="trot")
    parser.add_argument("--speeds", type=float, nargs="+", default=[1.0], help="faster v_des (m/s) to solve at")
    parser.add_argument("--samples", "-n", type=int, default=256)
    parser.add_argument("--iterations", "-k", type=int, default=100)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=None)
    args = parser.parse_args()

    config = apply_overrides(get_task(args.task).default_config(), {
        "samples": args.samples, "iterations": args.iterations, "seed": args.seed, "threads": args.threads})
    own = config.v_des[0]
    problem = build_problem(config)
    controls = {}
    for speed in [own, *[s for s in args.speeds if s != own]]:
        result = solver.run(problem if speed == own else build_problem(
            config.updated({"v_des": [speed, *config.v_des[1:]]})))
        controls[speed] = result.best.ctrl
        summary = metrics.summarize(result)
        print(f"solved at v_des {speed:.2f}: forward distance {summary['forward_distance_m']:.3f} m, "
              f"mean contact error {summary['mean_contact_error']:.3f}", flush=True)

    with create_backend("cpu", problem.compiled, problem.stance, config.horizon, 1) as backend:
        ctrl = backend.control_buffer(len(controls))
        ctrl[:] = np.stack(list(controls.values()))
        res = backend.rollout(ctrl)
    scores = solver.score(problem, res, ctrl)
    print(f"\nevery solution scored under {args.task}'s own cost (v_des {own:.2f}); difference to its own solution:")
    terms = [i for i in range(len(cost.TERMS)) if np.any(scores.terms[:, i])]
    print(f"{'solved at':>10} {'total':>9} " + " ".join(f"{cost.TERMS[i]:>18}" for i in terms))
    for row, speed in enumerate(controls):
        delta = scores.terms[row] - scores.terms[0]
        print(f"{speed:>10.2f} {scores.total[row]:>9.1f} " + " ".join(
            f"{scores.terms[row, i]:>9.1f} ({delta[i]:+7.1f})" for i in terms))


if __name__ == "__main__":
    main()
