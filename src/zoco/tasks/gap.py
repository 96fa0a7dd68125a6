"""The gap task (paper Section IV-C): cross the pit of `zoco.scenes.gap` on its two inclined side walls.

The shipped contact plan (``zoco/data/gap_plan.yaml``, `crossing_plan` of the default geometry)
bounds across: the front pair, then the rear pair, onto both walls at once, then onto `goal`.
"""

from __future__ import annotations

import math
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from zoco.config import SolveConfig
from zoco.errors import ConfigError
from zoco.gaits import Gait
from zoco.plan import ContactPlan, segments
from zoco.robots.base import RobotLayout
from zoco.scenes.base import Scene
from zoco.scenes.compile import CompiledScene
from zoco.scenes.gap import DEFAULTS, PATCHES, gap_scene, scene_params
from zoco.tasks.base import TUNED, Task

CONTACT_IMPLICIT: dict[str, Any] = {"cost": {"contact": 0.0, "forbidden": 7.5, "forbidden_patches": ["floor"]}}
"""Config changes of the paper's contact-implicit baseline: w_C = 0, w_floor = 7.5."""


CROSSING_GAIT = Gait(period=0.45, duty=0.6, offsets=(0.0, 0.0, 0.5, 0.5), stance_start=0.15, stance_end=0.15)
"""The crossing plan's timing: a bound (front pair, then rear pair) faster than the gait preset's
(0.45 s period, 0.15 s of initial stance), ending with 0.15 s of all feet in stance, so that the rear
pair lands on `goal` at 1.73 s and stands there for the last 0.27 s. The preset bound (0.5 s period)
lands it only in the last 0.05 s, too short for the contact term to pay for getting there
(docs/gap.md)."""

PLAN_GEOMETRY = ("gap_length", "start_offset")
"""The scene parameters `crossing_plan` depends on; the shipped plan is made for their defaults."""


def plan_path() -> str:
    """The shipped contact plan of the crossing (package data)."""
    return str(resources.files("zoco") / "data" / "gap_plan.yaml")


END_WINDOW_S = 0.1
"""The final stretch `goal_contact_end` reads: a resting foot's contact can miss single steps."""


class GapTask(Task):
    """Cross the 0.75 m gap on the two 45-degree walls with the shipped plan (module docstring)."""

    name = "gap"
    description = ("cross a 0.75 m gap on two 45-degree side walls, shipped plan, v_des = 0.65 m/s, K = 1000, "
                   "then K = 100 over the last 6 knots")
    contact_implicit = CONTACT_IMPLICIT

    def scene(self, params: dict[str, float]) -> Scene:
        return gap_scene(**params)

    def default_config(self) -> SolveConfig:
        """The shipped plan, K = 1000, and the paper's cost with three measured changes (docs/gap.md):
        Table II's terms as l2 norms (`cost.norm`), a running base-position term toward
        p_0 + v_des t (`cost.position` = 20; Table II has none), and v_des = [0.65, 0, 0] instead
        of the paper's 0.5: all feet on `goal` need the base ~1.2 m forward at the end, and 0.65 m/s
        for 2 s puts its target 1.3 m ahead (0.6 and 0.7 were measured worse). Then, not in the
        paper, a second phase over the last 6 knots (`refine`) whose reference comes to rest once
        the rear pair has landed on `goal` (`rest_on_arrival`): it took the goal reached from 4 to
        10 of 10 seeds. And the gait tasks' `TUNED`, blue noise under Euler (``preset: paper``:
        Table I's white noise and implicitfast, the gap's default before 2026-12-23)."""
        config = SolveConfig(task="gap", plan_file=plan_path(), scene_params=dict(DEFAULTS), v_des=(0.65, 0.0, 0.0))
        return config.updated({"optimizer": {"iterations": 1000}, "cost": {"norm": "l2", "position": 20.0},
                               "refine": {"free_knots": 6, "cost": {"rest_on_arrival": True}}}).updated(TUNED)

    def contact_plan(self, config: SolveConfig, compiled: CompiledScene) -> ContactPlan:
        """The config's plan file, or with ``plan_file: null`` the crossing plan (`crossing_plan`)
        of its scene and horizon. ConfigError when the file is the shipped plan but the config's
        geometry or horizon is not the one it was made for (it would ask for footholds that are
        not there)."""
        if config.plan_file is None:
            try:
                return crossing_plan(compiled.robot, config.scene_params, horizon=config.horizon,
                                     dt=config.model.timestep)
            except ValueError as err:
                raise ConfigError(f"plan_file null: no crossing plan for this gap ({err}); a longer horizon "
                                  "reaches further, or name a plan of your own (plan_file, or --plan)") from None
        plan = ContactPlan.load(Path(config.plan_file), compiled.robot.end_effectors)
        if Path(config.plan_file).resolve() == Path(plan_path()).resolve():
            p = scene_params(config.scene_params)
            changed = [f"{key} {p[key]:g}" for key in PLAN_GEOMETRY if not math.isclose(p[key], DEFAULTS[key])]
            if config.horizon != plan.horizon:
                changed.append(f"horizon {config.horizon}")
            if changed:
                made_for = ", ".join(f"{key} {DEFAULTS[key]:g}" for key in PLAN_GEOMETRY)
                raise ConfigError(f"plan_file: the shipped gap plan is made for {made_for}, horizon {plan.horizon}; "
                                  f"this config has {', '.join(changed)}. Set `plan_file: null` for the crossing plan "
                                  "of this geometry (zoco.tasks.gap.crossing_plan), or name a plan made for it "
                                  "(plan_file, or --plan)")
        return plan

    def metrics(self, trajectory: dict[str, np.ndarray], compiled: CompiledScene) -> dict[str, Any]:
        """`goal_reached` (base over the goal platform at the end and every foot on `goal` at the
        last step), `goal_contact_end` (per foot, in the robot's order, the fraction of the last
        `END_WINDOW_S` seconds' steps on `goal`), `floor_contacts` (number of (step, robot body)
        contacts with `floor`)."""
        scene = compiled.scene
        goal = scene.patch("goal")
        base = trajectory["qpos"][-1, :3]
        over_goal = (abs(base[0] - goal.pos[0]) <= goal.size[0] and abs(base[1] - goal.pos[1]) <= goal.size[1]
                     and base[2] > goal.top_height())
        on_goal = trajectory["realized_patch"] == scene.patch_names.index("goal")  # (T, n_feet)
        window = max(1, round(END_WINDOW_S / compiled.model.opt.timestep))
        feet_on_goal = bool(on_goal[-1].all())
        floor = scene.robot_contact_patches.index("floor")
        return {
            "goal_reached": bool(over_goal and feet_on_goal),
            "base_over_goal": bool(over_goal),
            "feet_on_goal_at_end": feet_on_goal,
            "goal_contact_end": [float(f) for f in on_goal[-window:].mean(axis=0)],
            "floor_contacts": int(trajectory["robot_contacts"][:, floor].sum()),
        }


