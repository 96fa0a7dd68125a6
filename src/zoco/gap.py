"""The gap task (paper Section IV-C): cross a pit between two platforms using two inclined side walls.

Geometry (world frame, metres; x forward, the pit floor at z = 0)::

        start                gap (l_gap)               goal
    ==============|                              |==============   <- platform tops
                   \\ wall_left (y > 0), wall_right (y < 0):  /
                    inclined faces beside the gap, x in [0, l_gap]
    ______________________________________________________________ floor (never valid)

The start platform ends at x = 0, the goal platform begins at x = l_gap. Each wall is a slab whose
upper face is inclined by `wall_angle` from horizontal and faces the centre line, so a foot
pressing on it gets a force pointing up and inward; the two walls together can carry the robot.
The faces cross the start platform's top height at |y| = `wall_distance` and span from
`wall_depth` below to `wall_height` above that height. With the defaults the lower edges lie at
|y| = 0.14 m, just inside the feet's standing track (foot centres at |y| = 0.15 m): a foot stepping
straight ahead lands on the face 1 cm above its lower edge, 3 cm below the platforms' tops, and
stepping out puts it higher up the face. Walls 0.24 m out (the first version's default, lower
edges at 0.20 m) need ~22 degrees of abduction in that pose, and the solver did not find them: a
foot touched such a wall only when its hip target moved 0.5-0.6 rad out, three to four standard
deviations of CEM's initial sampling (README, gap section).

The robot starts with its base `start_offset` behind the start edge (front feet ~4 cm from it).
"""

from __future__ import annotations

import math
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from zoco.config import ConfigError, SolveConfig
from zoco.plan import ContactPlan, Gait, segments
from zoco.robot import FEET, HIP_X
from zoco.scene import Patch, Scene

if TYPE_CHECKING:
    from zoco.solver import SolveResult

DEFAULTS: dict[str, float] = {
    "gap_length": 0.75,  # l_gap, start edge (x = 0) to goal edge
    "wall_angle": 45.0,  # alpha, wall faces' inclination from horizontal (deg)
    "wall_distance": 0.18,  # |y| where the faces cross the start platform's top height
    "wall_height": 0.25,  # faces rise this far above the start platform's top
    "wall_depth": 0.04,  # and reach this far below it
    "wall_thickness": 0.05,
    "start_height": 0.4,  # platform tops above the floor: the pit's depth
    "goal_height": 0.4,
    "platform_length": 1.0,  # x extent of each platform
    "platform_width": 1.2,  # y extent of each platform
    "start_offset": 0.24,  # base's initial distance behind the start edge
    "face_angle": 45.0,  # a foot counts on a platform or wall within this angle of its face's normal (deg; 180: any face)
}
"""Scene parameters (m; `wall_angle` and `face_angle` in degrees). With these, a foot reaches the wall's face at the
platforms' height with ~5 degrees of hip abduction and the base 3 cm below its standing height
(tests/test_gap.py)."""

PATCHES = ("start", "wall_left", "wall_right", "goal", "floor")

CONTACT_IMPLICIT: dict[str, Any] = {"cost": {"contact": 0.0, "forbidden": 7.5, "forbidden_patches": ["floor"]}}
"""Config changes of the paper's contact-implicit baseline: w_C = 0, w_floor = 7.5."""


CROSSING_GAIT = Gait(period=0.45, duty=0.6, offsets=(0.0, 0.0, 0.5, 0.5), stance_start=0.15, stance_end=0.15)
"""The crossing plan's timing: a bound (front pair, then rear pair) faster than the gait preset's
(0.45 s period, 0.15 s of initial stance), ending with 0.15 s of all feet in stance, so that the rear
pair lands on `goal` at 1.73 s and stands there for the last 0.27 s. The preset bound (0.5 s period)
lands it only in the last 0.05 s, too short for the contact term to pay for getting there (README,
gap section)."""

PLAN_GEOMETRY = ("gap_length", "start_offset")
"""The scene parameters `crossing_plan` depends on; the shipped plan is made for their defaults."""


def plan_path() -> str:
    """The shipped contact plan of the crossing (package data)."""
    return str(resources.files("zoco") / "data" / "gap_plan.yaml")


