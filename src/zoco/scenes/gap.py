"""The gap scene (paper Section IV-C): a pit between two platforms with two inclined side walls.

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
deviations of CEM's initial sampling (docs/gap.md).

The robot starts with its base `start_offset` behind the start edge (front feet ~4 cm from it).
"""

from __future__ import annotations

import math

import numpy as np

from zoco.errors import ConfigError
from zoco.scenes.base import Patch, Scene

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
    # a foot counts on a platform or wall within this angle of its face's normal (deg; 180: any face)
    "face_angle": 45.0,
}
"""Scene parameters (m; `wall_angle` and `face_angle` in degrees). With these, a foot reaches the wall's face at the
platforms' height with ~5 degrees of hip abduction and the base 3 cm below its standing height
(tests/test_gap.py)."""

PATCHES = ("start", "wall_left", "wall_right", "goal", "floor")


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
