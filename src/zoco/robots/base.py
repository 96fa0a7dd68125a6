"""The robot interface: what zoco needs from a legged robot, and what it reads from the compiled model.

A robot adds itself to a scene's `mujoco.MjSpec` (built in code, or attached from an MJCF file):
one base body with a free joint, the first joint of the model, and actuated joints below it, driven
by position servos (a robot with torque motors wraps them as PD servos when it adds itself). Its
collision geoms carry `ROBOT_CONTYPE` / `ROBOT_CONAFFINITY`: they collide with the world's patches,
never with each other (the contact plan is about robot-world contacts). It names its end-effectors
(labels that contact plans use, each a geom or a body of the model), its collision sets and its
home pose. Everything else (control ranges, which joint each actuator drives, the base body, where
each leg starts) is read from the compiled model into a `RobotLayout`.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass
from typing import ClassVar

import mujoco
import numpy as np

from zoco.errors import ConfigError
from zoco.settings import ModelConfig

# Contact bits: robot geoms collide with world geoms only.
ROBOT_CONTYPE, ROBOT_CONAFFINITY = 2, 1
WORLD_CONTYPE, WORLD_CONAFFINITY = 1, 2

# Every zoco robot's base is its first joint, a free joint: qpos starts with the base position and
# quaternion, qvel with its linear (world frame) and angular (base frame) velocity.
BASE_POS, BASE_QUAT, JOINT_QPOS = slice(0, 3), slice(3, 7), slice(7, None)
BASE_LIN_VEL, BASE_ANG_VEL, JOINT_QVEL = slice(0, 3), slice(3, 6), slice(6, None)


class Robot(abc.ABC):
    """A legged robot (see the module docstring); register it with `zoco.register_robot`.

    Attributes:
        name: the name configs and the command line use (``robot: go2``, ``--robot go2``).
        description: one line for ``zoco robots``.
        end_effectors: end-effector labels, in the order of every `(..., n_ee)` array and of a
            gait's phase offsets.
        collision_sets: the names `ModelConfig.collision` may take, the first the default (every
            robot has ``feet_base``: its end-effectors and its base collide with the world).
    """

    name: ClassVar[str]
    description: ClassVar[str] = ""
    end_effectors: tuple[str, ...]
    collision_sets: tuple[str, ...]

    @abc.abstractmethod
    def add_to(self, spec: mujoco.MjSpec, model: ModelConfig, visual: bool = False) -> None:
        """Add the robot to `spec`'s world with the collision set, foot contact dimensionality and
        friction of `model`; `visual` adds drawing-only shapes (no physics changes)."""

    @abc.abstractmethod
    def end_effector(self, label: str) -> tuple[mujoco.mjtObj, str]:
        """The model element of end-effector `label`: ``(mujoco.mjtObj.mjOBJ_GEOM, geom name)`` or
        ``(mujoco.mjtObj.mjOBJ_BODY, body name)`` (any geom of the body counts as its contact)."""

    @abc.abstractmethod
    def home_joints(self) -> np.ndarray:
        """Home angles of the joints after the base, `(nq - 7,)` in qpos order."""

    def end_effector_elements(self, spec: mujoco.MjSpec) -> list[tuple[mujoco.mjtObj, str]]:
        """Each end-effector's element (`end_effector`), checked to be in `spec`, the robot added."""
        elements = []
        for label in self.end_effectors:
            objtype, element = self.end_effector(label)
            body = objtype == mujoco.mjtObj.mjOBJ_BODY
            if (spec.body(element) if body else spec.geom(element)) is None:
                raise ConfigError(f"robot {self.name!r}: end-effector {label!r}: the model has no "
                                  f"{'body' if body else 'geom'} named {element!r}")
            elements.append((objtype, element))
        return elements

    def collision_set(self, model: ModelConfig) -> str:
        """The collision set `model` asks for (None: the robot's default, the first); ValueError
        naming the choices unless it is one of `collision_sets`."""
        name = self.collision_sets[0] if model.collision is None else model.collision
        if name not in self.collision_sets:
            raise ValueError(f"model.collision: robot {self.name!r} has no collision set {name!r}; "
                             f"choose {', '.join(self.collision_sets)}")
        return name


