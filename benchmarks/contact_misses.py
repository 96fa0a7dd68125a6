"""Where a result's missed contacts are: how far each end-effector was past the distance at which
MuJoCo's contact acts, and what force it carried from its patch the step before.

A missed contact is a (step, end-effector) pair planned on a patch and touching none. For each, the
saved state after that step is rebuilt (`mj_forward` of its qpos, qvel and servo targets) and the end-effector's
distance to the planned patch measured with `mj_geomDistance`, less the pair's margin - gap (below
that distance a contact is in MuJoCo's list and its force acts, so the clearance is how far it was
out); the patch's normal force on the end-effector is read at the state before, under that step's
servo targets. Prints one line per
result and, with --json, writes one record per missed pair (docs/optimizers.md uses it for the
pronk's one-step stance losses).

    python benchmarks/contact_misses.py RESULT_DIR... [--json FILE]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import mujoco
import numpy as np

from zoco.outputs.results import LoadedResult, load_result

NEAR_MM = 0.5
"""A miss counts as near when its end-effector was at most this far past the active distance."""


def active_distance(model: mujoco.MjModel, geom: int, patch: int) -> float:
    """Margin - gap of the explicit pair of `geom` and `patch`, else of the two geoms' own (the larger)."""
    for i in range(model.npair):
        if {int(model.pair_geom1[i]), int(model.pair_geom2[i])} == {geom, patch}:
            return float(model.pair_margin[i] - model.pair_gap[i])
    return float(max(model.geom_margin[[geom, patch]]) - max(model.geom_gap[[geom, patch]]))


def normal_force(model: mujoco.MjModel, data: mujoco.MjData, geoms: np.ndarray, patch: int) -> float:
    """Summed normal force (N) of the active contacts between any of `geoms` and `patch`."""
    total, wrench = 0.0, np.zeros(6)
    for i in range(data.ncon):
        contact = data.contact[i]
        pair = {int(contact.geom1), int(contact.geom2)}
        if patch in pair and pair & set(geoms.tolist()) and contact.efc_address >= 0:
            mujoco.mj_contactForce(model, data, i, wrench)
            total += wrench[0]
    return total


def misses(result: LoadedResult) -> list[dict]:
    """One record per missed pair of `result`: step, end-effector, clearance_mm, force_before_n, single
    (the end-effector touched its planned patch at the steps before and after)."""
    model, traj = result.model, result.traj
    data = mujoco.MjData(model)
    layout, patches = result.problem.compiled.robot, result.problem.compiled.patch_geoms
    planned, realized = traj["planned_patch"], traj["realized_patch"]
    hit = (planned >= 0) & (realized == planned)

    def at_state(k: int) -> None:
        """State k with the servo targets of step k, which the contact forces at that state depend on."""
        data.qpos[:], data.qvel[:] = traj["qpos"][k], traj["qvel"][k]
        data.ctrl[:] = traj["ctrl"][min(k, len(traj["ctrl"]) - 1)]
        mujoco.mj_forward(model, data)

    records = []
    for step, ee in np.argwhere((planned >= 0) & (realized < 0)):
        patch = int(patches[planned[step, ee]])
        geoms = layout.ee_geoms[ee]
        at_state(step)  # qpos[step] is the state before the step, qpos[step + 1] the one after it
        force = normal_force(model, data, geoms, patch)
        at_state(step + 1)
        clearance = min(mujoco.mj_geomDistance(model, data, int(g), patch, 0.1, None)
                        - active_distance(model, int(g), patch) for g in geoms)
        single = (step == 0 or hit[step - 1, ee]) and (step + 1 == len(hit) or hit[step + 1, ee])
        records.append({"result": str(result.path), "step": int(step), "end_effector": layout.end_effectors[ee],
                        "clearance_mm": 1000 * clearance, "force_before_n": force, "single": bool(single)})
    return records


def summary(path: Path, records: list[dict]) -> str:
    near = [r for r in records if r["single"] and r["clearance_mm"] <= NEAR_MM and r["force_before_n"] > 0]
    clearance = np.array([r["clearance_mm"] for r in records])
    quartiles = "" if not records else " / ".join(f"{q:.2f}" for q in np.percentile(clearance, [25, 50, 75]))
    forces = [r["force_before_n"] for r in near]
    loads = f", force the step before {min(forces):.0f}-{max(forces):.0f} N" if forces else ""
    return (f"{path}: {len(records)} missed, {sum(r['single'] for r in records)} for a single step; "
            f"{len(near)} single, loaded the step before and at most {NEAR_MM} mm past the active distance"
            f"{loads}; clearance quartiles {quartiles} mm")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("results", nargs="+", type=Path, help="result directories of `zoco solve`")
    parser.add_argument("--json", type=Path, help="write one record per missed pair")
    args = parser.parse_args(argv)
    try:  # a path that is not a readable result fails here, before any line is printed
        results = [load_result(path) for path in args.results]
    except ValueError as err:
        parser.error(str(err))
    every = []
    for path, result in zip(args.results, results):
        records = misses(result)
        print(summary(path, records))
        every += records
    if args.json:
        args.json.write_text(json.dumps(every, indent=1))


if __name__ == "__main__":
    main()
