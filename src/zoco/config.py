"""Typed run configuration, loaded from and saved to YAML.

A run is fully described by one `SolveConfig`. `zoco.tasks.default_config(task)` gives the
task's defaults; a config file may set any subset of fields on top of them; command-line options
override both. The resolved config is saved as ``config.yaml`` in every result directory, naming
the ``plan.yaml`` saved beside it, and ``zoco solve TASK --config that/config.yaml`` reproduces the
run from any directory.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Literal, Optional

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from zoco.files import read_data_file

Vec3 = tuple[float, float, float]


class ConfigError(ValueError):
    """A malformed or invalid config file or value; the message names the field."""


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", validate_assignment=True)


class CostConfig(_Strict):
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


class CEMConfig(_Strict):
    """Cross-entropy method settings (Table I defaults; see `zoco.cem` for the update rule)."""

    samples: int = Field(1024, ge=2)
    iterations: int = Field(200, ge=1)
    elite_fraction: float = Field(0.05, gt=0, le=1)
    beta_mean: float = Field(0.99, ge=0, le=1)
    beta_cov: float = Field(0.3, ge=0, le=1)
    init_std: float = Field(0.15, gt=0, description="initial std of the normalized knots")
    min_std: float = Field(0.01, ge=0, description="floor on the std of the normalized knots")
    include_mean: bool = Field(True, description="evaluate the current mean as one of the N samples")
    frozen_knots: int = Field(0, ge=0, description="the first this many knots of every actuator keep CEM's "
                              "initial mean (std 0): with warm_start, only the end of a result is searched (the "
                              "spline is global: the controls between frozen knots change too, less the further "
                              "back)")


class RefineConfig(_Strict):
    """A second CEM phase after the search, over the end of its best trajectory only (not in the paper).

    It starts from the search's best knots and searches the last `free_knots` knots of every
    actuator with its own samples, iterations, spread and, optionally, changes to the cost: the
    same as a run warm-started from the search's result with ``cem: {frozen_knots: knots -
    free_knots}`` and these settings, at the same seed (see `zoco.solver.refinement`).
    """

    free_knots: int = Field(0, ge=0, description="knots at the end of every actuator the second phase searches; "
                            "0: no second phase")
    samples: int = Field(256, ge=2)
    iterations: int = Field(100, ge=1)
    init_std: float = Field(0.15, gt=0, description="initial std of the free normalized knots (the search's "
                            "default; 0.05 was measured worse on the gap, README)")
    cost: dict[str, Any] = Field(default_factory=dict, description="changes to `cost` (CostConfig fields) for "
                                 "this phase, e.g. {rest_on_arrival: true}; empty: the search's cost")

    def describe(self) -> str:
        """One line for progress displays and reports, e.g. 'last 6 knots, N=256 K=100, init std 0.15'."""
        if not self.free_knots:
            return "none"
        changes = "".join(f", {name} {value}" for name, value in self.cost.items())
        return (f"last {self.free_knots} knots, N={self.samples} K={self.iterations}, init std {self.init_std:g}"
                f"{changes}")


class ModelConfig(_Strict):
    """Robot model and simulator choices (measured; see README)."""

    collision: Literal["feet_base", "feet_base_calves", "full"] = "feet_base"
    foot_condim: Literal[1, 3, 4, 6] = 3
    foot_friction: float = Field(0.8, gt=0)
    timestep: float = Field(0.01, gt=0)
    integrator: Literal["euler", "implicitfast", "rk4"] = "implicitfast"
    cone: Literal["pyramidal", "elliptic"] = "pyramidal"
    solver_iterations: int = Field(20, ge=1)
    ls_iterations: int = Field(10, ge=1)


class GaitConfig(_Strict):
    """A periodic gait (see `zoco.plan.Gait`)."""

    period: float = Field(gt=0)
    duty: float = Field(gt=0, le=1)
    offsets: tuple[float, float, float, float]
    stance_start: float = Field(0.0, ge=0)
    stance_end: float = Field(0.0, ge=0)

    @classmethod
    def of(cls, gait: Any) -> "GaitConfig":
        """The config of a `zoco.plan.Gait` (e.g. a preset of `zoco.plan.GAITS`)."""
        return cls(**{name: getattr(gait, name) for name in cls.model_fields})


class SolveConfig(_Strict):
    """Everything one solve needs."""

    task: str
    horizon: int = Field(200, ge=2, description="T, number of control steps")
    knots: int = Field(20, ge=2, description="s, spline knots per actuator")
    seed: int = 0
    threads: Optional[int] = Field(None, ge=1, description="rollout threads; None: all cores")
    backend: str = Field("auto", description="cpu, mjx, warp, or auto: a GPU backend if a GPU is present, else cpu")
    v_des: Vec3 = (0.5, 0.0, 0.0)
    gait: Optional[GaitConfig] = None
    plan_file: Optional[str] = Field(None, description="contact plan file (relative: to the config file's folder); "
                                     "overrides the gait")
    warm_start: Optional[str] = Field(None, description="result directory (or its trajectory.npz) whose best "
                                      "knots are CEM's initial mean; None: the stance's servo targets")
    scene_params: dict[str, float] = Field(default_factory=dict)
    cem: CEMConfig = Field(default_factory=CEMConfig)
    refine: RefineConfig = Field(default_factory=RefineConfig)
    cost: CostConfig = Field(default_factory=CostConfig)
    model: ModelConfig = Field(default_factory=ModelConfig)

    @field_validator("backend")
    @classmethod
    def _known_backend(cls, value: str) -> str:
        if value not in ("cpu", "mjx", "warp", "auto"):
            raise ValueError(f"unknown backend {value!r}; choose cpu, mjx, warp or auto")
        return value

    @model_validator(mode="after")
    def _some_knots_free(self) -> "SolveConfig":
        if self.cem.frozen_knots >= self.knots:
            raise ValueError(f"cem.frozen_knots ({self.cem.frozen_knots}) must be below knots ({self.knots}): "
                             "nothing would be left to search")
        if self.refine.free_knots > self.knots:
            raise ValueError(f"refine.free_knots ({self.refine.free_knots}) must be at most knots ({self.knots})")
        self.refine_cost()  # a bad refine.cost fails on loading, not after the search
        return self

    def refine_cost(self) -> CostConfig:
        """The refinement's cost: `cost` with `refine.cost`'s changes."""
        try:
            return CostConfig.model_validate({**self.cost.model_dump(), **self.refine.cost})
        except ValidationError as err:
            raise ValueError(f"refine.cost: {_problems(err)}") from None

    @property
    def total_iterations(self) -> int:
        """The search's K plus the refinement's, if there is one."""
        return self.cem.iterations + (self.refine.iterations if self.refine.free_knots else 0)

    def save(self, path: str | Path) -> None:
        Path(path).write_text(yaml.safe_dump(self.model_dump(mode="json"), sort_keys=False))

    def updated(self, changes: dict[str, Any]) -> "SolveConfig":
        """A copy with `changes` (a nested mapping, as in a config file) applied and validated."""
        return _validate(_deep_merge(self.model_dump(mode="json"), changes), "config")


def _deep_merge(base: dict[str, Any], changes: dict[str, Any]) -> dict[str, Any]:
    merged = dict(base)
    for key, value in changes.items():
        if isinstance(value, dict) and isinstance(merged.get(key), dict) and key != "scene_params":
            merged[key] = _deep_merge(merged[key], value)
        else:
            merged[key] = value
    return merged


def _validate(data: Any, source: str) -> SolveConfig:
    try:
        return SolveConfig.model_validate(data)
    except ValidationError as err:
        raise ConfigError(f"{source}: {_problems(err)}") from None


def _problems(err: ValidationError) -> str:
    """Each error as 'field.path: message'; a whole-config check's message names its fields itself."""
    return "; ".join(str(e["ctx"]["error"]) if not e["loc"] and e["type"] == "value_error"
                     else f"{'.'.join(map(str, e['loc'])) or '(top level)'}: {e['msg']}" for e in err.errors())


PATH_FIELDS = ("plan_file", "warm_start")
"""The config fields that name files; relative ones in a config file are relative to its folder."""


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
        if isinstance(data.get(field), str):
            data[field] = str(folder / data[field])  # an absolute path stays as it is
    return data
