"""Contact sensors as tables, for the GPU backends that match MuJoCo's contact list themselves."""

from __future__ import annotations

import mujoco
import numpy as np

from zoco.scenes.compile import CompiledScene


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
    adrs = np.concatenate([compiled.ee_sensor_adr.ravel(), compiled.robot_sensor_adr.ravel()])
    ids = np.array([adr_to_id[int(a)] for a in adrs], dtype=int)
    if not np.all(model.sensor_reftype[ids] == mujoco.mjtObj.mjOBJ_GEOM):
        raise ValueError("contact sensors must name a geom as reference")
    n_ee, n_robot = compiled.ee_sensor_adr.shape[0], compiled.robot_sensor_adr.size
    face_normal = np.concatenate([np.tile(compiled.face_normals, (n_ee, 1)), np.zeros((n_robot, 3))])
    min_cos = np.concatenate([np.tile(compiled.face_min_cos, n_ee), np.full(n_robot, -np.inf)])
    return {"obj_body": (model.sensor_objtype[ids] == mujoco.mjtObj.mjOBJ_BODY).astype(np.int32),
            "obj_id": model.sensor_objid[ids].astype(np.int32), "ref_id": model.sensor_refid[ids].astype(np.int32),
            "geom_body": model.geom_bodyid.astype(np.int32), "face_normal": face_normal, "min_cos": min_cos}


def unpack_found(compiled: CompiledScene, found: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """`found (N, T, S)` contact counts in `found_sensor_table` order -> touching
    `(N, T, n_ee, n_patches)` bool and robot_contacts `(N, T, n_robot_patches)` int, as in `RolloutResult`."""
    n, t = found.shape[:2]
    n_foot = compiled.ee_sensor_adr.size
    touching = found[..., :n_foot].reshape(n, t, *compiled.ee_sensor_adr.shape) > 0
    robot = found[..., n_foot:].reshape(n, t, *compiled.robot_sensor_adr.shape) > 0
    return touching, robot.sum(-1).astype(np.int64)
