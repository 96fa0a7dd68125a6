"""A scene and a robot compiled into one MuJoCo model, with the contact sensors zoco reads.

For every (end-effector, patch) pair the model carries a MuJoCo ``contact`` sensor with
``data="found"``, so threaded batch rollouts record which patches each end-effector touches at
every step from the simulator's own contact list. MuJoCo evaluates sensors before integrating, so
the value recorded after step k describes the state before that step (see `zoco.rollout`). Box
patches' sensors also report the contact normal (``data="found normal"``) for the face check (see
`zoco.scenes.base`); every contact with a plane has the plane's normal, so plane patches need no
check and the flat scene's sensors are found counts only.

Extra sensors count contacts of the whole robot with a patch (``robot_contact_patches``), used by
the contact-implicit baseline's penalty and by the gap task's metrics.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from zoco.robots.base import ROBOT_CONTYPE, WORLD_CONAFFINITY, WORLD_CONTYPE, Robot, RobotLayout
from zoco.scenes.base import Scene
from zoco.settings import CONES, INTEGRATORS, ModelConfig

_TOLERANCE = 1e-8
"""The constraint solver's tolerance (MuJoCo's default)."""


@dataclass
class CompiledScene:
    """A compiled scene: the MuJoCo model plus the index maps zoco needs.

    Attributes:
        scene: what was built.
        robot: what zoco reads of the robot in this model (end-effectors, control ranges, ...).
        model: the MuJoCo model.
        patch_geoms: geom ids of the patches, `(n_patches,)`.
        ee_sensor_adr: sensordata address of the (end-effector, patch) "found" sensors,
            `(n_ee, n_patches)`; for a patch that checks its face, the contact normal (end-effector
            to patch) follows at +1..+3.
        robot_sensor_adr: sensordata addresses of the whole-robot contact counters, one per body and
            per patch in `scene.robot_contact_patches`, `(n_robot_patches, n_bodies)`.
        face_normals: world normal of each patch's upper face, `(n_patches, 3)`.
        face_min_cos: cosine of each patch's `face_angle`, `(n_patches,)`; -inf where every
            contact counts (planes, `face_angle` 180).
    """

    scene: Scene
    robot: RobotLayout
    model: mujoco.MjModel
    patch_geoms: np.ndarray
    ee_sensor_adr: np.ndarray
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
        touching = sensordata[..., self.ee_sensor_adr] > 0
        if np.isfinite(self.face_min_cos).any():
            along = (sensordata @ self._face_projection).reshape(touching.shape)
            touching &= along >= self.face_min_cos
        robot_contacts = (sensordata[..., self.robot_sensor_adr] > 0).sum(-1)
        return touching, robot_contacts

    @functools.cached_property
    def _face_projection(self) -> np.ndarray:
        """`(nsensordata, n_ee * n_patches)`: sensor values -> each end-effector contact's normal out
        of the patch, projected on the patch's face normal (0 for patches without a normal)."""
        projection = np.zeros((self.model.nsensordata, self.ee_sensor_adr.size))
        for column, ((_, j), adr) in enumerate(np.ndenumerate(self.ee_sensor_adr)):
            if np.isfinite(self.face_min_cos[j]):
                projection[adr + 1:adr + 4, column] = -self.face_normals[j]  # the sensor's normal points into the patch
        return projection


