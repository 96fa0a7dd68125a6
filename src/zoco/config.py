"""Typed run configuration, loaded from and saved to YAML.

A run is fully described by one `SolveConfig`. A task's `default_config()` gives its defaults; a
config file may set any subset of fields on top of them; command-line options override both. The
resolved config is saved as ``config.yaml`` in every result directory, naming the ``plan.yaml``
saved beside it, and ``zoco solve TASK --config that/config.yaml`` reproduces the run from any
directory.

The optimizer's settings are the ``optimizer:`` section, validated by the named optimizer's own
settings class (`zoco.optimizers`); a ``cem:`` section, as zoco 0.1 wrote it, is read as the
settings of the ``cem`` optimizer.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Literal, Optional

import yaml
from pydantic import Field, SerializeAsAny, ValidationError, field_validator, model_validator

from zoco.errors import ConfigError
from zoco.files import read_data_file
from zoco.optimizers.base import OptimizerConfig
from zoco.optimizers.registry import DEFAULT as DEFAULT_OPTIMIZER
from zoco.optimizers.registry import get_optimizer
from zoco.plan import MAX_HORIZON
from zoco.robots.mjcf import is_robot_file
from zoco.robots.registry import get_robot
from zoco.rollout.registry import available_backends
from zoco.settings import ModelConfig, Strict, problems

Vec3 = tuple[float, float, float]

DEFAULT_ROBOT = "go2"
"""The robot of a config that names none: the Go2, zoco 0.1's only robot."""

PRESETS: dict[str, dict[str, Any]] = {
    "paper": {"horizon": 200, "knots": 20, "mirror": False, "model": {"timestep": 0.01, "integrator": "implicitfast"},
              "optimizer": {"name": "cem", "init_std": 0.15, "noise_exponent": 0.0, "min_elites": 1}},
}
"""Named config changes (``preset:``, ``--preset``), applied before a config's other changes. ``paper``:
the paper's Table I (the settings classes' defaults) at every setting where a built-in task's defaults
leave it (`zoco.tasks.base.TUNED`, `zoco.tasks.gaits.TROT_BOUND_TUNED` and `PRONK_TUNED`): white noise,
MuJoCo's implicitfast integrator, no floor on the elites, and the pronk's 10 ms step, 200 steps, 20
knots, unmirrored controls and CEM at spread 0.15. Other tasks' defaults hold these values already, so
there it changes nothing."""
LEGACY_PRESET = "paper"
"""The preset of a zoco 0.1 config or batch spec (a ``cem:`` section, ``cem.*`` keys) that names none:
0.1 had the paper's settings only; and of a result's config.yaml saved before presets (`SAVED_FIELDS`)."""
SAVED_FIELDS = ("task", "robot", "horizon", "knots", "seed", "optimizer", "cost", "model")
"""Fields that every saved config.yaml names since zoco 0.2. One that names them all but not ``preset``
was saved before presets existed (2026-12-23), when every task's defaults were the paper's: it reads
with `LEGACY_PRESET`, so that it reruns as it ran (a field it names still wins). Its ``optimizer:``
section names every setting its optimizer had: one added since (e.g. ``min_elites``) reads at the
setting's own default, the behaviour before it, not at a task's (the pronk's 26)."""

ADDED_SINCE_SAVED_FIELDS: dict[str, Any] = {"mirror": False}
"""Top-level fields added since `SAVED_FIELDS`, at the value a saved config.yaml without one ran with
(a task's default may differ: it reruns as it ran)."""


class CostConfig(Strict):
    """Weights of the paper's Table II (see `zoco.cost` for the exact terms)."""

    height: float = 5.0
    orientation: float = 10.0
    joints: float = 5.0
    lin_vel: Vec3 = (5.0, 1.0, 1.0)
    ang_vel: float = 1.0
    position: float = Field(0.0, description="running base position toward p_0 + v_des t dt (not in Table II)")
    rest_on_arrival: bool = Field(False, description="the base's desired velocity is 0 from the plan's arrival "
                                  "(the step the last foot lands on the patch it ends on) and v_des T / arrival "
                                  "before it, the same goal (not in Table II; see zoco.cost)")
    terminal_position: float = 200.0
    terminal_orientation: float = 20.0
    terminal_joints: float = 10.0
    joint_vel: float = 1e-2
    ctrl: float = 1e-2
    contact: float = Field(7.5, description="w_C, per (step, foot) contact mismatch")
    forbidden: float = Field(0.0, description="w_floor, per (step, body) contact with a forbidden patch")
    forbidden_patches: list[str] = Field(default_factory=list)
    running_scale: float = Field(1.0, description="multiplies the running and regularization sums")
    norm: Literal["squared", "l2"] = Field("squared", description="each term's weighted squared l2 distance "
                                           "to its reference, or the l2 distance itself")


