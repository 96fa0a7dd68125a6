"""Robots from MJCF files: a short robot file (YAML) says what zoco cannot read from the model.

    name: barkour                       # optional: the file's stem
    mjcf: barkour_v0_mjx.xml            # relative to the robot file, or package:MODULE/PATH in an installed package
    end_effectors: {FL: lower_leg_1to1_front_left, ...}   # geom or body names ({body: NAME} to choose), any number
    home: standing                      # a keyframe's name, or the joint angles after the base; default qpos0
    servo: {kp: 30, kd: 1}              # PD gains of every actuator; motors are wrapped as PD servos
    collision: feet_base                # feet_base, all, or a list of geom names (the default collision set)

Everything else (joint and control ranges, masses, the base: the body of the model's free joint) is
read from the model. The robot is attached to a scene as its free-floating body tree; what rollouts
do not need is left out (drawing-only geoms, the model's own sensors, keyframes, contact pairs and
world geoms), and servo targets are limited to the joint ranges. Collision sets: ``feet_base`` (the
end-effectors and the base body's geoms), ``all`` (every geom with mass or a collision role), and a
listed set (``robot_file``).
"""

from __future__ import annotations

import contextlib
import functools
import importlib.util
import math
from pathlib import Path
from typing import Literal, Optional, Union

import mujoco
import numpy as np
from pydantic import Field, ValidationError

from zoco.errors import ConfigError
from zoco.files import read_data_file
from zoco.robots.base import JOINT_QPOS, ROBOT_CONAFFINITY, ROBOT_CONTYPE, Robot
from zoco.settings import ModelConfig, Strict, problems

SUFFIXES = (".yaml", ".yml")
"""A config's `robot` names a robot file when it ends so, else a registered robot."""
PACKAGE = "package:"


class Servo(Strict):
    kp: float = Field(gt=0, description="position gain (N m / rad)")
    kd: float = Field(ge=0, description="velocity gain (N m s / rad)")


class RobotFile(Strict):
    """The fields of a robot file (module docstring)."""

    name: Optional[str] = None
    description: str = ""
    mjcf: str
    end_effectors: dict[str, Union[str, dict[Literal["geom", "body"], str]]] = Field(min_length=1)
    home: Union[str, list[float], None] = None
    servo: Optional[Servo] = None
    collision: Union[Literal["feet_base", "all"], list[str]] = "feet_base"


def is_robot_file(robot: str) -> bool:
    return robot.endswith(SUFFIXES)


def absolute_robot(robot: str | None) -> str | None:
    """A robot file's path made absolute (so a saved config re-runs from any directory); a robot's
    name, or None, as it is."""
    return str(Path(robot).resolve()) if robot is not None and is_robot_file(robot) else robot


@functools.lru_cache(maxsize=32)
def _load(path: str, mtime_ns: int) -> MjcfRobot:
    return MjcfRobot(Path(path))


def load_robot_file(path: str | Path) -> MjcfRobot:
    """The robot of a robot file (read once per change of the file)."""
    path = Path(path).resolve()
    try:
        mtime = path.stat().st_mtime_ns
    except OSError as err:
        raise ConfigError(f"cannot read robot file {path}: {err.strerror}") from None
    return _load(str(path), mtime)


