"""The rollout-backend interface and the backend registry."""

from __future__ import annotations

import abc
import ctypes.util
import importlib
import logging
import os
from dataclasses import dataclass

import mujoco
import numpy as np

from zoco.scene import CompiledScene
from zoco.stance import Stance

DIVERGENCE_LIMIT = 1e10
"""mjMAXVAL: C MuJoCo resets a simulation whose qpos, qvel or qacc exceed it; the GPU backends flag
those rollouts as diverged the same way."""


@dataclass
class RolloutResult:
    """What one batch of rollouts produced (row t is state x_{t+1}).

    Attributes:
        qpos: `(N, T, nq)`.
        qvel: `(N, T, nv)`.
        touching: `(N, T, n_ee, n_patches)` bool, foot i touches patch j.
        robot_contacts: `(N, T, n_robot_patches)` int, number of robot bodies touching each of the
            scene's `robot_contact_patches`.
        diverged: `(N,)` bool, the simulation went unstable (NaN, or MuJoCo reset the state).
    """

    qpos: np.ndarray
    qvel: np.ndarray
    touching: np.ndarray
    robot_contacts: np.ndarray
    diverged: np.ndarray


class RolloutBackend(abc.ABC):
    """Rolls out open-loop servo targets from one fixed initial stance.

    Args:
        compiled: compiled scene (model and sensor layout).
        stance: initial state and solver warm start, restored for every sample.
        horizon: T.
        threads: worker threads, or None for all cores (backends that do not use threads ignore it).
    """

    name: str = "base"
    stepping_time: float = 0.0
    """Seconds spent in the simulator call itself, accumulated over `rollout` calls."""

    def __init__(self, compiled: CompiledScene, stance: Stance, horizon: int, threads: int | None = None):
        self.compiled = compiled
        self.stance = stance
        self.horizon = horizon
        self.threads = threads or default_threads()

    @abc.abstractmethod
    def rollout(self, ctrl: np.ndarray) -> RolloutResult:
        """Roll out `ctrl (N, T, nu)` from the stance."""

    def _check_controls(self, ctrl: np.ndarray) -> None:
        """ValueError unless `ctrl` is `(N, T, nu)`."""
        if ctrl.ndim != 3 or ctrl.shape[1:] != (self.horizon, self.compiled.model.nu):
            raise ValueError(f"controls must be (N, {self.horizon}, {self.compiled.model.nu}), got {ctrl.shape}")

    def control_buffer(self, n: int) -> np.ndarray:
        """An `(n, T, nu)` array to write controls into; passing it back to `rollout` lets a
        backend skip copying the controls into its own input buffer."""
        return np.empty((n, self.horizon, self.compiled.model.nu))

    def close(self) -> None:
        """Release threads and buffers."""

    def __enter__(self) -> "RolloutBackend":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def describe(self) -> str:
        return f"{self.name} ({self.threads} threads)"


def default_threads() -> int:
    """All cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


_BACKENDS = {
    "cpu": ("zoco.rollout.cpu", "CpuRollout"),
    "mjx": ("zoco.rollout.mjx", "MjxRollout"),
    "warp": ("zoco.rollout.warp", "WarpRollout"),
}
# GPU backends in the order 'auto' prefers them (MJX is what the paper used), with their GPU probes.
_GPU_PROBES = (("mjx", "gpu_available"), ("warp", "cuda_available"))

log = logging.getLogger("zoco")


def available_backends() -> list[str]:
    return sorted(_BACKENDS)


def _backend_module(name: str):
    """The backend's module; ValueError naming the extra to install when its packages are missing."""
    try:
        return importlib.import_module(_BACKENDS[name][0])
    except ImportError as err:
        raise ValueError(f"rollout backend {name!r} needs the [{name}] extra (pip install 'zoco[{name}]'): "
                         f"{err}") from None


def backend_installed(name: str) -> bool:
    """Whether backend `name`'s packages import."""
    try:
        _backend_module(name)
    except ValueError:
        return False
    return True


def _cuda_driver_present() -> bool:
    return ctypes.util.find_library("cuda") is not None or os.path.exists("/proc/driver/nvidia/version")