class RefineConfig(Strict):
    """A second optimizer phase after the search, over the end of its best trajectory only (not in the paper).

    It starts from the search's best knots and searches the last `free_knots` knots of every
    actuator with its own samples, iterations, spread and, optionally, changes to the cost: the
    same as a run warm-started from the search's result with ``optimizer: {frozen_knots: knots -
    free_knots}`` and these settings, at the same seed (see `zoco.problem.refinement`).
    """

    free_knots: int = Field(0, ge=0, description="knots at the end of every actuator the second phase searches; "
                            "0: no second phase")
    samples: int = Field(256, ge=2)
    iterations: int = Field(100, ge=1)
    init_std: float = Field(0.15, gt=0, description="initial std of the free normalized knots (the search's "
                            "default; 0.05 was measured worse on the gap, docs/gap.md)")
    cost: dict[str, Any] = Field(default_factory=dict, description="changes to `cost` (CostConfig fields) for "
                                 "this phase, e.g. {rest_on_arrival: true}; empty: the search's cost")

    def describe(self) -> str:
        """One line for progress displays and reports, e.g. 'last 6 knots, N=256 K=100, init std 0.15'."""
        if not self.free_knots:
            return "none"
        changes = "".join(f", {name} {value}" for name, value in self.cost.items())
        return (f"last {self.free_knots} knots, N={self.samples} K={self.iterations}, init std {self.init_std:g}"
                f"{changes}")


class GaitConfig(Strict):
    """A periodic gait (see `zoco.gaits.Gait`): one phase offset per end-effector of the robot."""

    period: float = Field(gt=0)
    duty: float = Field(gt=0, le=1)
    offsets: tuple[float, ...] = Field(min_length=1, description="phase offset of each end-effector, in cycles, "
                                       "in the robot's order")
    stance_start: float = Field(0.0, ge=0)
    stance_end: float = Field(0.0, ge=0)

    @classmethod
    def of(cls, gait: Any) -> GaitConfig:
        """The config of a `zoco.gaits.Gait` (e.g. a preset of `zoco.gaits.GAITS`)."""
        return cls(**{name: getattr(gait, name) for name in cls.model_fields})