def contact_plan(config: SolveConfig) -> ContactPlan:
    """The config's plan file, or with ``plan_file: null`` the crossing plan (`crossing_plan`) of
    its scene and horizon. ConfigError when the file is the shipped plan but the config's geometry
    or horizon is not the one it was made for (it would ask for footholds that are not there)."""
    if config.plan_file is None:
        try:
            return crossing_plan(config.scene_params, horizon=config.horizon, dt=config.model.timestep)
        except ValueError as err:
            raise ConfigError(f"plan_file null: no crossing plan for this gap ({err}); a longer horizon reaches "
                              "further, or name a plan of your own (plan_file, or --plan)") from None
    plan = ContactPlan.load(Path(config.plan_file))
    if Path(config.plan_file).resolve() == Path(plan_path()).resolve():
        p = scene_params(config.scene_params)
        changed = [f"{key} {p[key]:g}" for key in PLAN_GEOMETRY if not math.isclose(p[key], DEFAULTS[key])]
        if config.horizon != plan.horizon:
            changed.append(f"horizon {config.horizon}")
        if changed:
            made_for = ", ".join(f"{key} {DEFAULTS[key]:g}" for key in PLAN_GEOMETRY)
            raise ConfigError(f"plan_file: the shipped gap plan is made for {made_for}, horizon {plan.horizon}; this "
                              f"config has {', '.join(changed)}. Set `plan_file: null` for the crossing plan of this "
                              "geometry (zoco.gap.crossing_plan), or name a plan made for it (plan_file, or --plan)")
    return plan


def scene_params(params: dict[str, float]) -> dict[str, float]:
    """`params` over `DEFAULTS`, checked; unknown keys or impossible geometry raise ConfigError."""
    unknown = sorted(set(params) - set(DEFAULTS))
    if unknown:
        raise ConfigError(f"gap scene: unknown scene_params {unknown}; known: {sorted(DEFAULTS)}")
    p = {**DEFAULTS, **params}
    if not 0.0 <= p["face_angle"] <= 180.0:
        raise ConfigError(f"gap scene: face_angle must be in [0, 180] degrees, got {p['face_angle']}")
    if not 0.0 < p["wall_angle"] <= 90.0:
        raise ConfigError(f"gap scene: wall_angle must be in (0, 90] degrees, got {p['wall_angle']}")
    positive = ["gap_length", "wall_thickness", "start_height", "goal_height", "platform_length",
                "platform_width", "start_offset"]
    for key in positive:
        if p[key] <= 0:
            raise ConfigError(f"gap scene: {key} must be positive, got {p[key]}")
    if p["wall_height"] + p["wall_depth"] <= 0:
        raise ConfigError("gap scene: wall_height + wall_depth (the walls' vertical extent) must be positive")
    if p["start_height"] - p["wall_depth"] < 0:
        raise ConfigError("gap scene: the walls would reach below the floor (wall_depth > start_height)")
    if p["wall_distance"] - p["wall_depth"] / math.tan(math.radians(p["wall_angle"])) <= 0:
        raise ConfigError("gap scene: the walls' lower edges would cross the centre line; "
                          "increase wall_distance or reduce wall_depth")
    if p["start_offset"] >= p["platform_length"]:
        raise ConfigError("gap scene: start_offset must be shorter than platform_length")
    return p