def build(scene: Scene, robot: Robot, model: ModelConfig = ModelConfig(), visual: bool = False) -> CompiledScene:
    """Compile `scene` with `robot` into a MuJoCo model with contact sensors; `visual` adds the
    robot's drawing-only shapes (for rendering; the physics is the same without them)."""
    spec = _spec(scene, model)
    robot.add_to(spec, model, visual)
    _collide_by_pairs(spec, model.contact_dampratio)
    for label, (objtype, element) in zip(robot.end_effectors, robot.end_effector_elements(spec)):
        for patch in scene.patches:
            _add_found_sensor(spec, f"contact_{label}_{patch.name}", objtype, element, patch.name,
                              normal=patch.checks_face)
    robot_bodies = [b.name for b in spec.bodies if b.name and b.name != "world"]
    for patch_name in scene.robot_contact_patches:
        for body in robot_bodies:
            _add_found_sensor(spec, f"robot_{body}_{patch_name}", mujoco.mjtObj.mjOBJ_BODY, body, patch_name)
    compiled = spec.compile()
    patch_geoms = np.array([mujoco.mj_name2id(compiled, mujoco.mjtObj.mjOBJ_GEOM, p) for p in scene.patch_names])
    # Patches are world geoms: their frames are fixed, the face normal is the geom's z axis.
    face_normals = np.empty((len(patch_geoms), 3))
    for j, gid in enumerate(patch_geoms):
        mujoco.mju_rotVecQuat(face_normals[j], np.array([0.0, 0.0, 1.0]), compiled.geom_quat[gid])
    face_min_cos = np.array([math.cos(math.radians(p.face_angle)) if p.checks_face else -np.inf
                             for p in scene.patches])

    def sensor_adr(name: str) -> int:
        return int(compiled.sensor_adr[mujoco.mj_name2id(compiled, mujoco.mjtObj.mjOBJ_SENSOR, name)])

    ee_sensor_adr = np.array([[sensor_adr(f"contact_{e}_{p}") for p in scene.patch_names]
                              for e in robot.end_effectors])
    robot_sensor_adr = np.array([[sensor_adr(f"robot_{b}_{p}") for b in robot_bodies]
                                 for p in scene.robot_contact_patches], dtype=int).reshape(
        len(scene.robot_contact_patches), len(robot_bodies))
    return CompiledScene(scene, RobotLayout.read(robot, compiled), compiled, patch_geoms, ee_sensor_adr, face_normals,
                         face_min_cos, robot_sensor_adr)


def _spec(scene: Scene, model: ModelConfig) -> mujoco.MjSpec:
    """A spec with the simulator options of `model`, a light and the scene's patches."""
    spec = mujoco.MjSpec()
    spec.modelname = f"zoco_{scene.name}"
    spec.compiler.degree = False
    opt = spec.option
    opt.timestep = model.timestep
    opt.integrator = INTEGRATORS[model.integrator]
    opt.cone = CONES[model.cone]
    opt.iterations = model.solver_iterations
    opt.ls_iterations = model.ls_iterations
    opt.tolerance = _TOLERANCE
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
        geom.contype = WORLD_CONTYPE
        geom.conaffinity = WORLD_CONAFFINITY
        geom.condim = 3
        geom.friction = (patch.friction, 0.005, 0.0001)
    return spec


def _collide_by_pairs(spec: mujoco.MjSpec, dampratio: float | None) -> None:
    """Turn every robot-geom x patch combination that contype/conaffinity let collide into an
    explicit contact pair, and switch the dynamic filtering off.

    MuJoCo checks explicit pairs without its broadphase, which cost more than the few sphere-plane
    and sphere-box tests themselves: 3 % fewer instructions per step on flat ground, 4 % less wall
    time, 17 % less in the gap scene (docs/backends.md). Each pair gets the parameters MuJoCo's
    contact mixing gives the two geoms (the higher priority's condim, friction, solref and solimp,
    else the larger condim and friction and the mean solref and solimp, MuJoCo's default rules
    `mjFRICMIX_MAX` and `mjSOLMIX_AVERAGE`, equal per-geom solmix weights before 4.1; the larger
    margin and gap), so the contacts are the same: trajectories on the flat floor are bit-identical;
    where several contacts are active, their order in the contact list can change the last bits.
    `dampratio`, unless None, replaces the mixed solref's damping ratio in every pair.
    """
    patches = [g for g in spec.worldbody.geoms if g.contype or g.conaffinity]
    bodies = [g for g in spec.geoms if g.contype == ROBOT_CONTYPE]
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
            if dampratio is not None:
                solref = (solref[0], dampratio)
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