@dataclass(frozen=True)
class RobotLayout:
    """What zoco reads from a compiled model about its robot (`read`).

    Attributes:
        name: the robot's name.
        end_effectors: the labels, `(n_ee,)`.
        ee_ids: geom or body id of each end-effector, `(n_ee,)`.
        ee_is_body: whether each end-effector is a body (else a geom), `(n_ee,)`.
        ee_geoms: per end-effector, the geom ids that make it touch: itself, or its body's geoms.
        leg_roots: per end-effector, the position in the base frame of the first body below the
            base on the chain down to it (the hip of a leg), `(n_ee, 3)`.
        base_body: body id of the base.
        actuated_qpos: qpos address of the joint each actuator drives, `(nu,)`.
        ctrl_range: permitted servo targets, `(nu, 2)` [low, high].
        home_joints: home angles of the joints after the base, `(nq - 7,)`.
    """

    name: str
    end_effectors: tuple[str, ...]
    ee_ids: np.ndarray
    ee_is_body: np.ndarray
    ee_geoms: tuple[np.ndarray, ...]
    leg_roots: np.ndarray
    base_body: int
    actuated_qpos: np.ndarray
    ctrl_range: np.ndarray
    home_joints: np.ndarray

    @classmethod
    def read(cls, robot: Robot, model: mujoco.MjModel) -> RobotLayout:
        """The layout of `robot` in `model` (compiled with its end-effectors); ConfigError naming the
        robot and what is at fault."""
        where = f"robot {robot.name!r}"
        if model.njnt == 0 or model.jnt_type[0] != mujoco.mjtJoint.mjJNT_FREE or model.jnt_qposadr[0] != 0:
            raise ConfigError(f"{where}: the model's first joint must be the base's free joint")
        base = int(model.jnt_bodyid[0])
        if model.nu == 0 or (model.actuator_trntype != mujoco.mjtTrn.mjTRN_JOINT).any():
            raise ConfigError(f"{where}: every actuator must drive a joint (and there must be one)")
        if not model.actuator_ctrllimited.all():
            first = int(np.argmin(model.actuator_ctrllimited))
            unlimited = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, first)
            raise ConfigError(f"{where}: actuator {unlimited!r} has no control range (zoco samples within it)")
        ids, is_body, geoms, roots = [], [], [], []
        for label in robot.end_effectors:
            objtype, element = robot.end_effector(label)
            ee = mujoco.mj_name2id(model, objtype, element)
            body = objtype == mujoco.mjtObj.mjOBJ_BODY
            ids.append(ee)
            is_body.append(body)
            geoms.append(_touching_geoms(model, ee) if body else np.array([ee]))
            chain_end = ee if body else int(model.geom_bodyid[ee])
            roots.append(model.body_pos[_child_of(model, base, chain_end, f"{where}: end-effector {label!r}")].copy())
        home = np.asarray(robot.home_joints(), dtype=float)
        joints = model.nq - JOINT_QPOS.start
        if home.shape != (joints,):
            raise ConfigError(f"{where}: home pose has {home.size} joint angles, the model {joints}")
        return cls(robot.name, tuple(robot.end_effectors), np.array(ids), np.array(is_body), tuple(geoms),
                   np.array(roots), base, model.jnt_qposadr[model.actuator_trnid[:, 0]].copy(),
                   model.actuator_ctrlrange.copy(), home)

    @property
    def home_ctrl(self) -> np.ndarray:
        """Home angles of the actuated joints, `(nu,)` in actuator order."""
        return self.home_joints[self.actuated_qpos - JOINT_QPOS.start]

    def ee_positions(self, data: mujoco.MjData) -> np.ndarray:
        """`(n_ee, 3)` world positions of the end-effectors (geom or body frames)."""
        return np.array([data.xpos[i] if body else data.geom_xpos[i] for i, body in zip(self.ee_ids, self.ee_is_body)])

    def lowest_ee_point(self, model: mujoco.MjModel, data: mujoco.MjData) -> float:
        """The lowest world height any end-effector geom reaches (exact for spheres, capsules,
        cylinders, ellipsoids and boxes; a mesh's bounding box)."""
        return min(_geom_bottom(model, data, int(g)) for g in np.concatenate(self.ee_geoms))


def _touching_geoms(model: mujoco.MjModel, body: int) -> np.ndarray:
    """The geoms of `body` in contact pairs (those that collide), else all of them."""
    geoms = np.flatnonzero(model.geom_bodyid == body)
    paired = geoms[np.isin(geoms, model.pair_geom1) | np.isin(geoms, model.pair_geom2)]
    return paired if paired.size else geoms


def _geom_bottom(model: mujoco.MjModel, data: mujoco.MjData, g: int) -> float:
    """The lowest world height of geom `g` in `data`'s pose."""
    kind, size, z = model.geom_type[g], model.geom_size[g], data.geom_xpos[g, 2]
    up = data.geom_xmat[g].reshape(3, 3)[2]  # the world z axis in the geom's frame
    if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
        return z - size[0]
    if kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
        return z - abs(up[2]) * size[1] - size[0]
    if kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
        return z - abs(up[2]) * size[1] - size[0] * np.sqrt(max(0.0, 1.0 - up[2] ** 2))
    if kind == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
        return z - float(np.linalg.norm(up * size))
    if kind == mujoco.mjtGeom.mjGEOM_BOX:
        return z - float(np.abs(up) @ size)
    center, half = model.geom_aabb[g, :3], model.geom_aabb[g, 3:]  # a mesh: its local bounding box
    return z + float(up @ center) - float(np.abs(up) @ half)


def _child_of(model: mujoco.MjModel, base: int, body: int, where: str) -> int:
    """The body just below `base` on the chain from `body` up to it."""
    while model.body_parentid[body] != base:
        if body == 0:
            raise ConfigError(f"{where}: not on the robot (no chain up to its base)")
        body = int(model.body_parentid[body])
    return body
