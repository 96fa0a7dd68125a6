"""The task interface: a named problem with its scene, contact plan, default settings and metrics.

A task is a `Task` subclass instance made known with `zoco.register_task` (built-in: the gaits
``trot``, ``pronk``, ``bound`` on flat ground and the ``gap`` crossing). It may live outside the
package: see docs/extending.md for a worked example.
"""

from __future__ import annotations

import abc
from pathlib import Path
from typing import Any, Optional

import numpy as np

from zoco.config import SolveConfig
from zoco.errors import ConfigError, PlanError
from zoco.gaits import Gait
from zoco.plan import ContactPlan
from zoco.scenes.base import Scene
from zoco.scenes.compile import CompiledScene

TUNED: dict[str, dict[str, Any]] = {"optimizer": {"noise_exponent": -1.0}, "model": {"integrator": "euler"}}
"""Where the quadruped gaits' and the gap's defaults leave the paper's Table I: blue noise over the knots
and MuJoCo's Euler integrator. On the Go2, seeds 3-5, ahead of Table I at 12.8k-204.8k rollouts on every
gait but the trot at 51.2k, a tie (docs/optimizers.md); on the gap, seeds 0-2, at half and at the
whole of its budget (docs/gap.md). The pronk goes further (`zoco.tasks.gaits.PRONK_TUNED`).
``preset: paper`` (`zoco.config.PRESETS`) undoes them."""


class Task(abc.ABC):
    """A named problem.

    Attributes:
        name: the name on the command line (``zoco solve NAME``) and in configs (``task: NAME``).
        description: one line for ``zoco tasks``.
        contact_implicit: config changes giving the task's contact-implicit baseline
            (``--contact-implicit``); None: it has none.
    """

    name: str
    description: str = ""
    contact_implicit: Optional[dict[str, Any]] = None

    @abc.abstractmethod
    def scene(self, params: dict[str, float]) -> Scene:
        """The scene, from the config's `scene_params` (ConfigError for ones it does not take)."""

    @abc.abstractmethod
    def default_config(self) -> SolveConfig:
        """The task's fully resolved default config (``task`` set to `name`)."""

    def contact_plan(self, config: SolveConfig, compiled: CompiledScene) -> ContactPlan:
        """The config's contact plan before validation: its plan file, else its gait on the start
        patch. Tasks with a plan of their own override this."""
        robot = compiled.robot
        if config.plan_file is not None:
            return ContactPlan.load(Path(config.plan_file), robot.end_effectors)
        if config.gait is not None:
            g = config.gait
            return Gait(g.period, g.duty, g.offsets, g.stance_start, g.stance_end).plan(
                config.horizon, config.model.timestep, robot.end_effectors, compiled.scene.start_patch)
        raise ConfigError(f"task {config.task!r}: the config has neither a gait nor a plan_file")

    def metrics(self, trajectory: dict[str, np.ndarray], compiled: CompiledScene) -> dict[str, Any]:
        """The task's outcome numbers for metrics.json, from a trajectory (`SolveResult.trajectory`)."""
        return {}

    def plan_for(self, config: SolveConfig, compiled: CompiledScene) -> ContactPlan:
        """`contact_plan`, checked against the scene, the horizon and the timestep and indexed in
        the scene's patch order."""
        plan = self.contact_plan(config, compiled)
        plan.validate_against(compiled.patch_names, config.horizon)
        dt = config.model.timestep
        if abs(plan.dt - dt) > 1e-12:
            raise PlanError(f"plan step dt = {plan.dt} s differs from the simulation timestep {dt} s")
        return plan.reindexed(compiled.patch_names)

    def contact_implicit_config(self, config: SolveConfig) -> SolveConfig:
        """`config` turned into the task's contact-implicit baseline (paper Section IV-C)."""
        if self.contact_implicit is None:
            raise ConfigError(f"task {config.task!r} has no contact-implicit variant")
        return config.updated(self.contact_implicit)