class SolveConfig(Strict):
    """Everything one solve needs."""

    task: str
    preset: Optional[Literal[tuple(PRESETS)]] = Field(  # type: ignore[valid-type]
        None, description="named changes applied before the config's other fields (zoco.config.PRESETS); "
        "paper: the paper's Table I")
    robot: str = Field(DEFAULT_ROBOT, description="a robot's name (see `zoco robots`) or a robot file (.yaml; "
                       "relative: to the config file's folder)")
    horizon: int = Field(200, ge=2, le=MAX_HORIZON, description="T, number of control steps")
    knots: int = Field(20, ge=2, description="s, spline knots per actuator")
    seed: int = Field(0, ge=0, description="seeds numpy's random generator: one seed, one run")
    threads: Optional[int] = Field(None, ge=1, description="rollout threads; None: all cores")
    backend: str = Field("auto", description="cpu, mjx, warp, or auto: a GPU backend if a GPU is present, else cpu")
    v_des: Vec3 = (0.5, 0.0, 0.0)
    gait: Optional[GaitConfig] = None
    plan_file: Optional[str] = Field(None, description="contact plan file (relative: to the config file's folder); "
                                     "overrides the gait")
    warm_start: Optional[str] = Field(None, description="result directory (or its trajectory.npz) whose best "
                                      "knots are the optimizer's initial mean; None: the stance's servo targets")
    scene_params: dict[str, float] = Field(default_factory=dict)
    mirror: bool = Field(False, description="search left-right mirrored controls only: each actuator's knots are "
                         "its mirror twin's (zoco.symmetry; for plans whose feet move in mirrored pairs, e.g. pronk, "
                         "bound; not in the paper)")
    optimizer: SerializeAsAny[OptimizerConfig] = Field(default_factory=lambda: get_optimizer(DEFAULT_OPTIMIZER)
                                                       .config_class(), description="the optimizer and its settings")
    refine: RefineConfig = Field(default_factory=RefineConfig)
    cost: CostConfig = Field(default_factory=CostConfig)
    model: ModelConfig = Field(default_factory=ModelConfig)

    @model_validator(mode="before")
    @classmethod
    def _cem_section(cls, data: Any) -> Any:
        """A ``cem:`` section (zoco 0.1) holds the settings of the cem optimizer."""
        if not (isinstance(data, dict) and "cem" in data):
            return data
        data = dict(data)
        legacy, current = data.pop("cem"), data.get("optimizer", {"name": "cem"})
        if isinstance(current, OptimizerConfig):
            current = current.model_dump(mode="json")
        if not isinstance(legacy, dict) or not isinstance(current, dict):
            raise ValueError("cem: expected a mapping of the cem optimizer's settings")
        if current.get("name", DEFAULT_OPTIMIZER) != "cem":
            raise ValueError(f"cem: holds settings of the cem optimizer, but optimizer.name is {current['name']!r}")
        data["optimizer"] = {**current, **legacy}
        return data

    @field_validator("optimizer", mode="before")
    @classmethod
    def _optimizer_settings(cls, value: Any) -> Any:
        """Settings mappings are validated by the named optimizer's own settings class."""
        if isinstance(value, dict):
            return get_optimizer(value.get("name", DEFAULT_OPTIMIZER)).config_class.model_validate(value)
        return value

    @field_validator("backend")
    @classmethod
    def _known_backend(cls, value: str) -> str:
        choices = [*available_backends(), "auto"]
        if value not in choices:
            raise ValueError(f"unknown backend {value!r}; choose {', '.join(choices[:-1])} or auto")
        return value

    @model_validator(mode="after")
    def _consistent(self) -> SolveConfig:
        get_robot(self.robot).collision_set(self.model)
        if self.optimizer.frozen_knots >= self.knots:
            raise ValueError(f"optimizer.frozen_knots ({self.optimizer.frozen_knots}) must be below knots "
                             f"({self.knots}): nothing would be left to search")
        if self.refine.free_knots > self.knots:
            raise ValueError(f"refine.free_knots ({self.refine.free_knots}) must be at most knots ({self.knots})")
        self.refine_cost()  # a bad refine.cost fails on loading, not after the search
        return self

    def refine_cost(self) -> CostConfig:
        """The refinement's cost: `cost` with `refine.cost`'s changes."""
        try:
            return CostConfig.model_validate({**self.cost.model_dump(), **self.refine.cost})
        except ValidationError as err:
            raise ValueError(f"refine.cost: {problems(err)}") from None

    @property
    def total_iterations(self) -> int:
        """The search's K plus the refinement's, if there is one."""
        return self.optimizer.iterations + (self.refine.iterations if self.refine.free_knots else 0)

    def save(self, path: str | Path) -> None:
        Path(path).write_text(yaml.safe_dump(self.model_dump(mode="json"), sort_keys=False))

    def updated(self, changes: dict[str, Any]) -> SolveConfig:
        """A copy with `changes` (a nested mapping, as in a config file) applied and validated. A
        preset's changes come first, then a change of the optimizer's name, then the rest. The name
        change keeps the common settings (budget, spread, frozen knots) and drops the previous
        optimizer's own, so a name given with a preset runs that optimizer on the preset's budget
        and spread. A zoco 0.1 ``cem:`` section, or a config saved before presets, comes with
        `LEGACY_PRESET`."""
        data = self.model_dump(mode="json")
        if reads_with_legacy_preset(changes):
            changes = {**changes, "preset": LEGACY_PRESET}
        if is_saved_config(changes):
            changes = {**ADDED_SINCE_SAVED_FIELDS, **changes}  # saved before a field existed: it ran without it
        if changes.get("preset") is not None:
            try:
                data = with_preset(data, changes["preset"])
            except ConfigError as err:
                raise ConfigError(f"config: {err}") from None
        new = changes.get("optimizer")
        if isinstance(new, dict) and "name" in new:
            saved = is_saved_config(changes)  # its optimizer section is whole: settings added since take their defaults
            data["optimizer"] = {"name": new["name"]} if saved else switched_optimizer(data["optimizer"], new["name"])
        return validate(_deep_merge(data, changes), "config")


