"""Bit-for-bit regression of small solves: the costs, knots and states that zoco 0.1 produced.

The numbers were recorded with zoco 0.1 (before the plug-in redesign) on an Intel Xeon with AVX-512,
MuJoCo 4.0.1, numpy 2.4, one rollout thread: every later change to the package layout, the robot,
optimizer or task interfaces must reproduce them exactly. The last bits of the rolled-out states
depend on the CPU (libraries pick their kernels for it at run time, e.g. numpy's OpenBLAS): an AMD
EPYC (Zen 3, no AVX-512) gives the same knots and contact errors and costs within 1e-15 relative,
recorded beside them (2026-12-22, the same code); an AMD EPYC with AVX-512 gives that record bit
for bit (2026-12-24). A CPU is matched to a record by its vendor and
AVX-512; on one with no record the exact test skips and the round-off test still holds it to both.
A new MuJoCo or numpy release may legitimately change the last bits (then rerun this file as a
script, `python tests/test_regression.py`, which prints this CPU's kind and current values, and say
why they changed in CHANGELOG.md).
"""

import functools
import hashlib
import platform
import re
from pathlib import Path

import numpy as np
import pytest

import zoco

# The paper's Table I (zoco 0.1's only settings) at N 32, K 4, seed 5, the current mean not among the
# samples (so that each iteration's best is a drawn sample and depends on the previous update); the
# gap's refinement at N 8, K 2.
SETTINGS = {"preset": "paper", "cem": {"samples": 32, "iterations": 4, "include_mean": False}, "seed": 5,
            "threads": 1}
TASK_SETTINGS = {"gap": {"refine": {"samples": 8, "iterations": 2}}}

RECORDED = {"x86_64 GenuineIntel avx512": {
    "trot": ("3498.452251699904", "c2f8a76a8ebae5ed", "6d9a038b7fcacba5", 300,
             ["3498.452251699904", "3713.4076380931365", "3756.9404893398155", "3762.368769533012"]),
    "pronk": ("3360.5708988970473", "547967ba575fc357", "9bfaa8b414d89406", 291,
              ["3360.5708988970473", "3776.418648004027", "3938.6037402118727", "3868.98897217005"]),
    "bound": ("3498.452251699904", "c2f8a76a8ebae5ed", "6d9a038b7fcacba5", 300,
              ["3498.452251699904", "3550.087412667475", "3701.051394596854", "3589.051200039841"]),
    "gap": ("9320.001503505939", "e0d01142a8f3340b", "d89fdbe0a6e1a2d4", 477,
            ["9101.440775819316", "9424.723813551753", "9330.222233869712", "9206.035924854114",
             "9427.119359221904", "9320.001503505939"]),
}, "x86_64 AuthenticAMD no-avx512": {
    "trot": ("3498.4522516999036", "c2f8a76a8ebae5ed", "96175c77f45a1695", 300,
             ["3498.4522516999036", "3713.4076380931365", "3756.9404893398146", "3762.36876953301"]),
    "pronk": ("3360.5708988970464", "547967ba575fc357", "146a3d8e4267e44b", 291,
              ["3360.5708988970464", "3776.418648004027", "3938.6037402118695", "3868.9889721700506"]),
    "bound": ("3498.4522516999036", "c2f8a76a8ebae5ed", "96175c77f45a1695", 300,
              ["3498.4522516999036", "3550.0874126674767", "3701.0513945968523", "3589.051200039841"]),
    "gap": ("9320.001503505939", "e0d01142a8f3340b", "48e6faf6c0593b1a", 477,
            ["9101.440775819316", "9424.723813551751", "9330.222233869705", "9206.03592485411",
             "9427.119359221906", "9320.001503505939"]),
}}
"""Per CPU kind (`cpu_kind`), per task: best cost, sha256 prefixes of the best knots (normalized)
and of qpos, contact errors, and each iteration's best cost (search, then the gap's refinement)."""
RECORDED["x86_64 AuthenticAMD avx512"] = RECORDED["x86_64 AuthenticAMD no-avx512"]
TASKS = sorted(RECORDED["x86_64 GenuineIntel avx512"])


@functools.cache
def cpu_kind() -> str:
    """The machine, the CPU's vendor and whether it has AVX-512, from Linux's /proc/cpuinfo (the
    machine alone elsewhere)."""
    try:
        info = Path("/proc/cpuinfo").read_text()
    except OSError:
        return platform.machine()
    vendor = re.search(r"^vendor_id\s*:\s*(\S+)", info, re.MULTILINE)
    flags = re.search(r"^flags\s*:(.*)$", info, re.MULTILINE)
    avx512 = "avx512" if flags and "avx512f" in flags.group(1).split() else "no-avx512"
    return f"{platform.machine()} {vendor.group(1) if vendor else 'unknown'} {avx512}"


def _digest(array: np.ndarray) -> str:
    return hashlib.sha256(np.ascontiguousarray(array).tobytes()).hexdigest()[:16]


@functools.cache
def fingerprint(task: str) -> tuple:
    config = zoco.get_task(task).default_config().updated({**SETTINGS, **TASK_SETTINGS.get(task, {})})
    result = zoco.solve(config=config, progress=False)
    traj = result.trajectory()
    return (repr(result.best.cost), _digest(traj["knots_normalized"]), _digest(traj["qpos"]),
            int(result.best.contact_errors), [repr(row["iteration_best_cost"]) for row in result.history])


@pytest.mark.parametrize("task", TASKS)
def test_small_solves_reproduce_this_cpus_recorded_costs_knots_and_states(task):
    if cpu_kind() not in RECORDED:
        pytest.skip(f"no fingerprints recorded on this CPU ({cpu_kind()}); the round-off test still runs")
    assert fingerprint(task) == RECORDED[cpu_kind()][task]


@pytest.mark.parametrize("cpu", sorted(RECORDED))
@pytest.mark.parametrize("task", TASKS)
def test_small_solves_match_every_cpus_record_but_for_round_off(task, cpu):
    """The same knots and contact errors as on every recorded CPU, and costs within 1e-12 relative
    (the two records differ by at most 9e-16; any change to the method moves them far more)."""
    cost, knots, _states, errors, history = fingerprint(task)
    recorded_cost, recorded_knots, _, recorded_errors, recorded_history = RECORDED[cpu][task]
    assert (knots, errors) == (recorded_knots, recorded_errors)
    np.testing.assert_allclose(np.array([cost, *history], dtype=float),
                               np.array([recorded_cost, *recorded_history], dtype=float), rtol=1e-12, atol=0)


if __name__ == "__main__":
    print(f"{cpu_kind()!r}: {{")
    for name in TASKS:
        print(f"    {name!r}: {fingerprint(name)!r},")
    print("}")
