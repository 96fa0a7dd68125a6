"""Periodic gaits: a contact plan on one patch from a period, a duty factor and phase offsets.

A gait has one phase offset per end-effector of the robot, in the robot's order. The presets in
`GAITS` are quadruped gaits (trot, pronk, bound: offsets in the order front-left, front-right,
rear-left, rear-right, the Go2's FL FR RL RR) and biped gaits (walk, hop: left, right).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from zoco.errors import PlanError
from zoco.plan import NO_CONTACT, ContactPlan


@dataclass(frozen=True)
class Gait:
    """A periodic gait: end-effector i is in stance while ((t - stance_start) / period - offset_i) mod 1 < duty.

    Attributes:
        period: gait cycle duration (s).
        duty: fraction of the cycle each end-effector is in stance.
        offsets: phase offset of each end-effector in the robot's order, in cycles.
        stance_start: all end-effectors in stance for this long at the start (s).
        stance_end: all end-effectors in stance for this long at the end (s).
    """

    period: float
    duty: float
    offsets: tuple[float, ...]
    stance_start: float = 0.0
    stance_end: float = 0.0

    def __post_init__(self) -> None:
        if self.period <= 0:
            raise PlanError(f"gait period must be positive, got {self.period}")
        if not 0 < self.duty <= 1:
            raise PlanError(f"gait duty factor must be in (0, 1], got {self.duty}")
        if not self.offsets:
            raise PlanError("gait needs one phase offset per end-effector, got none")
        if self.stance_start < 0 or self.stance_end < 0:
            raise PlanError("stance_start and stance_end must be non-negative")

    def plan(self, horizon: int, dt: float, end_effectors: Sequence[str], patch: str = "floor") -> ContactPlan:
        """The contact plan of this gait on one patch, `horizon` steps of `dt`, for a robot with
        these end-effectors (one phase offset each)."""
        if len(self.offsets) != len(end_effectors):
            raise PlanError(f"gait needs one phase offset per foot {list(end_effectors)}, got {len(self.offsets)}")
        t = np.arange(horizon)[:, None] * dt
        phase = ((t - self.stance_start) / self.period - np.asarray(self.offsets)[None, :]) % 1.0
        stance = phase < self.duty - 1e-9
        stance |= t < self.stance_start - 1e-9
        stance |= t >= horizon * dt - self.stance_end - 1e-9
        return ContactPlan(np.where(stance, 0, NO_CONTACT), (patch,), dt, end_effectors=tuple(end_effectors))


GAITS: dict[str, Gait] = {
    # Diagonal pairs (FL+RR, FR+RL) alternate.
    "trot": Gait(period=0.5, duty=0.6, offsets=(0.0, 0.5, 0.5, 0.0), stance_start=0.2),
    # All four feet together.
    "pronk": Gait(period=0.5, duty=0.6, offsets=(0.0, 0.0, 0.0, 0.0), stance_start=0.2),
    # Front pair, then rear pair.
    "bound": Gait(period=0.5, duty=0.6, offsets=(0.0, 0.0, 0.5, 0.5), stance_start=0.2),
    # Biped: left, right, alternating single support with 0.1 s of double support at each switch.
    "walk": Gait(period=1.0, duty=0.6, offsets=(0.0, 0.5), stance_start=0.2),
    # Biped: both feet together, 0.2 s flights.
    "hop": Gait(period=0.5, duty=0.6, offsets=(0.0, 0.0), stance_start=0.2),
}
"""Gait presets: the quadruped gaits' period, duty factor and initial stance were chosen and measured
(docs/method.md); the biped gaits' are first choices (docs/robots.md)."""
