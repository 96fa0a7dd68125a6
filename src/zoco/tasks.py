"""The task registry: a task names a scene, a contact plan and its default solver settings."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Optional

from zoco import gap, scene as scenes
from zoco.config import ConfigError, GaitConfig, SolveConfig
from zoco.plan import GAITS, ContactPlan, Gait, PlanError


@dataclass(frozen=True)
class Task:
    """A named problem.

    Attributes:
        name: task name used on the command line.
        description: one line for `zoco tasks`.
        build_scene: scene from the config's `scene_params`.
        default_config: the task's fully resolved default config.
        contact_implicit: config changes giving the task's contact-implicit baseline (None: it has none).
        metrics: task outcome numbers added to metrics.json, from a `SolveResult`.
        plan: the task's contact plan for a config (None: the config's plan file, else its gait).
    """

    name: str
    description: str
    build_scene: Callable[[dict[str, float]], scenes.Scene]
    default_config: Callable[[], SolveConfig]
    contact_implicit: Optional[dict[str, Any]] = None
    metrics: Optional[Callable[[Any], dict[str, Any]]] = None
    plan: Optional[Callable[[SolveConfig], ContactPlan]] = None


def _flat_scene(params: dict[str, float]) -> scenes.Scene:
    if params:
        raise ConfigError(f"the flat scene takes no scene_params, got {sorted(params)}")
    return scenes.flat_scene()


def _gait_task(name: str, description: str) -> Task:
    def default() -> SolveConfig:
        return SolveConfig(task=name, gait=GaitConfig.of(GAITS[name]))

    return Task(name, description, _flat_scene, default)


TASKS: dict[str, Task] = {
    "trot": _gait_task("trot", "flat ground, diagonal pairs alternate, v_des = 0.5 m/s"),
    "pronk": _gait_task("pronk", "flat ground, all feet together, v_des = 0.5 m/s"),
    "bound": _gait_task("bound", "flat ground, front pair then rear pair, v_des = 0.5 m/s"),
    "gap": Task("gap", "cross a 0.75 m gap on two 45-degree side walls, shipped plan, v_des = 0.65 m/s, K = 1000, "
                "then K = 100 over the last 6 knots",
                lambda params: gap.gap_scene(**params), gap.default_config, gap.CONTACT_IMPLICIT, gap.metrics,
                gap.contact_plan),
}


def get_task(name: str) -> Task:
    if name not in TASKS:
        raise ConfigError(f"unknown task {name!r}; available tasks: {', '.join(sorted(TASKS))}")
    return TASKS[name]


def contact_implicit(config: SolveConfig) -> SolveConfig:
    """`config` turned into its task's contact-implicit baseline (paper Section IV-C)."""
    changes = get_task(config.task).contact_implicit
    if changes is None:
        raise ConfigError(f"task {config.task!r} has no contact-implicit variant")
    return config.updated(changes)


def contact_plan(config: SolveConfig, scene: scenes.Scene) -> ContactPlan:
    """The config's contact plan (the task's own, else its plan file, else its gait on the start
    patch), validated against the scene and indexed in the scene's patch order."""
    dt = config.model.timestep
    task = get_task(config.task)
    if task.plan is not None:
        plan = task.plan(config)
    elif config.plan_file is not None:
        plan = ContactPlan.load(Path(config.plan_file))
    elif config.gait is not None:
        g = config.gait
        plan = Gait(g.period, g.duty, g.offsets, g.stance_start, g.stance_end).plan(
            config.horizon, dt, scene.start_patch)
    else:
        raise ConfigError(f"task {config.task!r}: the config has neither a gait nor a plan_file")
    plan.validate_against(scene.patch_names, config.horizon)
    if abs(plan.dt - dt) > 1e-12:
        raise PlanError(f"plan step dt = {plan.dt} s differs from the simulation timestep {dt} s")
    return plan.reindexed(scene.patch_names)
