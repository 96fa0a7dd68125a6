"""Rollout speed of each robot's model beside the built-in Go2's, side by side in one run.

For every robot: its task's problem is built, then rollouts of N samples x T steps of the stance's
servo targets plus noise run on the CPU backend; the robots alternate, and each number is the
median over the rounds. Also prints each rollout model's size. `go2-mjcf` is the built-in Go2
written to MJCF (`MjSpec.to_xml`) and read back through a robot file: the same model, the same speed.

    python benchmarks/robots.py [--robots go2 go2-mjcf examples/robots/barkour.yaml ...] [-n 256] [--rounds 3]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np
import yaml

import zoco
from zoco.robots.go2 import Go2
from zoco.robots.go2_constants import FEET, HOME_JOINTS
from zoco.rollout import create_backend
from zoco.rollout.base import default_threads
from zoco.settings import ModelConfig

EXAMPLES = Path(__file__).parents[1] / "examples" / "robots"


def problem(robot: str, task: str) -> zoco.Problem:
    # Table I's implicitfast for every robot, as docs/robots.md measured
    return zoco.build_problem(zoco.get_task(task).default_config().updated({"robot": robot, "preset": "paper"}))


def go2_robot_file(folder: Path) -> str:
    """The built-in Go2 as an MJCF file and a robot file for it, in `folder`."""
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    Go2().add_to(spec, ModelConfig())
    (folder / "go2.xml").write_text(spec.to_xml())
    (folder / "go2_mjcf.yaml").write_text(yaml.safe_dump({"mjcf": "go2.xml", "end_effectors": {f: f for f in FEET},
                                                          "home": HOME_JOINTS.tolist()}))
    return str(folder / "go2_mjcf.yaml")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--robots", nargs="+", default=["go2", "go2-mjcf", str(EXAMPLES / "barkour.yaml"),
                                                        str(EXAMPLES / "humanoid.yaml")])
    parser.add_argument("-n", "--samples", type=int, default=256)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--threads", type=int, default=default_threads())
    args = parser.parse_args()
    folder = Path(tempfile.mkdtemp(prefix="zoco-go2-mjcf-"))
    robots = [go2_robot_file(folder) if r == "go2-mjcf" else r for r in args.robots]
    problems = {robot: problem(robot, "trot" if len(zoco.get_robot(robot).end_effectors) == 4 else "walk")
                for robot in robots}
    rng = np.random.default_rng(0)
    times: dict[str, list[float]] = {robot: [] for robot in problems}
    backends = {robot: create_backend("cpu", p.compiled, p.stance, p.config.horizon, args.threads)
                for robot, p in problems.items()}
    ctrls = {robot: p.stance.ctrl + 0.05 * rng.standard_normal((args.samples, p.config.horizon, p.model.nu))
             for robot, p in problems.items()}
    for _ in range(args.rounds):
        for robot, backend in backends.items():
            t0 = time.perf_counter()
            backend.rollout(ctrls[robot])
            times[robot].append(time.perf_counter() - t0)
    print(f"N = {args.samples}, T = 200, {args.threads} threads, median of {args.rounds} alternating rounds")
    print("| robot | nq | nu | geoms | bodies | contact pairs | steps/s | vs go2 |")
    print("|---|---|---|---|---|---|---|---|")
    reference = None
    for robot, p in problems.items():
        m = p.model
        speed = args.samples * p.config.horizon / statistics.median(times[robot])
        reference = reference or speed
        print(f"| {zoco.get_robot(robot).name} | {m.nq} | {m.nu} | {m.ngeom} | {m.nbody} | {m.npair} | {speed:,.0f} | "
              f"{speed / reference:.2f} |")
    for backend in backends.values():
        backend.close()


if __name__ == "__main__":
    main()