class MjcfRobot(Robot):
    """A robot from an MJCF file, described by a robot file (module docstring)."""

    def __init__(self, path: Path):
        data, _ = read_data_file(path, "robot file", ConfigError)
        try:
            self.file = RobotFile.model_validate(data)
        except ValidationError as err:
            raise ConfigError(f"robot file {path}: {problems(err)}") from None
        self.path = path
        self.name = self.file.name or path.stem
        self.description = self.file.description or f"robot file {path}"
        self.mjcf = _mjcf_path(self.file.mjcf, path)
        self.end_effectors = tuple(self.file.end_effectors)
        listed = isinstance(self.file.collision, list)
        self.collision_sets = ("robot_file", "feet_base", "all") if listed else \
            (self.file.collision, "all" if self.file.collision == "feet_base" else "feet_base")
        self._prefix = f"{self.name}/"
        source = self._spec()
        self._model = self._compile(source, "does not compile")
        self._source = source  # compiled: its geoms' ids are the model's
        self._root = _root_body(source, self._model, self._where("mjcf"))
        self._elements = {label: self._element(source, label, given)
                          for label, given in self.file.end_effectors.items()}
        self._home = self._home_pose()
        self._check_actuators()

    # ---- the interface ----------------------------------------------------------------------------
    def end_effector(self, label: str) -> tuple[mujoco.mjtObj, str]:
        objtype, element = self._elements[label]
        return objtype, self._prefix + element

    def home_joints(self) -> np.ndarray:
        return self._home.copy()

    def add_to(self, spec: mujoco.MjSpec, model: ModelConfig, visual: bool = False) -> None:
        """Attach the robot's body tree to `spec`'s world: colliding geoms per the collision set,
        end-effector contact per `model`, actuators as PD servos within the joint ranges."""
        child = self._spec()
        colliding = self._colliding(self.collision_set(model))
        geoms = list(child.geoms)  # in the order of the compiled model's geom ids
        for g, geom in enumerate(geoms):
            geom.contype, geom.conaffinity = (ROBOT_CONTYPE, ROBOT_CONAFFINITY) if g in colliding else (0, 0)
        for g in sorted(self._ee_geom_ids()):
            geom = geoms[g]
            geom.priority = 1
            geom.condim = model.foot_condim
            geom.friction = (model.foot_friction, geom.friction[1], geom.friction[2])
        for element in [*child.pairs, *child.excludes, *child.sensors, *child.keys]:
            child.delete(element)
        self._servos(child)
        if not visual:
            child.discard_visual()  # non-colliding, unreferenced geoms; body inertia is kept as it was
        for name in ("option", "stat"):
            _copy_struct(getattr(child, name), getattr(spec, name))
        for name in ("global_", "quality", "headlight", "map", "scale", "rgba"):
            _copy_struct(getattr(child.visual, name), getattr(spec.visual, name))
        spec.worldbody.add_frame().attach_body(child.body(self._root), self._prefix, "")

    # ---- reading the file and the model -----------------------------------------------------------
    def _where(self, field: str) -> str:
        return f"robot file {self.path}: {field}"

    def _spec(self) -> mujoco.MjSpec:
        try:
            return mujoco.MjSpec.from_file(str(self.mjcf))
        except ValueError as err:
            raise ConfigError(f"{self._where('mjcf')}: {self.mjcf} cannot be read: {err}") from None

    def _compile(self, spec: mujoco.MjSpec, what: str) -> mujoco.MjModel:
        try:
            return spec.compile()
        except ValueError as err:
            raise ConfigError(f"{self._where('mjcf')}: {self.mjcf} {what}: {err}") from None

    def _element(self, spec: mujoco.MjSpec, label: str, given) -> tuple[mujoco.mjtObj, str]:
        kind, name = next(iter(given.items())) if isinstance(given, dict) else (None, given)
        geom, body = spec.geom(name) is not None, spec.body(name) is not None
        if kind == "body" or (kind is None and body and not geom):
            if not body:
                raise ConfigError(f"{self._where(f'end_effectors.{label}')}: the model has no body named {name!r}")
            return mujoco.mjtObj.mjOBJ_BODY, name
        if not geom:
            raise ConfigError(f"{self._where(f'end_effectors.{label}')}: {name!r} is neither a geom nor a body of "
                              "the model")
        return mujoco.mjtObj.mjOBJ_GEOM, name

    def _home_pose(self) -> np.ndarray:
        m, home = self._model, self.file.home
        if home is None:
            return m.qpos0[JOINT_QPOS].copy()
        if isinstance(home, str):
            key = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, home)
            if key < 0:
                names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_KEY, k) for k in range(m.nkey)]
                raise ConfigError(f"{self._where('home')}: the model has no keyframe {home!r}; keyframes: {names}")
            return m.key_qpos[key, JOINT_QPOS].copy()
        if len(home) != m.nq - JOINT_QPOS.start:
            raise ConfigError(f"{self._where('home')}: {len(home)} joint angles, the model has "
                              f"{m.nq - JOINT_QPOS.start} joint coordinates after the base")
        return np.array(home, dtype=float)

    def _check_actuators(self) -> None:
        m = self._model
        for a in range(m.nu):
            kind = _actuator_kind(m, a)
            name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, a)
            name = repr(name) if name else f"number {a}"
            if kind is None:
                raise ConfigError(f"{self._where('mjcf')}: actuator {name} is neither a position servo nor a "
                                  "motor on a joint")
            if kind == "motor" and self.file.servo is None:
                raise ConfigError(f"{self._where('servo')}: actuator {name} is a motor; give servo: {{kp, kd}} "
                                  "to drive it as a PD servo")
            joint = m.actuator_trnid[a, 0]
            if not m.jnt_limited[joint] and not m.actuator_ctrllimited[a]:
                raise ConfigError(f"{self._where('mjcf')}: actuator {name} drives an unlimited joint and has no "
                                  "control range")

    def _drawing_only(self, geom: int) -> bool:
        """Whether geom `geom` of the source model only draws: it collides with nothing, is in no
        contact pair and adds no mass (zero density or mass, or its body's inertia given)."""
        m = self._model
        if m.geom_contype[geom] or m.geom_conaffinity[geom] or geom in m.pair_geom1 or geom in m.pair_geom2:
            return False
        source = self._source.geoms[geom]
        return source.density == 0 or source.mass == 0 or bool(source.parent.explicitinertial)

    def _colliding(self, collision: str) -> set[int]:
        """Ids of the geoms (in the source model) that collide with the world under set `collision`."""
        m, ee = self._model, self._ee_geom_ids()
        if collision == "robot_file":
            named = {g.name: g.id for g in self._source.geoms if g.name}
            missing = sorted(set(self.file.collision) - set(named))
            if missing:
                raise ConfigError(f"{self._where('collision')}: the model has no geoms named {missing}")
            return {named[n] for n in self.file.collision} | ee
        root = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, self._root)
        solid = {g for g in range(m.ngeom) if m.body_rootid[m.geom_bodyid[g]] == root and not self._drawing_only(g)}
        if collision == "all":
            return solid | ee
        return {g for g in solid if m.geom_bodyid[g] == root} | ee

    def _ee_geom_ids(self) -> set[int]:
        """The geoms that make the end-effectors touch: the geom, or a body's non-drawing geoms."""
        m, out = self._model, set()
        for objtype, element in self._elements.values():
            if objtype == mujoco.mjtObj.mjOBJ_GEOM:
                out.add(mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, element))
                continue
            body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, element)
            out |= {g for g in range(m.ngeom) if m.geom_bodyid[g] == body and not self._drawing_only(g)}
        return out

    def _servos(self, child: mujoco.MjSpec) -> None:
        """Every actuator a PD servo (motors wrapped, gains from `servo`) with targets within the joint range."""
        m = self._model
        for a, actuator in enumerate(child.actuators):
            joint = m.actuator_trnid[a, 0]
            lo, hi = m.actuator_ctrlrange[a] if m.actuator_ctrllimited[a] else (-math.inf, math.inf)
            if _actuator_kind(m, a) == "motor":  # force limits become torque limits: gear x control or force limit
                gear = m.actuator_gear[a, 0]
                limit = (max(abs(lo), abs(hi)) if m.actuator_ctrllimited[a]
                         else np.abs(m.actuator_forcerange[a]).max() if m.actuator_forcelimited[a] else None)
                actuator.gear = (1, 0, 0, 0, 0, 0)
                if limit is not None:
                    actuator.forcerange = (-gear * limit, gear * limit)
                    actuator.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
                lo, hi = -math.inf, math.inf
            if self.file.servo is not None:
                actuator.set_to_position(kp=self.file.servo.kp, kv=self.file.servo.kd)
            if m.jnt_limited[joint]:
                lo, hi = max(lo, m.jnt_range[joint, 0]), min(hi, m.jnt_range[joint, 1])
            actuator.ctrlrange, actuator.ctrllimited = (lo, hi), mujoco.mjtLimited.mjLIMITED_TRUE