def crossing_plan(params: dict[str, float] | None = None, gait: Gait = CROSSING_GAIT, speed: float = 0.7,
                  ramp: float = 0.5, reach: float = 0.18, margin: float = 0.03, horizon: int = 200,
                  dt: float = 0.01) -> ContactPlan:
    """A contact plan of the crossing: `gait`'s timing, and for every stance the most advanced patch
    the foot can reach while the base moves as the Go2 can.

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
    stance = gait.plan(horizon, dt).patch >= 0
    names = tuple(name for name in PATCHES if name != "floor")
    patch = np.full((horizon, len(FEET)), -1)
    for i, foot in enumerate(FEET):
        hip = HIP_X if foot[0] == "F" else -HIP_X
        wall = "wall_left" if foot[1] == "L" else "wall_right"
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
    return ContactPlan(patch, names, dt)


def gap_scene(**params: float) -> Scene:
    """The gap scene; keyword arguments override `DEFAULTS`."""
    p = scene_params(params)
    gap, length, width = p["gap_length"], p["platform_length"], p["platform_width"]
    hs, hg = p["start_height"], p["goal_height"]
    alpha = math.radians(p["wall_angle"])
    # The face runs along x; across it, from its lower edge (y_lo, hs - depth) up and outward.
    face_width = (p["wall_height"] + p["wall_depth"]) / math.sin(alpha)
    face_mid_z = hs + (p["wall_height"] - p["wall_depth"]) / 2
    face_mid_y = p["wall_distance"] + (face_mid_z - hs) / math.tan(alpha)
    half_t = p["wall_thickness"] / 2

    def wall(name: str, side: float) -> Patch:
        # Rotating the slab by alpha about x turns its +z face normal to (0, -side sin a, cos a).
        normal = np.array([0.0, -side * math.sin(alpha), math.cos(alpha)])
        centre = np.array([gap / 2, side * face_mid_y, face_mid_z]) - half_t * normal
        return Patch(name, "box", tuple(centre), (gap / 2, face_width / 2, half_t), (side * p["wall_angle"], 0, 0),
                     rgba=(0.85, 0.55, 0.25, 1) if side > 0 else (0.3, 0.65, 0.35, 1), face_angle=p["face_angle"])

    return Scene(
        name="gap",
        patches=(
            Patch("start", "box", (-length / 2, 0, hs / 2), (length / 2, width / 2, hs / 2), rgba=(0.3, 0.45, 0.8, 1),
                  face_angle=p["face_angle"]),
            wall("wall_left", 1.0),
            wall("wall_right", -1.0),
            Patch("goal", "box", (gap + length / 2, 0, hg / 2), (length / 2, width / 2, hg / 2),
                  rgba=(0.6, 0.35, 0.7, 1), face_angle=p["face_angle"]),
            Patch("floor", "plane", (gap / 2, 0, 0), (3.0, 3.0, 0.05), rgba=(0.75, 0.3, 0.3, 1)),
        ),
        start_xy=(-p["start_offset"], 0.0),
        start_patch="start",
        robot_contact_patches=("floor",),
    )


def default_config() -> SolveConfig:
    """The shipped plan, K = 1000, and the paper's cost with three measured changes (README, gap
    section): Table II's terms as l2 norms (`cost.norm`), a running base-position term toward
    p_0 + v_des t (`cost.position` = 20; Table II has none), and v_des = [0.65, 0, 0] instead of
    the paper's 0.5: all feet on `goal` need the base ~1.2 m forward at the end, and 0.65 m/s for
    2 s puts its target 1.3 m ahead (0.6 and 0.7 were measured worse). Then, not in the paper, a
    second phase over the last 6 knots (`refine`) whose reference comes to rest once the rear pair
    has landed on `goal` (`rest_on_arrival`): it took the goal reached from 4 to 10 of 10 seeds."""
    config = SolveConfig(task="gap", plan_file=plan_path(), scene_params=dict(DEFAULTS), v_des=(0.65, 0.0, 0.0))
    return config.updated({"cem": {"iterations": 1000}, "cost": {"norm": "l2", "position": 20.0},
                           "refine": {"free_knots": 6, "cost": {"rest_on_arrival": True}}})


END_WINDOW_S = 0.1
"""The final stretch `goal_contact_end` reads: a resting foot's contact can miss single steps."""


def metrics(result: "SolveResult") -> dict[str, Any]:
    """Task outcome: `goal_reached` (base over the goal platform at the end and every foot on
    `goal` at the last step), `goal_contact_end` (per foot, FL FR RL RR, the fraction of the last
    `END_WINDOW_S` seconds' steps on `goal`), `floor_contacts` (number of (step, robot body)
    contacts with `floor`)."""
    problem = result.problem
    scene = problem.compiled.scene
    goal = scene.patch("goal")
    traj = result.trajectory()
    base = traj["qpos"][-1, :3]
    over_goal = (abs(base[0] - goal.pos[0]) <= goal.size[0] and abs(base[1] - goal.pos[1]) <= goal.size[1]
                 and base[2] > goal.top_height())
    on_goal = traj["realized_patch"] == scene.patch_names.index("goal")  # (T, n_feet)
    window = max(1, round(END_WINDOW_S / problem.model.opt.timestep))
    feet_on_goal = bool(on_goal[-1].all())
    floor = scene.robot_contact_patches.index("floor")
    return {
        "goal_reached": bool(over_goal and feet_on_goal),
        "base_over_goal": bool(over_goal),
        "feet_on_goal_at_end": feet_on_goal,
        "goal_contact_end": [float(f) for f in on_goal[-window:].mean(axis=0)],
        "floor_contacts": int(traj["robot_contacts"][:, floor].sum()),
    }
