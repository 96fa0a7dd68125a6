"""Bit-for-bit regression of small solves: the costs, knots and states that zoco 0.1 produced.

The numbers were recorded with zoco 0.1 (before the plug-in redesign) on x86-64, MuJoCo 4.0.1,
numpy 2.4, one rollout thread: every later change to the package layout, the robot, optimizer or
task interfaces must reproduce them exactly. A new MuJoCo or numpy release may legitimately change
the last bits (then rerun this file as a script, `python tests/test_regression.py`, which prints the
current values, and say why they changed in CHANGELOG.md).
"""

import hashlib

import numpy as np
import pytest

import zoco

# N 32, K 4, seed 5, the current mean not among the samples (so that each iteration's best is a
# drawn sample and depends on the previous update); the gap's refinement at N 8, K 2.
SETTINGS = {"cem": {"samples": 32, "iterations": 4, "include_mean": False}, "seed": 5, "threads": 1}
TASK_SETTINGS = {"gap": {"refine": {"samples": 8, "iterations": 2}}}

RECORDED = {
    "trot": ("3498.452251699904", "c2f8a76a8ebae5ed", "6d9a038b7fcacba5", 300,
             ["3498.452251699904", "3713.4076380931365", "3756.9404893398155", "3762.368769533012"]),
    "pronk": ("3360.5708988970473", "547967ba575fc357", "9bfaa8b414d89406", 291,
              ["3360.5708988970473", "3776.418648004027", "3938.6037402118727", "3868.98897217005"]),
    "bound": ("3498.452251699904", "c2f8a76a8ebae5ed", "6d9a038b7fcacba5", 300,
              ["3498.452251699904", "3550.087412667475", "3701.051394596854", "3589.051200039841"]),
    "gap": ("9320.001503505939", "e0d01142a8f3340b", "d89fdbe0a6e1a2d4", 477,
            ["9101.440775819316", "9424.723813551753", "9330.222233869712", "9206.035924854114",
             "9427.119359221904", "9320.001503505939"]),
}
"""Per task: best cost, sha256 prefixes of the best knots (normalized) and of qpos, contact errors,
and each iteration's best cost (search, then the gap's refinement)."""


def _digest(array: np.ndarray) -> str:
    return hashlib.sha256(np.ascontiguousarray(array).tobytes()).hexdigest()[:16]


def fingerprint(task: str) -> tuple:
    config = zoco.get_task(task).default_config().updated({**SETTINGS, **TASK_SETTINGS.get(task, {})})
    result = zoco.solve(config=config, progress=False)
    traj = result.trajectory()
    return (repr(result.best.cost), _digest(traj["knots_normalized"]), _digest(traj["qpos"]),
            int(result.best.contact_errors), [repr(row["iteration_best_cost"]) for row in result.history])


@pytest.mark.parametrize("task", sorted(RECORDED))
def test_small_solves_reproduce_the_recorded_costs_knots_and_states(task):
    assert fingerprint(task) == RECORDED[task]


if __name__ == "__main__":
    for name in sorted(RECORDED):
        print(f"{name!r}: {fingerprint(name)!r},")