def crossing_plan(robot: RobotLayout, params: dict[str, float] | None = None, gait: Gait = CROSSING_GAIT,
                  speed: float = 0.7, ramp: float = 0.5, reach: float = 0.18, margin: float = 0.03,
                  horizon: int = 200, dt: float = 0.01) -> ContactPlan:
    """A contact plan of the crossing for `robot`: `gait`'s timing, and for every stance the most
    advanced patch each foot can reach while the base moves as the Go2 can. A foot's hip is where
    its leg starts on the base (`RobotLayout.leg_roots`); feet on the left (y > 0) use `wall_left`.

    The base is assumed to start at rest at x = -start_offset and to accelerate uniformly to
    `speed` (m/s) in `ramp` (s). A stance of a foot over [a, b) can use any foothold x within
    `reach` of its hip both at touchdown (x <= hip(a) + reach) and at lift-off (x >= hip(b) - reach);
    the plan picks the most advanced patch (goal, else the foot's side wall, else start) with a
    foothold at least `margin` inside its x range. The first stance is on `start`. The default
    (`CROSSING_GAIT`, a bound) puts both feet of a pair on the two walls at once and lands the rear
    pair on `goal` for the last 0.27 s (a trot lands one rear foot too early to reach it);
    ValueError when a foot's last stance cannot reach `goal`.
    """
    p = scene_params(params or {})
    t = np.arange(horizon + 1) * dt
    velocity = speed * np.minimum(t / ramp, 1.0)
    base_x = -p["start_offset"] + np.concatenate([[0.0], np.cumsum(0.5 * (velocity[1:] + velocity[:-1]) * dt)])
    gap = p["gap_length"]
    stance = gait.plan(horizon, dt, robot.end_effectors).patch >= 0
    names = tuple(name for name in PATCHES if name != "floor")
    patch = np.full((horizon, len(robot.end_effectors)), -1)
    for i, foot in enumerate(robot.end_effectors):
        hip, side = robot.leg_roots[i, :2]
        wall = "wall_left" if side > 0 else "wall_right"
        ranges = {"goal": (gap + margin, np.inf), wall: (margin, gap - margin), "start": (-np.inf, -margin)}
        for in_stance, a, b in segments(stance[:, i]):
            if not in_stance:
                continue
            lo, hi = base_x[b] + hip - reach, base_x[a] + hip + reach
            choice = "start" if a == 0 else next(
                (n for n, (x0, x1) in ranges.items() if min(hi, x1) >= max(lo, x0)), None)
            if choice is None:
                raise ValueError(f"{foot}'s stance at steps [{a}, {b}): no foothold within {reach} m of the hip "
                                 "at touchdown and at lift-off lies on a patch")
            patch[a:b, i] = names.index(choice)
        if patch[-1, i] != names.index("goal"):
            raise ValueError(f"{foot}'s last stance cannot reach goal: base at {base_x[-1]:.2f} m at the end")
    return ContactPlan(patch, names, dt, end_effectors=robot.end_effectors)
