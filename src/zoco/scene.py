"""Scenes: the Go2 plus named contact patches, compiled into one MuJoCo model.

A *patch* is a named world geom that a contact plan can refer to (``floor``, ``wall_left``, ...).
For every (foot, patch) pair the model carries a MuJoCo ``contact`` sensor with ``data="found"``,
so threaded batch rollouts record which patches each foot touches at every step from the
simulator's own contact list. MuJoCo evaluates sensors before integrating, so the value recorded
after step k describes the state before that step (see `zoco.rollout`).

A patch is its geom's upper face (local +z): a foot touches a box patch only where the contact
normal lies within the patch's `face_angle` of that face's normal, so a foot against a platform's
side or on a wall slab's end does not count as standing on it. Box patches' foot sensors therefore
also report the contact normal (``data="found normal"``); every contact with a plane has the plane's
normal, so plane patches need no check and the flat scene's sensors are found counts only.

Extra sensors can count contacts of the whole robot with a patch (``robot_contact_patches``),
used by the contact-implicit baseline's penalty and by the gap task's metrics.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import Literal

import mujoco
import numpy as np

from zoco import robot

Integrator = Literal["euler", "implicitfast", "rk4"]
Cone = Literal["pyramidal", "elliptic"]
_INTEGRATORS = {"euler": mujoco.mjtIntegrator.mjINT_EULER,
                "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
                "rk4": mujoco.mjtIntegrator.mjINT_RK4}
_CONES = {"pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL, "elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC}


@dataclass(frozen=True)
class Patch:
    """A named contact surface.

    Attributes:
        name: name used by contact plans.
        kind: ``"plane"`` (infinite, `size` ignored except for drawing) or ``"box"``.
        pos: centre, world frame (m).
        size: box half-sizes (m); for a plane, the drawn half-extent in x and y.
        euler: XYZ Euler angles (deg) of the geom frame; a box rotated about x makes an inclined wall.
        rgba: colour, also used for this patch in contact charts.
        friction: sliding friction coefficient.
        face_angle: a box patch counts a foot contact whose normal is at most this far (deg) from
            its upper face's normal; 45 splits an edge between the top and the side it joins, 180
            counts every face. Ignored for planes.
    """

    name: str
    kind: Literal["plane", "box"] = "box"
    pos: tuple[float, float, float] = (0.0, 0.0, 0.0)
    size: tuple[float, float, float] = (1.0, 1.0, 0.05)
    euler: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rgba: tuple[float, float, float, float] = (0.5, 0.5, 0.5, 1.0)
    friction: float = 1.0
    face_angle: float = 45.0

    def __post_init__(self) -> None:
        if not 0.0 <= self.face_angle <= 180.0:
            raise ValueError(f"patch {self.name!r}: face_angle must be in [0, 180] degrees, got {self.face_angle}")

    @property
    def checks_face(self) -> bool:
        """Whether contacts are filtered by their normal (box patches not counting every face)."""
        return self.kind == "box" and self.face_angle < 180.0

    def top_height(self) -> float:
        """Height of the patch's upper surface at its centre (m); meaningful for level patches."""
        return self.pos[2] + (self.size[2] if self.kind == "box" else 0.0)


@dataclass(frozen=True)
class PhysicsOptions:
    """Simulator settings (see README: timestep and solver choices were measured)."""

    timestep: float = 0.01
    integrator: Integrator = "implicitfast"
    cone: Cone = "pyramidal"
    iterations: int = 20
    ls_iterations: int = 10
    tolerance: float = 1e-8

    def __post_init__(self) -> None:
        if self.integrator not in _INTEGRATORS:
            raise ValueError(f"unknown integrator {self.integrator!r}; choose one of {sorted(_INTEGRATORS)}")
        if self.cone not in _CONES:
            raise ValueError(f"unknown cone {self.cone!r}; choose one of {sorted(_CONES)}")
        if self.timestep <= 0:
            raise ValueError("timestep must be positive")


@dataclass(frozen=True)
class Scene:
    """What to build: patches, where the robot starts, and which patches get whole-robot sensors.

    Attributes:
        name: scene name.
        patches: contact patches, in the order used by patch indices.
        start_xy: initial base position in the plane (m); the robot stands on `start_patch`.
        start_patch: name of the patch the robot starts on.
        robot_contact_patches: patches for which the number of touching robot bodies is recorded.
    """

    name: str
    patches: tuple[Patch, ...]
    start_xy: tuple[float, float] = (0.0, 0.0)
    start_patch: str = "floor"
    robot_contact_patches: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        names = [p.name for p in self.patches]
        if len(set(names)) != len(names):
            raise ValueError(f"patch names must be unique, got {names}")
        for name in (self.start_patch, *self.robot_contact_patches):
            if name not in names:
                raise ValueError(f"scene {self.name!r} has no patch {name!r}; patches are {names}")

    @property
    def patch_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.patches)

    def patch(self, name: str) -> Patch:
        return self.patches[self.patch_names.index(name)]


