"""The gait tasks: a periodic gait preset on flat ground (the paper's Section IV-B for quadrupeds;
walk and hop for robots with two feet)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from zoco.config import GaitConfig, SolveConfig
from zoco.errors import ConfigError, PlanError
from zoco.gaits import GAITS
from zoco.plan import ContactPlan
from zoco.scenes.base import Scene, flat_scene
from zoco.scenes.compile import CompiledScene
from zoco.tasks.base import TUNED, Task


@dataclass(frozen=True)
class GaitTask(Task):
    """A gait preset of `zoco.gaits.GAITS` (named as the task) on the flat scene, at the paper's
    budget (N 1024, K 200) and `v_des`; `tuned`: changes from the paper's Table I (`TROT_BOUND_TUNED`,
    `PRONK_TUNED`), which ``preset: paper`` undoes."""

    name: str
    description: str = ""
    v_des: tuple[float, float, float] = (0.5, 0.0, 0.0)
    tuned: dict[str, Any] = field(default_factory=dict)

    def scene(self, params: dict[str, float]) -> Scene:
        if params:
            raise ConfigError(f"the flat scene takes no scene_params, got {sorted(params)}")
        return flat_scene()

    def default_config(self) -> SolveConfig:
        config = SolveConfig(task=self.name, gait=GaitConfig.of(GAITS[self.name]), v_des=self.v_des)
        return config.updated(self.tuned)

    def contact_plan(self, config: SolveConfig, compiled: CompiledScene) -> ContactPlan:
        """The gait's plan; a gait whose offsets do not match the robot's end-effectors is refused
        with the gait tasks that fit it."""
        robot, gait = compiled.robot, config.gait
        if config.plan_file is None and gait is not None and len(gait.offsets) != len(robot.end_effectors):
            fit = [n for n, g in GAITS.items() if len(g.offsets) == len(robot.end_effectors)]
            raise PlanError(f"task {self.name!r}: its gait has {len(gait.offsets)} phase offsets, one per foot, but "
                            f"robot {robot.name!r} has {len(robot.end_effectors)} end-effectors "
                            f"{list(robot.end_effectors)}; gait tasks for it: {', '.join(fit) or 'none'}")
        return super().contact_plan(config, compiled)


PRONK_TUNED: dict[str, Any] = {
    "horizon": 400, "knots": 25, "model": {**TUNED["model"], "timestep": 0.005},
    "optimizer": {**TUNED["optimizer"], "name": "mcem", "init_std": 0.2, "momentum": 0.6, "noise_exponent": -0.5,
                  "min_elites": 26},
    "mirror": True}
"""The pronk's defaults since the seventh session of 2026-12-24: Euler on a 5 ms step (the same 2 s in
400 steps, each rollout twice the simulation), 25 knots, and momentum CEM (gamma 0.6) from a spread
of 0.2, under noise half as blue as the other gaits' (beta -0.5), with at least 26 elites (26 from
N 126 to 520, 5 % of N above, a fifth below), over left-right mirrored controls (`zoco.symmetry`:
half the knots searched). On the Go2, seeds 3-5, ahead of the default before on each seed at
12.8k-51.2k rollouts, 1.3-3.6 times, behind it at the paper's budget (0.0088-0.0125 against
0.0056-0.0081), and within the paper's 0.02 from 25.6k (docs/optimizers.md).
``examples/configs/pronk_mirrored.yaml`` names the same settings; ``pronk_25_knots.yaml`` (the same
unmirrored), ``pronk_half_blue.yaml`` (that with 30 knots, no floor) and ``pronk_euler_narrow.yaml``
(that at beta -1) are the defaults before, earlier on 2026-12-24."""

TROT_BOUND_TUNED: dict[str, Any] = {**TUNED, "optimizer": {**TUNED["optimizer"], "min_elites": 16}}
"""The trot's and the bound's defaults: `TUNED` with at least 16 elites (since the last session of
2026-12-24; 16 from N 76 to 320, 5 % of N above, a fifth below). From N 301 that is 5 % of N
already: their results at 51.2k and the paper's budget are `TUNED`'s bit for bit. On the Go2, seeds
3-5, 12.8k and 25.6k rollouts: ahead of `TUNED` on the seeds' mean on each gait at both
(docs/optimizers.md)."""

GAIT_TASKS = (
    GaitTask("trot", "flat ground, diagonal pairs alternate, v_des = 0.5 m/s", tuned=TROT_BOUND_TUNED),
    GaitTask("pronk", "flat ground, all feet together, v_des = 0.5 m/s, 5 ms steps", tuned=PRONK_TUNED),
    GaitTask("bound", "flat ground, front pair then rear pair, v_des = 0.5 m/s", tuned=TROT_BOUND_TUNED),
    GaitTask("walk", "flat ground, two feet alternate with double support, v_des = 0.5 m/s (a biped)"),
    GaitTask("hop", "flat ground, two feet together, in place (a biped)", v_des=(0.0, 0.0, 0.0)),
)