def is_saved_config(changes: dict[str, Any]) -> bool:
    """Whether config mapping `changes` is a result's config.yaml: it names each of `SAVED_FIELDS`."""
    return all(field in changes for field in SAVED_FIELDS)


def reads_with_legacy_preset(changes: dict[str, Any]) -> bool:
    """Whether config mapping `changes` names no preset and is a zoco 0.1 config (a ``cem:`` section)
    or a result's config.yaml saved before presets existed (`SAVED_FIELDS`, no ``preset`` key)."""
    if changes.get("preset") is not None:
        return False
    return "cem" in changes or ("preset" not in changes and is_saved_config(changes))


def with_preset(data: dict[str, Any], preset: Any) -> dict[str, Any]:
    """Config mapping `data` with the changes of `PRESETS[preset]`: its optimizer (switched as
    `switched_optimizer` does), then its optimizer settings that optimizer has (CMA-ES draws no
    colored noise), then the rest."""
    if preset not in PRESETS:
        raise ConfigError(f"preset: unknown preset {preset!r}; choose {', '.join(PRESETS)}")
    changes = PRESETS[preset]
    settings = changes.get("optimizer", {})
    optimizer = switched_optimizer(data["optimizer"], settings.get("name", data["optimizer"]["name"]))
    own = get_optimizer(optimizer["name"]).config_class.model_fields
    return _deep_merge({**data, "optimizer": optimizer},
                       {**changes, "optimizer": {k: v for k, v in settings.items() if k in own}})


def switched_optimizer(section: dict[str, Any], name: Any) -> dict[str, Any]:
    """An ``optimizer:`` section switched to optimizer `name`: the settings every optimizer has
    (budget, spread, frozen knots) kept, the previous optimizer's own dropped."""
    if section.get("name") == name:
        return section
    return {**{k: v for k, v in section.items() if k in OptimizerConfig.model_fields}, "name": name}


def _deep_merge(base: dict[str, Any], changes: dict[str, Any]) -> dict[str, Any]:
    merged = dict(base)
    for key, value in changes.items():
        if isinstance(value, dict) and isinstance(merged.get(key), dict) and key != "scene_params":
            merged[key] = _deep_merge(merged[key], value)
        else:
            merged[key] = value
    return merged


def validate(data: Any, source: str) -> SolveConfig:
    """`data` as a `SolveConfig`; ConfigError naming `source` and each field at fault (as the user
    wrote it: ``cem.samples`` for a zoco 0.1 ``cem:`` section)."""
    try:
        return SolveConfig.model_validate(data)
    except ValidationError as err:
        legacy = isinstance(data, dict) and "cem" in data
        raise ConfigError(f"{source}: {problems(err, {'optimizer': 'cem'} if legacy else None)}") from None


PATH_FIELDS = ("plan_file", "warm_start", "robot")
"""The config fields that name files (`robot` when it is a robot file); relative ones in a config file
are relative to its folder."""


def read_config_file(path: str | Path) -> dict[str, Any]:
    """The mapping in a YAML config file (not yet validated), its relative `PATH_FIELDS` made
    relative to the file's folder: a result's config.yaml, which names the plan.yaml beside it,
    re-runs from any directory, and so does a config moved together with its plan."""
    data, _ = read_data_file(path, "config file", ConfigError)
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping of config fields at the top level")
    folder = Path(path).parent
    for field in PATH_FIELDS:
        value = data.get(field)
        if isinstance(value, str) and (field != "robot" or is_robot_file(value)):
            data[field] = str(folder / value)  # an absolute path stays as it is
    return data