def flat_scene() -> Scene:
    """One infinite ground plane, the patch ``floor``."""
    return Scene("flat", (Patch("floor", kind="plane", size=(10.0, 10.0, 0.05), rgba=(0.55, 0.6, 0.65, 1)),))


@dataclass
class CompiledScene:
    """A compiled scene: the MuJoCo model plus the index maps zoco needs.

    Attributes:
        scene: what was built.
        model: the MuJoCo model.
        foot_geoms: geom ids of the feet, `(n_ee,)` in `robot.FEET` order.
        patch_geoms: geom ids of the patches, `(n_patches,)`.
        foot_sensor_adr: sensordata address of the (foot, patch) "found" sensors, `(n_ee, n_patches)`;
            for a patch that checks its face, the contact normal (foot to patch) follows at +1..+3.
        robot_sensor_adr: sensordata addresses of the whole-robot contact counters, one per body and
            per patch in `scene.robot_contact_patches`, `(n_robot_patches, n_bodies)`.
        face_normals: world normal of each patch's upper face, `(n_patches, 3)`.
        face_min_cos: cosine of each patch's `face_angle`, `(n_patches,)`; -inf where every
            contact counts (planes, `face_angle` 180).
    """

    scene: Scene
    model: mujoco.MjModel
    foot_geoms: np.ndarray
    patch_geoms: np.ndarray
    foot_sensor_adr: np.ndarray
    face_normals: np.ndarray
    face_min_cos: np.ndarray
    robot_sensor_adr: np.ndarray = field(default_factory=lambda: np.zeros((0, 0), int))

    @property
    def patch_names(self) -> tuple[str, ...]:
        return self.scene.patch_names

    def read_contacts(self, sensordata: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Contacts from sensor values `(..., nsensordata)`: touching `(..., n_ee, n_patches)` bool
        (found, and on the patch's face where it checks one) and robot_contacts
        `(..., n_robot_patches)` int (number of robot bodies touching each robot-contact patch)."""
        touching = sensordata[..., self.foot_sensor_adr] > 0
        if np.isfinite(self.face_min_cos).any():
            along = (sensordata @ self._face_projection).reshape(touching.shape)
            touching &= along >= self.face_min_cos
        robot_contacts = (sensordata[..., self.robot_sensor_adr] > 0).sum(-1)
        return touching, robot_contacts

    @functools.cached_property
    def _face_projection(self) -> np.ndarray:
        """`(nsensordata, n_ee * n_patches)`: sensor values -> each foot contact's normal out of the
        patch, projected on the patch's face normal (0 for patches without a normal)."""
        projection = np.zeros((self.model.nsensordata, self.foot_sensor_adr.size))
        for column, ((_, j), adr) in enumerate(np.ndenumerate(self.foot_sensor_adr)):
            if np.isfinite(self.face_min_cos[j]):
                projection[adr + 1:adr + 4, column] = -self.face_normals[j]  # the sensor's normal points into the patch
        return projection


def build(scene: Scene, robot_options: robot.RobotOptions = robot.RobotOptions(),
          physics: PhysicsOptions = PhysicsOptions()) -> CompiledScene:
    """Compile `scene` with the Go2 into a MuJoCo model with contact sensors."""
    spec = mujoco.MjSpec()
    spec.modelname = f"zoco_{scene.name}"
    spec.compiler.degree = False
    opt = spec.option
    opt.timestep = physics.timestep
    opt.integrator = _INTEGRATORS[physics.integrator]
    opt.cone = _CONES[physics.cone]
    opt.iterations = physics.iterations
    opt.ls_iterations = physics.ls_iterations
    opt.tolerance = physics.tolerance
    # One robot forms one constraint island: island discovery only costs time (~5% of a step,
    # counted with callgrind) and the solution is bit-identical without it (tested).
    opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_ISLAND
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 720
    spec.stat.center = (0, 0, 0.2)
    spec.stat.extent = 1.0

    spec.worldbody.add_light(name="sun", pos=(0, 0, 3), dir=(0, -0.2, -1), type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
                             diffuse=(0.7, 0.7, 0.7), castshadow=False)
    for patch in scene.patches:
        geom = spec.worldbody.add_geom(name=patch.name, pos=patch.pos, rgba=patch.rgba)
        geom.type = mujoco.mjtGeom.mjGEOM_PLANE if patch.kind == "plane" else mujoco.mjtGeom.mjGEOM_BOX
        geom.size = (patch.size[0], patch.size[1], 0.05) if patch.kind == "plane" else patch.size
        # MjSpec reads `alt` only when its type says which representation is set.
        geom.alt.type = mujoco.mjtOrientation.mjORIENTATION_EULER
        geom.alt.euler = np.deg2rad(patch.euler)
        geom.contype = robot.WORLD_CONTYPE
        geom.conaffinity = robot.WORLD_CONAFFINITY
        geom.condim = 3
        geom.friction = (patch.friction, 0.005, 0.0001)

    robot.add_go2(spec, robot_options)
    _collide_by_pairs(spec)
    for foot in robot.FEET:
        for patch in scene.patches:
            _add_found_sensor(spec, f"contact_{foot}_{patch.name}", mujoco.mjtObj.mjOBJ_GEOM, foot, patch.name,
                              normal=patch.checks_face)
    robot_bodies = [b.name for b in spec.bodies if b.name and b.name != "world"]
    for patch_name in scene.robot_contact_patches:
        for body in robot_bodies:
            _add_found_sensor(spec, f"robot_{body}_{patch_name}", mujoco.mjtObj.mjOBJ_BODY, body, patch_name)
    model = spec.compile()
    patch_geoms = np.array([mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, p) for p in scene.patch_names])
    # Patches are world geoms: their frames are fixed, the face normal is the geom's z axis.
    face_normals = np.empty((len(patch_geoms), 3))
    for j, gid in enumerate(patch_geoms):
        mujoco.mju_rotVecQuat(face_normals[j], np.array([0.0, 0.0, 1.0]), model.geom_quat[gid])
    face_min_cos = np.array([math.cos(math.radians(p.face_angle)) if p.checks_face else -np.inf
                             for p in scene.patches])

    def sensor_adr(name: str) -> int:
        return int(model.sensor_adr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, name)])

    foot_sensor_adr = np.array([[sensor_adr(f"contact_{f}_{p}") for p in scene.patch_names] for f in robot.FEET])
    robot_sensor_adr = np.array([[sensor_adr(f"robot_{b}_{p}") for b in robot_bodies]
                                 for p in scene.robot_contact_patches], dtype=int).reshape(
        len(scene.robot_contact_patches), len(robot_bodies))
    return CompiledScene(
        scene=scene,
        model=model,
        foot_geoms=np.array([mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f) for f in robot.FEET]),
        patch_geoms=patch_geoms,
        foot_sensor_adr=foot_sensor_adr,
        face_normals=face_normals,
        face_min_cos=face_min_cos,
        robot_sensor_adr=robot_sensor_adr,
    )