def resolve_backend(name: str) -> tuple[str, str]:
    """The backend to use for `name` and why: 'auto' picks the first GPU backend that is installed and
    sees a GPU, else 'cpu'. ValueError for an unknown name or one whose extra is not installed."""
    if name == "auto":
        # Without a CUDA driver no backend can see a GPU: skip importing JAX/Warp (seconds) to ask them.
        if not _cuda_driver_present():
            return "cpu", "auto: no CUDA driver, using cpu"
        for candidate, probe in _GPU_PROBES:
            if backend_installed(candidate) and getattr(_backend_module(candidate), probe)():
                return candidate, f"auto: a GPU is present, using {candidate}"
        return "cpu", "auto: no GPU backend sees a GPU, using cpu"
    if name not in _BACKENDS:
        raise ValueError(f"unknown rollout backend {name!r}; available: {available_backends()} or 'auto'")
    _backend_module(name)
    return name, name


def create_backend(name: str, compiled: CompiledScene, stance: Stance, horizon: int,
                   threads: int | None = None, **options) -> RolloutBackend:
    """Instantiate backend `name` ('cpu', 'mjx', 'warp' or 'auto', see `resolve_backend`); `options`
    go to the backend's constructor (e.g. `x64` for mjx, `device` for warp)."""
    chosen, why = resolve_backend(name)
    if name == "auto":
        log.info("rollout backend %s", why)
    return getattr(_backend_module(chosen), _BACKENDS[chosen][1])(compiled, stance, horizon, threads, **options)


def found_sensor_table(compiled: CompiledScene) -> dict[str, np.ndarray]:
    """The scene's ``found`` contact sensors as id tables, for backends that match contacts themselves.

    Sensors are the `(n_ee, n_patches)` foot sensors then the `(n_robot_patches, n_bodies)` robot
    sensors, both flattened to S rows. Returns `obj_body (S,)` (1: the object is a body, matching
    any of its geoms; 0: a geom), `obj_id (S,)`, `ref_id (S,)` (a geom), `geom_body (ngeom,)`, and
    the face check of `CompiledScene.read_contacts`: a contact counts for sensor s only when its
    normal pointing out of the reference geom has a dot product of at least `min_cos[s]` (float,
    -inf: no check) with `face_normal[s]` (`(S, 3)` float).
    """
    model = compiled.model
    adr_to_id = {int(a): i for i, a in enumerate(model.sensor_adr)}
    adrs = np.concatenate([compiled.foot_sensor_adr.ravel(), compiled.robot_sensor_adr.ravel()])
    ids = np.array([adr_to_id[int(a)] for a in adrs], dtype=int)
    if not np.all(model.sensor_reftype[ids] == mujoco.mjtObj.mjOBJ_GEOM):
        raise ValueError("contact sensors must name a geom as reference")
    n_ee, n_robot = compiled.foot_sensor_adr.shape[0], compiled.robot_sensor_adr.size
    face_normal = np.concatenate([np.tile(compiled.face_normals, (n_ee, 1)), np.zeros((n_robot, 3))])
    min_cos = np.concatenate([np.tile(compiled.face_min_cos, n_ee), np.full(n_robot, -np.inf)])
    return {"obj_body": (model.sensor_objtype[ids] == mujoco.mjtObj.mjOBJ_BODY).astype(np.int32),
            "obj_id": model.sensor_objid[ids].astype(np.int32), "ref_id": model.sensor_refid[ids].astype(np.int32),
            "geom_body": model.geom_bodyid.astype(np.int32), "face_normal": face_normal, "min_cos": min_cos}


def unpack_found(compiled: CompiledScene, found: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """`found (N, T, S)` contact counts in `found_sensor_table` order -> touching
    `(N, T, n_ee, n_patches)` bool and robot_contacts `(N, T, n_robot_patches)` int, as in `RolloutResult`."""
    n, t = found.shape[:2]
    n_foot = compiled.foot_sensor_adr.size
    touching = found[..., :n_foot].reshape(n, t, *compiled.foot_sensor_adr.shape) > 0
    robot = found[..., n_foot:].reshape(n, t, *compiled.robot_sensor_adr.shape) > 0
    return touching, robot.sum(-1).astype(np.int64)
