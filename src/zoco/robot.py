"""The Unitree Go2, built in code with `mujoco.MjSpec`.

Physical facts (link offsets, masses, inertias, joint axes and ranges, foot spheres, torque limit,
home pose) are those of the public Go2 description (MuJoCo Menagerie, BSD-3-Clause). Actuators are
position servos with the paper's gains: tau = Kp (u - q) - Kd qdot, Kp = 30, Kd = 1, clamped to
the Go2's +-24 N m.

Collision model: only the robot's primitives collide with the world, never with each other (the
contact plan is about robot-world contacts; self-collision only costs time). Which robot geoms
collide is a `RobotOptions.collision` choice:

- ``"feet_base"`` (default): the four foot spheres and the trunk sphere. Feet are what the plan
  is about; the trunk catches falls. Thighs, hips and calves never touch the floor in a settled stance.
- ``"feet_base_calves"``: adds the calf spheres (useful in cluttered scenes such as walls).
- ``"full"``: every collision sphere of the description (trunk, head, hips, thighs, calves, feet).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import mujoco
import numpy as np

FEET = ("FL", "FR", "RL", "RR")
"""End-effector names, in the order used by every `(…, n_ee)` array."""

LEG_JOINTS = ("hip", "thigh", "calf")
KP = 30.0
KD = 1.0
TORQUE_LIMIT = 24.0
FOOT_RADIUS = 0.022
HOME_JOINTS = np.array([0.0, 0.9, -1.8] * 4)
"""Home joint angles (hip, thigh, calf per leg, legs in `FEET` order), rad."""
HOME_HEIGHT = 0.27
HIP_X = 0.1934
"""Distance (m) along the trunk from its centre to the front and rear hips."""

# Contact bits: robot geoms collide with world geoms only.
ROBOT_CONTYPE, ROBOT_CONAFFINITY = 2, 1
WORLD_CONTYPE, WORLD_CONAFFINITY = 1, 2

_JOINT_RANGE = {
    "hip": (-1.0472, 1.0472),
    "front_thigh": (-1.5708, 3.4907),
    "rear_thigh": (-0.5236, 4.5379),
    "calf": (-2.7227, -0.83776),
}
# Servo targets stay 0.1 rad inside the joint range, as in the reference description.
_CTRL_MARGIN = 0.1


@dataclass(frozen=True)
class _Inertial:
    pos: tuple[float, float, float]
    quat: tuple[float, float, float, float]
    mass: float
    diaginertia: tuple[float, float, float]


_BASE_INERTIAL = _Inertial(
    (0.021112, 0, -0.005366), (-0.000543471, 0.713435, -0.00173769, 0.700719), 6.921,
    (0.107027, 0.0980771, 0.0244531),
)
_HIP_INERTIAL = {
    "FL": _Inertial((-0.0054, 0.00194, -0.000105), (0.497014, 0.499245, 0.505462, 0.498237), 0.678,
                    (0.00088403, 0.000596003, 0.000479967)),
    "FR": _Inertial((-0.0054, -0.00194, -0.000105), (0.498237, 0.505462, 0.499245, 0.497014), 0.678,
                    (0.00088403, 0.000596003, 0.000479967)),
    "RL": _Inertial((0.0054, 0.00194, -0.000105), (0.505462, 0.498237, 0.497014, 0.499245), 0.678,
                    (0.00088403, 0.000596003, 0.000479967)),
    "RR": _Inertial((0.0054, -0.00194, -0.000105), (0.499245, 0.497014, 0.498237, 0.505462), 0.678,
                    (0.00088403, 0.000596003, 0.000479967)),
}
_THIGH_INERTIAL = {
    "left": _Inertial((-0.00374, -0.0223, -0.0327), (0.829533, 0.0847635, -0.0200632, 0.551623), 1.152,
                      (0.00594973, 0.00584149, 0.000878787)),
    "right": _Inertial((-0.00374, 0.0223, -0.0327), (0.551623, -0.0200632, 0.0847635, 0.829533), 1.152,
                       (0.00594973, 0.00584149, 0.000878787)),
}
_CALF_INERTIAL = {
    "left": _Inertial((0.00629595, -0.000622121, -0.141417), (0.710672, 0.00154099, -0.00450087, 0.703508),
                      0.241352, (0.0014901, 0.00146356, 5.31397e-05)),
    "right": _Inertial((0.00629595, 0.000622121, -0.141417), (0.703508, -0.00450087, 0.00154099, 0.710672),
                       0.241352, (0.0014901, 0.00146356, 5.31397e-05)),
}
CollisionModel = Literal["feet_base", "feet_base_calves", "full"]


@dataclass(frozen=True)
class RobotOptions:
    """Choices that change the robot's physics or cost per step.

    Attributes:
        collision: which robot geoms collide with the world (see module docstring).
        foot_condim: contact dimensionality of the feet (3: sliding friction; 6: adds torsional
            and rolling friction as in the reference description).
        foot_friction: sliding friction coefficient of the feet.
        visual: add drawing-only link shapes (for rendering; the physics is the same without them).
    """

    collision: CollisionModel = "feet_base"
    foot_condim: int = 3
    foot_friction: float = 0.8
    visual: bool = False

    def __post_init__(self) -> None:
        if self.collision not in ("feet_base", "feet_base_calves", "full"):
            raise ValueError(f"unknown collision model {self.collision!r}; "
                             "choose feet_base, feet_base_calves or full")
        if self.foot_condim not in (1, 3, 4, 6):
            raise ValueError(f"foot_condim must be 1, 3, 4 or 6, got {self.foot_condim}")


def joint_range(leg: str, joint: str) -> tuple[float, float]:
    """Joint range (rad) of `joint` ('hip', 'thigh', 'calf') on `leg` ('FL', ...)."""
    if joint == "thigh":
        return _JOINT_RANGE["front_thigh" if leg[0] == "F" else "rear_thigh"]
    return _JOINT_RANGE[joint]


def ctrl_range() -> np.ndarray:
    """Permitted servo targets, `(nu, 2)` [low, high] in actuator order (legs in `FEET` order)."""
    rows = [joint_range(leg, j) for leg in FEET for j in LEG_JOINTS]
    return np.array([(lo + _CTRL_MARGIN, hi - _CTRL_MARGIN) for lo, hi in rows])


def _set_inertial(body: mujoco.MjsBody, inertial: _Inertial) -> None:
    body.ipos = inertial.pos
    body.iquat = inertial.quat
    body.mass = inertial.mass
    body.inertia = inertial.diaginertia
    body.explicitinertial = True


def _collision_geom(body: mujoco.MjsBody, collides: bool, radius: float, pos, name: str = "") -> mujoco.MjsGeom | None:
    """A collision sphere (every collision primitive of the Go2 description is a sphere), or
    nothing when the collision model leaves it out: a geom that never collides would still cost
    kinematics and broadphase time every step."""
    if not collides:
        return None
    geom = body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_SPHERE, size=(radius, 0, 0), pos=pos)
    geom.contype = ROBOT_CONTYPE
    geom.conaffinity = ROBOT_CONAFFINITY
    geom.condim = 1
    geom.friction = (0.6, 0.005, 0.0001)
    geom.margin = 0.001
    geom.group = 3
    geom.rgba = (0.23, 0.38, 0.71, 1)
    return geom


_DARK = (0.15, 0.15, 0.17, 1)
_LIGHT = (0.75, 0.77, 0.8, 1)


def _visual_geom(body: mujoco.MjsBody, options: "RobotOptions", **attrs) -> None:
    """A drawing-only geom (group 2, never collides), added only to models built for drawing."""
    if not options.visual:
        return
    geom = body.add_geom(**attrs)
    geom.contype = geom.conaffinity = 0
    geom.group = 2
    geom.mass = 0
    geom.density = 0


def add_go2(spec: mujoco.MjSpec, options: RobotOptions = RobotOptions()) -> mujoco.MjsBody:
    """Add the Go2 to `spec`'s world (trunk body 'base' with a free joint) with its 12 servos.

    Returns the trunk body. The trunk starts at the home height; the scene decides where the
    robot actually stands.
    """
    full = options.collision == "full"
    calves = options.collision in ("full", "feet_base_calves")
    base = spec.worldbody.add_body(name="base", pos=(0, 0, HOME_HEIGHT))
    _set_inertial(base, _BASE_INERTIAL)
    base.add_freejoint(name="root")
    _collision_geom(base, True, name="trunk", radius=0.057, pos=(0, 0, 0))
    _collision_geom(base, full, name="head_upper", radius=0.05, pos=(0.285, 0, 0.01))
    _collision_geom(base, full, name="head_lower", radius=0.047, pos=(0.293, 0, -0.06))
    _visual_geom(base, options, type=mujoco.mjtGeom.mjGEOM_BOX, size=(0.19, 0.047, 0.057), rgba=_DARK)
    _visual_geom(base, options, type=mujoco.mjtGeom.mjGEOM_SPHERE, size=(0.05, 0, 0), pos=(0.27, 0, -0.02), rgba=_DARK)

    for leg in FEET:
        front = leg[0] == "F"
        left = leg[1] == "L"
        side = "left" if left else "right"
        sy = 1.0 if left else -1.0
        hip = base.add_body(name=f"{leg}_hip", pos=(HIP_X if front else -HIP_X, sy * 0.0465, 0))
        _set_inertial(hip, _HIP_INERTIAL[leg])
        _add_leg_joint(hip, leg, "hip", axis=(1, 0, 0))
        _collision_geom(hip, full, radius=0.046, pos=(0, sy * 0.08, 0))
        _visual_geom(hip, options, type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=(0.046, 0.02, 0),
                      pos=(0, sy * 0.08, 0), quat=(0.707107, 0.707107, 0, 0), rgba=_LIGHT)
        thigh = hip.add_body(name=f"{leg}_thigh", pos=(0, sy * 0.0955, 0))
        _set_inertial(thigh, _THIGH_INERTIAL[side])
        _add_leg_joint(thigh, leg, "thigh", axis=(0, 1, 0))
        _collision_geom(thigh, full, radius=0.017, pos=(-0.015, 0, -0.1955))
        _visual_geom(thigh, options, type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=(0.02, 0, 0),
                      fromto=(0, 0, 0, -0.01, 0, -0.2), rgba=_LIGHT)
        calf = thigh.add_body(name=f"{leg}_calf", pos=(0, 0, -0.213))
        _set_inertial(calf, _CALF_INERTIAL[side])
        _add_leg_joint(calf, leg, "calf", axis=(0, 1, 0))
        upper_x, upper_r = (0.008, 0.012) if leg == "FL" else (0.01, 0.013)
        _collision_geom(calf, calves, radius=upper_r, pos=(upper_x, 0, -0.06))
        _collision_geom(calf, calves, radius=0.011, pos=(0.02, 0, -0.148))
        _visual_geom(calf, options, type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=(0.013, 0, 0),
                      fromto=(0, 0, 0, -0.002, 0, -0.2), rgba=_DARK)
        foot = _collision_geom(calf, True, name=leg, radius=FOOT_RADIUS, pos=(-0.002, 0, -0.213))
        foot.priority = 1
        foot.condim = options.foot_condim
        foot.friction = (options.foot_friction, 0.02, 0.01)
        calf.add_site(name=f"{leg}_foot", pos=(-0.002, 0, -0.213))

    for leg in FEET:
        for joint in LEG_JOINTS:
            _add_servo(spec, leg, joint)
    return base


def _add_leg_joint(body: mujoco.MjsBody, leg: str, joint: str, axis) -> None:
    jnt = body.add_joint(name=f"{leg}_{joint}_joint", axis=axis)
    jnt.range = joint_range(leg, joint)
    jnt.limited = mujoco.mjtLimited.mjLIMITED_TRUE
    jnt.damping = (2.0, 0, 0)
    jnt.armature = 0.01


def _add_servo(spec: mujoco.MjSpec, leg: str, joint: str) -> None:
    lo, hi = joint_range(leg, joint)
    act = spec.add_actuator(name=f"{leg}_{joint}", target=f"{leg}_{joint}_joint",
                            trntype=mujoco.mjtTrn.mjTRN_JOINT)
    act.set_to_position(kp=KP, kv=KD)
    act.ctrlrange = (lo + _CTRL_MARGIN, hi - _CTRL_MARGIN)
    act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
    act.forcerange = (-TORQUE_LIMIT, TORQUE_LIMIT)
    act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
