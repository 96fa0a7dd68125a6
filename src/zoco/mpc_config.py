"""The settings of a closed-loop run (`zoco.mpc`): the planner's config and the loop's, as one
YAML file (``mpc.yaml`` beside every result of ``zoco mpc``; ``zoco mpc -c`` reads it back)."""

from __future__ import annotations

from typing import Any, Optional

import yaml
from pydantic import Field, ValidationError, model_validator

from zoco.config import SolveConfig
from zoco.errors import ConfigError
from zoco.files import read_data_file
from zoco.plan import MAX_HORIZON
from zoco.plant import PerturbConfig
from zoco.settings import Strict, problems
from zoco.tasks.registry import get_task

GAIT_DURATION = 6.0
"""Seconds a gait task runs when the config names no duration."""
PLANNER = {"optimizer": {"samples": 256, "iterations": 4}, "refine": {"free_knots": 0}, "mirror": False}
"""What a planner changes in a task's (or a tracked result's) config before the user's changes: a small
budget per plan, and unmirrored plans (`zoco.symmetry`), which a perturbed plant's lateral drift needs."""
PLANNER_PRESET = {"preset": "paper"}
"""A task's planner (not a tracked result's) on Table I: the loop was measured so (docs/mpc.md); the gait
tasks' blue noise under Euler was measured open loop only."""


class MpcConfig(Strict):
    """A closed-loop run: the planner's config (`solve`: task, robot, optimizer and its N and K per
    plan, cost, seed) and the loop's settings."""

    solve: SolveConfig
    horizon: int = Field(50, ge=2, le=MAX_HORIZON, description="H, the steps each plan looks ahead")
    knots: int = Field(6, ge=2, description="spline knots per actuator in a plan")
    replan: int = Field(5, ge=1, description="steps between observations (at least; more in real time if "
                        "planning takes longer)")
    duration: Optional[float] = Field(None, gt=0, le=MAX_HORIZON * 0.01, description="seconds executed; None: "
                                      f"{GAIT_DURATION:g} s for a gait task, the plan's length for a task with its own")
    real_time: bool = Field(False, description="the plant runs on while the planner plans")
    perturb: PerturbConfig = Field(default_factory=PerturbConfig, description="the plant (zoco.plant)")
    plant_seed: int = Field(0, ge=0, description="seeds the draw of the perturbation's ranges and the "
                            "observation noise")
    track: Optional[str] = Field(None, description="result directory whose trajectory the planner tracks")

    @model_validator(mode="after")
    def _fits(self) -> MpcConfig:
        if self.knots > self.horizon:
            raise ValueError(f"knots ({self.knots}) must be at most horizon ({self.horizon})")
        if self.replan > self.horizon:
            raise ValueError(f"replan ({self.replan}) must be at most horizon ({self.horizon}): a plan must cover "
                             "the steps until the next one")
        return self

    def to_yaml(self) -> str:
        return yaml.safe_dump(self.model_dump(mode="json"), sort_keys=False)


def mpc_settings(task: str | None, changes: dict[str, Any], solve: dict[str, Any],
                 base: SolveConfig | None = None) -> MpcConfig:
    """The settings of a run: `changes` (an mpc file's mapping, then the options) on the loop's
    defaults; its ``solve:`` section, then `solve` (config changes from the options), on the
    planner's config: `base` (a tracked result's) or `task`'s default under `PLANNER_PRESET`, both with
    `PLANNER`'s budget."""
    changes = dict(changes)
    section = changes.pop("solve", None) or {}
    if not isinstance(section, dict):
        raise ConfigError("solve: expected a mapping of config fields")
    named = section.get("task")
    if task is not None and named not in (None, task):
        raise ConfigError(f"the mpc file is for task {named!r}, not {task!r}")
    if base is None and task is None and named is None:
        raise ConfigError("name a task (zoco mpc TASK), or --track a result")
    try:
        config = (base or get_task(task or named).default_config().updated(PLANNER_PRESET)).updated(PLANNER)
        config = config.updated(section).updated(solve)
        return MpcConfig.model_validate({**changes, "solve": config})
    except ValidationError as err:
        raise ConfigError(problems(err)) from None


def read_mpc_file(path: str) -> dict[str, Any]:
    """The mapping of an mpc file (not yet validated)."""
    data, _ = read_data_file(path, "mpc file", ConfigError)
    if not isinstance(data, (dict, type(None))):
        raise ConfigError(f"{path}: expected a mapping of mpc settings at the top level")
    return data or {}
