"""Summary numbers of a solve (what ``metrics.json`` holds)."""

from __future__ import annotations

from typing import Any

import numpy as np

from zoco.cost import contact_mismatch
from zoco.plan import ContactPlan
from zoco.result import SolveResult
from zoco.robots.base import BASE_POS

FALLEN = 0.7
"""A trajectory `fell` when its base went below this share of the settled stance's height."""


def summarize(result: SolveResult) -> dict[str, Any]:
    """Summary numbers of a solve (written to metrics.json), plus the task's own outcome numbers."""
    p, b = result.problem, result.best
    traj = result.trajectory()
    n_ee = p.plan.patch.shape[1]
    start, end = traj["qpos"][0, BASE_POS], traj["qpos"][-1, BASE_POS]
    realized = traj["realized_patch"]
    names = p.compiled.patch_names
    summary = {
        "task": p.config.task,
        "robot": p.config.robot,
        "mean_contact_error": b.contact_errors / (p.config.horizon * n_ee),
        "contact_errors": b.contact_errors,
        "distance_m": float(np.linalg.norm(end[:2] - start[:2])),
        "forward_distance_m": float(end[0] - start[0]),
        "final_height_m": float(end[2]),
        "min_height_m": float(traj["qpos"][:, 2].min()),
        "fell": bool(traj["qpos"][:, 2].min() < FALLEN * p.stance.height),
        "final_cost": b.cost,
        "cost_terms": b.terms,
        "best_iteration": b.iteration,
        "iterations": result.iterations_done,
        "optimizer": p.config.optimizer.name,
        "samples": p.config.optimizer.samples,
        "interrupted": result.interrupted,
        "backend": result.backend,
        "wall_time_s": result.wall_time_s,
        "stage_time_s": result.stage_time_s,
        "rollouts_per_second": result.rollouts / result.wall_time_s,
        "steps_per_second": result.rollouts * p.config.horizon / result.wall_time_s,
        "phases": result.phases,
        "phase_time_s": result.phase_time_s,
        "patch_contacts": {name: int((realized == j).sum()) for j, name in enumerate(names)},
        "stance": {"height_m": p.stance.height, "residual_speed": p.stance.residual_speed},
    }
    summary.update(contact_error_breakdown(traj["touching"], p.plan))
    summary.update(p.task.metrics(traj, p.compiled))
    summary.update(result.extra)
    return summary


def contact_error_breakdown(touching: np.ndarray, plan: ContactPlan) -> dict[str, dict[str, int]]:
    """Where the contact errors of `touching (T, n_ee, n_patches)` are: `contact_error_kinds`, the
    (step, end-effector) errors by kind: `missed` (planned on a patch, touching none), `wrong_patch`
    (planned on a patch, touching only others) and `unplanned` (planned in the air, touching one);
    and `contact_errors_per_end_effector`. Each sums to the contact error count."""
    mismatch = contact_mismatch(touching[None], plan)[0]
    touches = touching.any(axis=-1)
    kinds = {"missed": mismatch & plan.contact & ~touches, "wrong_patch": mismatch & plan.contact & touches,
             "unplanned": mismatch & ~plan.contact}
    return {"contact_error_kinds": {kind: int(where.sum()) for kind, where in kinds.items()},
            "contact_errors_per_end_effector": dict(zip(plan.end_effectors, map(int, mismatch.sum(axis=0))))}
