"""A problem: everything fixed during a solve, built once from a config.

The task gives the scene and the contact plan, the robot is compiled into the scene, settled on the
start patch (`zoco.stance`), and the cost's references and the knot-to-control map are derived
from the settled stance.
"""

from __future__ import annotations

import zipfile
from dataclasses import dataclass, replace
from pathlib import Path

import mujoco
import numpy as np

from zoco import cost, manifest
from zoco import stance as stances
from zoco.config import CostConfig, RefineConfig, SolveConfig
from zoco.errors import ConfigError
from zoco.plan import ContactPlan
from zoco.robots.registry import get_robot
from zoco.scenes.compile import CompiledScene, build
from zoco.spline import KnotControls
from zoco.symmetry import Mirror, mirror_of
from zoco.tasks.base import Task
from zoco.tasks.registry import get_task


@dataclass
class Problem:
    """Everything fixed during a solve."""

    config: SolveConfig
    task: Task
    compiled: CompiledScene
    stance: stances.Stance
    plan: ContactPlan
    reference: cost.Reference
    controls: KnotControls
    initial_mean: np.ndarray | None = None
    """The optimizer's initial mean `(s, nu)` of normalized knots; None: the stance's servo targets."""
    mirror: Mirror | None = None
    """The actuators' mirror twins with ``mirror: true`` (every sample is mirrored); None: no symmetry."""

    @property
    def model(self) -> mujoco.MjModel:
        return self.compiled.model

    def start_knots(self) -> np.ndarray:
        """The optimizer's initial mean `(s, nu)`: `initial_mean`, else the stance's servo targets
        at every knot; mirrored with `mirror`."""
        if self.initial_mean is not None:
            mean = self.initial_mean.copy()
        else:
            mean = np.broadcast_to(self.controls.normalize(self.stance.ctrl), (self.config.knots, self.model.nu)).copy()
        return mean if self.mirror is None else self.mirror.project(mean)


def build_problem(config: SolveConfig, visual: bool = False) -> Problem:
    """Scene, settled stance, contact plan, references and control map for `config`.

    `visual` adds drawing-only link shapes to the model (for rendering); it changes no physics.
    """
    task = get_task(config.task)
    scene = task.scene(config.scene_params)
    compiled = build(scene, get_robot(config.robot), config.model, visual)
    unknown = sorted(set(config.cost.forbidden_patches) - set(scene.patch_names))
    if unknown:
        raise ValueError(f"forbidden_patches {unknown} are not patches of scene {scene.name!r}: "
                         f"{list(scene.patch_names)}")
    missing = sorted(set(config.cost.forbidden_patches) - set(scene.robot_contact_patches))
    if missing:
        raise ValueError(f"forbidden_patches {missing} need whole-robot contact sensors, which scene "
                         f"{scene.name!r} only has for {list(scene.robot_contact_patches)}")
    plan = task.plan_for(config, compiled)
    stance = stances.settle(compiled)
    reference = tracking_reference(config.cost, config, stance, plan)
    if config.refine.free_knots and config.refine.cost:
        tracking_reference(config.refine_cost(), config, stance, plan)  # a refinement that cannot run fails now
    controls = KnotControls(compiled.robot.ctrl_range, config.knots, config.horizon)
    initial_mean = None
    if config.warm_start is not None:
        initial_mean = warm_start_knots(config.warm_start, (config.knots, compiled.model.nu))
    mirror = mirror_of(compiled.model, compiled.robot, plan) if config.mirror else None
    return Problem(config, task, compiled, stance, plan, reference, controls, initial_mean, mirror)


def tracking_reference(weights: CostConfig, config: SolveConfig, stance: stances.Stance,
                       plan: ContactPlan) -> cost.Reference:
    """The references the cost `weights` track for `config` from `stance` under `plan` (with
    `rest_on_arrival`, the base's desired motion depends on the plan)."""
    rest_from = None
    if weights.rest_on_arrival:
        rest_from = plan.arrival()
        if rest_from == 0:
            raise ConfigError("cost.rest_on_arrival: every foot of the plan is on the patch it ends on from "
                              "step 0 (a plan on one patch), so there is no arrival to rest after")
    velocity, path = cost.desired_motion(stance.base_pos, np.asarray(config.v_des, dtype=float), config.horizon,
                                         config.horizon * config.model.timestep, rest_from)
    return cost.Reference(height=stance.height, joints=stance.joints, ctrl=stance.ctrl, velocity=velocity, path=path)


def warm_start_knots(source: str | Path, shape: tuple[int, int]) -> np.ndarray:
    """The normalized knots `(s, nu)` of the best trajectory in a result directory (or its
    trajectory.npz), checked against `shape`; ConfigError naming `warm_start` otherwise."""
    path = Path(source)
    if path.is_dir():
        try:
            manifest.verify(path)
        except ValueError as err:
            raise ConfigError(f"warm_start: cannot read the knots of a zoco result from {path}: {err}") from None
        path = path / "trajectory.npz"
    try:
        with np.load(path, allow_pickle=False) as saved:
            knots = saved["knots_normalized"]
    except (OSError, KeyError, ValueError, zipfile.BadZipFile) as err:
        raise ConfigError(f"warm_start: cannot read the knots of a zoco result from {path} "
                          f"({str(err)[:200]})") from None
    if knots.shape != shape:
        raise ConfigError(f"warm_start: {path} holds knots of shape {knots.shape} (knots x actuators); "
                          f"this config needs {shape}")
    return knots


def refinement(problem: Problem, knots: np.ndarray) -> Problem:
    """`problem`'s second phase, started from `knots (s, nu)` (normalized): the same problem with
    `refine`'s samples, iterations, initial std and cost changes, and every knot but the last
    `refine.free_knots` frozen. At the same seed it runs exactly as a solve warm-started from a
    result holding `knots` under that config (``refine.free_knots: 0``) would."""
    config = problem.config
    r = config.refine
    staged = config.updated({"optimizer": {"samples": r.samples, "iterations": r.iterations, "init_std": r.init_std,
                                           "frozen_knots": config.knots - r.free_knots},
                             "cost": config.refine_cost().model_dump(mode="json")}
                            ).model_copy(update={"refine": RefineConfig()})
    reference = tracking_reference(staged.cost, staged, problem.stance, problem.plan) if r.cost else problem.reference
    return replace(problem, config=staged, reference=reference, initial_mean=knots.copy())