def _collide_by_pairs(spec: mujoco.MjSpec) -> None:
    """Turn every robot-geom x patch combination that contype/conaffinity let collide into an
    explicit contact pair, and switch the dynamic filtering off.

    MuJoCo checks explicit pairs without its broadphase, which cost more than the few sphere-plane
    and sphere-box tests themselves: 3 % fewer instructions per step on flat ground, 4 % less wall
    time, 17 % less in the gap scene (README). Each pair gets the parameters MuJoCo's contact mixing
    gives the two geoms (the higher priority's condim, friction, solref and solimp, else the larger
    condim and friction and the mean solref and solimp, MuJoCo's default rules `mjFRICMIX_MAX` and
    `mjSOLMIX_AVERAGE`, equal per-geom solmix weights before 4.1; the larger margin and gap), so
    the contacts are the same: trajectories on the flat floor are bit-identical; where several
    contacts are active, their order in the contact list can change the last bits.
    """
    patches = [g for g in spec.worldbody.geoms if g.contype or g.conaffinity]
    bodies = [g for g in spec.geoms if g.contype == robot.ROBOT_CONTYPE]
    for i, geom in enumerate(bodies):
        geom.name = geom.name or f"collision_{i}"
    for geom in bodies:
        for patch in patches:
            if not (geom.contype & patch.conaffinity or patch.contype & geom.conaffinity):
                continue
            if geom.priority != patch.priority:
                high = geom if geom.priority > patch.priority else patch
                condim, friction, solref, solimp = high.condim, high.friction, high.solref, high.solimp
            else:
                condim, friction = max(geom.condim, patch.condim), np.maximum(geom.friction, patch.friction)
                solref = 0.5 * (geom.solref + patch.solref)
                solimp = 0.5 * (geom.solimp + patch.solimp)
            spec.add_pair(geomname1=geom.name, geomname2=patch.name, condim=condim,
                          friction=(friction[0], friction[0], friction[1], friction[2], friction[2]),
                          solref=solref, solimp=solimp, margin=max(geom.margin, patch.margin),
                          gap=max(geom.gap, patch.gap))
    for geom in bodies + patches:
        geom.contype = geom.conaffinity = 0


_FOUND = 1 << mujoco.mjtConDataField.mjCONDATA_FOUND.value  # bits of the contact sensor's data attribute
_NORMAL = 1 << mujoco.mjtConDataField.mjCONDATA_NORMAL.value


def _add_found_sensor(spec: mujoco.MjSpec, name: str, objtype: mujoco.mjtObj, objname: str, patch: str,
                      normal: bool = False) -> None:
    """A contact sensor counting contacts of `objname` with `patch`; with `normal`, the first
    contact's normal follows (pointing from the object to the patch; a foot sphere makes at most
    one contact with a box)."""
    sensor = spec.add_sensor(name=name, type=mujoco.mjtSensor.mjSENS_CONTACT)
    sensor.objtype = objtype
    sensor.objname = objname
    sensor.reftype = mujoco.mjtObj.mjOBJ_GEOM
    sensor.refname = patch
    sensor.intprm = (_FOUND | (_NORMAL if normal else 0), 0, 1)  # no reduction, one slot
