"""The outcome of a solve: the best sample found, the history of the iterations, timings."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from zoco.config import SolveConfig
from zoco.cost import realized_patch
from zoco.problem import Problem


@dataclass
class Best:
    """The lowest-cost sample seen so far."""

    cost: float = np.inf
    knots: np.ndarray | None = None
    ctrl: np.ndarray | None = None
    qpos: np.ndarray | None = None
    qvel: np.ndarray | None = None
    touching: np.ndarray | None = None
    robot_contacts: np.ndarray | None = None
    terms: dict[str, float] = field(default_factory=dict)
    contact_errors: int = 0
    iteration: int = -1


@dataclass
class SolveResult:
    """A finished (or interrupted) solve."""

    problem: Problem
    best: Best
    history: list[dict[str, float]]
    wall_time_s: float
    stage_time_s: dict[str, float]
    iterations_done: int
    interrupted: bool
    backend: str = ""
    """The backend that ran the rollouts, e.g. 'cpu (2 threads)' (the config may say 'auto')."""
    phases: list[dict[str, Any]] = field(default_factory=list)
    """Per optimizer phase (the search, then the refinement if any): samples, iterations done, best
    cost and contact errors at its end."""
    phase_time_s: list[float] = field(default_factory=list)
    """Wall time of each phase."""
    extra: dict[str, Any] = field(default_factory=dict)
    """Numbers the producer adds to metrics.json (`zoco mpc`'s closed-loop numbers)."""

    @property
    def config(self) -> SolveConfig:
        return self.problem.config

    @property
    def rollouts(self) -> int:
        """Rollouts simulated in all phases."""
        return sum(phase["samples"] * phase["iterations"] for phase in self.phases)

    def trajectory(self) -> dict[str, np.ndarray]:
        """Arrays of the best trajectory: qpos/qvel `(T + 1, ·)` including x_0, ctrl `(T, nu)`,
        knots `(s, nu)` (servo targets) and knots_normalized, touching `(T, n_ee, n_patches)`,
        realized_patch and planned_patch `(T, n_ee)` (-1: no contact)."""
        p, b = self.problem, self.best
        nq, nv = p.model.nq, p.model.nv
        x0q = p.stance.state[1:1 + nq]
        x0v = p.stance.state[1 + nq:1 + nq + nv]
        return {
            "time": p.model.opt.timestep * np.arange(p.config.horizon + 1),
            "qpos": np.vstack([x0q, b.qpos]),
            "qvel": np.vstack([x0v, b.qvel]),
            "ctrl": b.ctrl,
            "knots": p.controls.low + (b.knots + 1.0) * p.controls.half_span,
            "knots_normalized": b.knots,
            "touching": b.touching,
            "realized_patch": realized_patch(b.touching),
            "planned_patch": p.plan.patch,
            "robot_contacts": b.robot_contacts,
        }
