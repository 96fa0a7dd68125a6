"""The Unitree Go2, built in code with `mujoco.MjSpec` from the facts in `go2_constants`.

Actuators are position servos with the paper's gains: tau = Kp (u - q) - Kd qdot, Kp = 30, Kd = 1,
clamped to the Go2's +-24 N m. Every collision primitive of the description is a sphere; which of
them collide with the world is the collision set (`ModelConfig.collision`):

- ``"feet_base"`` (default): the four foot spheres and the trunk sphere. Feet are what the plan
  is about; the trunk catches falls. Thighs, hips and calves never touch the floor in a settled stance.
- ``"feet_base_calves"``: adds the calf spheres (useful in cluttered scenes such as walls).
- ``"full"``: every collision sphere of the description (trunk, head, hips, thighs, calves, feet).

A sphere left out of the set is not added at all: a geom that never collides would still cost
kinematics and broadphase time every step.
"""

from __future__ import annotations

import mujoco
import numpy as np

from zoco.robots import go2_constants as c
from zoco.robots.base import ROBOT_CONAFFINITY, ROBOT_CONTYPE, Robot
from zoco.settings import ModelConfig

_DARK = (0.15, 0.15, 0.17, 1)
_LIGHT = (0.75, 0.77, 0.8, 1)


class Go2(Robot):
    """The Unitree Go2 quadruped (12 position servos, feet FL FR RL RR)."""

    name = "go2"
    description = "Unitree Go2 quadruped built in code: 12 PD servos (Kp 30, Kd 1), feet FL FR RL RR"
    end_effectors = c.FEET
    collision_sets = ("feet_base", "feet_base_calves", "full")

    def end_effector(self, label: str) -> tuple[mujoco.mjtObj, str]:
        return mujoco.mjtObj.mjOBJ_GEOM, label

    def home_joints(self) -> np.ndarray:
        return c.HOME_JOINTS.copy()

    def add_to(self, spec: mujoco.MjSpec, model: ModelConfig, visual: bool = False) -> None:
        """The trunk body 'base' (free joint 'root', at the home height) with four legs and 12 servos."""
        collision = self.collision_set(model)
        full = collision == "full"
        calves = collision in ("full", "feet_base_calves")
        base = spec.worldbody.add_body(name="base", pos=(0, 0, c.HOME_HEIGHT))
        _set_inertial(base, c.BASE_INERTIAL)
        base.add_freejoint(name="root")
        _collision_geom(base, True, name="trunk", radius=0.057, pos=(0, 0, 0))
        _collision_geom(base, full, name="head_upper", radius=0.05, pos=(0.285, 0, 0.01))
        _collision_geom(base, full, name="head_lower", radius=0.047, pos=(0.293, 0, -0.06))
        _visual_geom(base, visual, type=mujoco.mjtGeom.mjGEOM_BOX, size=(0.19, 0.047, 0.057), rgba=_DARK)
        _visual_geom(base, visual, type=mujoco.mjtGeom.mjGEOM_SPHERE, size=(0.05, 0, 0), pos=(0.27, 0, -0.02),
                     rgba=_DARK)
        for leg in c.FEET:
            _add_leg(base, leg, full, calves, model, visual)
        for leg in c.FEET:
            for joint in c.LEG_JOINTS:
                _add_servo(spec, leg, joint)


def _add_leg(base: mujoco.MjsBody, leg: str, full: bool, calves: bool, model: ModelConfig, visual: bool) -> None:
    front, left = leg[0] == "F", leg[1] == "L"
    side = "left" if left else "right"
    sy = 1.0 if left else -1.0
    hip = base.add_body(name=f"{leg}_hip", pos=(c.HIP_X if front else -c.HIP_X, sy * c.HIP_Y, 0))
    _set_inertial(hip, c.HIP_INERTIAL[leg])
    _add_leg_joint(hip, leg, "hip", axis=(1, 0, 0))
    _collision_geom(hip, full, radius=0.046, pos=(0, sy * 0.08, 0))
    _visual_geom(hip, visual, type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=(0.046, 0.02, 0),
                 pos=(0, sy * 0.08, 0), quat=(0.707107, 0.707107, 0, 0), rgba=_LIGHT)
    thigh = hip.add_body(name=f"{leg}_thigh", pos=(0, sy * c.THIGH_Y, 0))
    _set_inertial(thigh, c.THIGH_INERTIAL[side])
    _add_leg_joint(thigh, leg, "thigh", axis=(0, 1, 0))
    _collision_geom(thigh, full, radius=0.017, pos=(-0.015, 0, -0.1955))
    _visual_geom(thigh, visual, type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=(0.02, 0, 0),
                 fromto=(0, 0, 0, -0.01, 0, -0.2), rgba=_LIGHT)
    calf = thigh.add_body(name=f"{leg}_calf", pos=(0, 0, c.CALF_Z))
    _set_inertial(calf, c.CALF_INERTIAL[side])
    _add_leg_joint(calf, leg, "calf", axis=(0, 1, 0))
    upper_x, upper_r = (0.008, 0.012) if leg == "FL" else (0.01, 0.013)
    _collision_geom(calf, calves, radius=upper_r, pos=(upper_x, 0, -0.06))
    _collision_geom(calf, calves, radius=0.011, pos=(0.02, 0, -0.148))
    _visual_geom(calf, visual, type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=(0.013, 0, 0),
                 fromto=(0, 0, 0, -0.002, 0, -0.2), rgba=_DARK)
    foot = _collision_geom(calf, True, name=leg, radius=c.FOOT_RADIUS, pos=c.FOOT_OFFSET)
    foot.priority = 1
    foot.condim = model.foot_condim
    foot.friction = (model.foot_friction, 0.02, 0.01)
    calf.add_site(name=f"{leg}_foot", pos=c.FOOT_OFFSET)


def _set_inertial(body: mujoco.MjsBody, inertial: c.Inertial) -> None:
    body.ipos = inertial.pos
    body.iquat = inertial.quat
    body.mass = inertial.mass
    body.inertia = inertial.diaginertia
    body.explicitinertial = True


def _collision_geom(body: mujoco.MjsBody, collides: bool, radius: float, pos, name: str = "") -> mujoco.MjsGeom | None:
    """A collision sphere, or nothing when the collision set leaves it out."""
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


def _visual_geom(body: mujoco.MjsBody, visual: bool, **attrs) -> None:
    """A drawing-only geom (group 2, never collides), added only to models built for drawing."""
    if not visual:
        return
    geom = body.add_geom(**attrs)
    geom.contype = geom.conaffinity = 0
    geom.group = 2
    geom.mass = 0
    geom.density = 0


def _add_leg_joint(body: mujoco.MjsBody, leg: str, joint: str, axis) -> None:
    jnt = body.add_joint(name=f"{leg}_{joint}_joint", axis=axis)
    jnt.range = c.joint_range(leg, joint)
    jnt.limited = mujoco.mjtLimited.mjLIMITED_TRUE
    jnt.damping = (2.0, 0, 0)
    jnt.armature = 0.01


def _add_servo(spec: mujoco.MjSpec, leg: str, joint: str) -> None:
    lo, hi = c.joint_range(leg, joint)
    act = spec.add_actuator(name=f"{leg}_{joint}", target=f"{leg}_{joint}_joint", trntype=mujoco.mjtTrn.mjTRN_JOINT)
    act.set_to_position(kp=c.KP, kv=c.KD)
    act.ctrlrange = (lo + c.CTRL_MARGIN, hi - c.CTRL_MARGIN)
    act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
    act.forcerange = (-c.TORQUE_LIMIT, c.TORQUE_LIMIT)
    act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