def _mjcf_path(mjcf: str, robot_file: Path) -> Path:
    """The MJCF file: relative to the robot file, or ``package:MODULE/PATH`` inside an installed package."""
    if not mjcf.startswith(PACKAGE):
        return (robot_file.parent / mjcf).resolve()
    module, _, rest = mjcf[len(PACKAGE):].partition("/")
    try:
        spec = importlib.util.find_spec(module)
    except ModuleNotFoundError:
        spec = None
    if spec is None or not spec.submodule_search_locations:
        raise ConfigError(f"robot file {robot_file}: mjcf: package {module!r} is not installed "
                          f"(zoco's extras install mujoco.mjx: pip install 'zoco[mjx]')")
    return Path(spec.submodule_search_locations[0]) / rest


def _root_body(spec: mujoco.MjSpec, model: mujoco.MjModel, where: str) -> str:
    """The name of the body whose joint is the model's free joint (the robot's base)."""
    free = [j for j in range(model.njnt) if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE]
    if len(free) != 1 or model.body_parentid[model.jnt_bodyid[free[0]]] != 0:
        raise ConfigError(f"{where}: the model needs exactly one free joint, on a body of the world (the base); "
                          f"it has {len(free)}")
    return spec.bodies[int(model.jnt_bodyid[free[0]])].name


def _actuator_kind(model: mujoco.MjModel, a: int) -> Literal["position", "motor"] | None:
    if (model.actuator_trntype[a] != mujoco.mjtTrn.mjTRN_JOINT
            or model.actuator_gaintype[a] != mujoco.mjtGain.mjGAIN_FIXED):
        return None
    if model.actuator_biastype[a] == mujoco.mjtBias.mjBIAS_NONE:
        return "motor"
    position = model.actuator_biastype[a] == mujoco.mjtBias.mjBIAS_AFFINE and math.isclose(
        model.actuator_biasprm[a, 1], -model.actuator_gainprm[a, 0])
    return "position" if position else None


def _copy_struct(dst, src) -> None:
    """Every plain field of MjSpec struct `src` into `dst` (options, statistics, visual settings), so
    that attaching raises no conflict: the scene's settings win."""
    for name in dir(src):
        if name.startswith("_") or callable(getattr(src, name)):
            continue
        with contextlib.suppress(AttributeError, TypeError):  # read-only fields
            setattr(dst, name, getattr(src, name))


