"""Left-right mirror symmetry: the search restricted to controls that mirror each other (not in the paper).

A plan whose feet move in mirrored pairs (the pronk: every foot together; the bound: the front pair
together, the hind pair together) needs no control that tells a left leg from its right twin. With
``mirror: true`` every sample's right-hand knots are its left-hand twins' (the optimizer's draws there
are overwritten), so the optimizer searches half the knots, and the robot, started from its mirrored
stance, moves mirrored.

Each actuator's twin is read from the model's geometry at ``qpos0``, in the base's frame: the actuated
joint whose anchor is its anchor mirrored in the sagittal (x-z) plane and whose axis is its axis
mirrored. A rotation axis is a pseudovector, so mirroring a hinge with axis a turns it about
(-a_x, a_y, -a_z) by the same angle: a twin with that axis takes the same angle (a thigh, a knee),
one with (a_x, -a_y, a_z) the opposite (a hip's abduction); for a slide the two are swapped. The
actuators' ranges must mirror as well, so that the twins' normalized knots are equal or opposite. An
actuator on the midline is its own twin: free if its motion mirrors onto itself (a spine's pitch),
else held at 0 (a spine's roll or yaw).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from zoco.errors import ConfigError
from zoco.plan import NO_CONTACT, ContactPlan
from zoco.robots.base import RobotLayout

MIRROR = np.array([1.0, -1.0, 1.0])
"""Reflection in the base's sagittal (x-z) plane."""
TOLERANCE = 1e-4
"""How far (m, and in a unit axis) a mirrored anchor, axis or end-effector may lie from its twin's."""


@dataclass(frozen=True)
class Mirror:
    """Each actuator's mirror twin: `twin (nu,)` actuator indices (itself on the midline) and `sign
    (nu,)` +1 (equal normalized knots) or -1 (opposite)."""

    twin: np.ndarray
    sign: np.ndarray

    def project(self, knots: np.ndarray) -> np.ndarray:
        """`knots (..., nu)` (normalized) in place, mirrored: every actuator whose twin comes first takes
        the twin's knots times its sign; a midline actuator whose motion mirrors onto its opposite is 0."""
        index = np.arange(self.twin.size)
        copies = self.twin < index
        knots[..., copies] = self.sign[copies] * knots[..., self.twin[copies]]
        knots[..., (self.twin == index) & (self.sign < 0)] = 0.0
        return knots


def mirror_of(model: mujoco.MjModel, layout: RobotLayout, plan: ContactPlan) -> Mirror:
    """The actuators' mirror twins in `model` (module docstring), checked against the actuators' ranges
    and `plan` (each end-effector's twin must be in contact when it is); ConfigError naming what does
    not mirror."""
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    origin, rotation = data.xpos[layout.base_body], data.xmat[layout.base_body].reshape(3, 3)

    def in_base(points: np.ndarray) -> np.ndarray:
        return (points - origin) @ rotation

    joints = model.actuator_trnid[:, 0]
    anchors, axes = in_base(data.xanchor[joints]), data.xaxis[joints] @ rotation
    name = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, a) or f"#{a}" for a in range(model.nu)]
    twin, sign = np.empty(model.nu, dtype=int), np.empty(model.nu)
    for a in range(model.nu):
        twin[a], sign[a] = _twin(model, joints[a], anchors, axes, a, name[a])
    _check_ranges(layout.ctrl_range, twin, sign, name)
    _check_plan(plan, in_base(_end_effector_positions(data, layout)))
    return Mirror(twin, sign)


def _twin(model: mujoco.MjModel, joint: int, anchors: np.ndarray, axes: np.ndarray, a: int,
          name: str) -> tuple[int, float]:
    """The twin of actuator `a` (on `joint`) among the actuators' joint anchors and axes (base frame)."""
    kind = mujoco.mjtJoint(int(model.jnt_type[joint]))
    if kind not in (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE):
        raise ConfigError(f"mirror: actuator {name!r} drives a joint that is neither a hinge nor a slide")
    same_angle = MIRROR * axes[a] * (-1.0 if kind == mujoco.mjtJoint.mjJNT_HINGE else 1.0)
    near = np.linalg.norm(anchors - MIRROR * anchors[a], axis=1) < TOLERANCE
    for candidate in np.flatnonzero(near):
        for s in (1.0, -1.0):
            if np.linalg.norm(axes[candidate] - s * same_angle) < TOLERANCE:
                return int(candidate), s
    raise ConfigError(f"mirror: actuator {name!r} has no mirror twin: no actuated joint at its anchor mirrored "
                      f"in the base's x-z plane, {np.round(MIRROR * anchors[a], 4).tolist()} m, with its axis "
                      "mirrored (the robot is not left-right symmetric)")


def _check_ranges(ctrl_range: np.ndarray, twin: np.ndarray, sign: np.ndarray, name: list[str]) -> None:
    """ConfigError unless each actuator's range is its twin's (sign +1) or its twin's negated (-1)."""
    for a in range(twin.size):
        mirrored = ctrl_range[twin[a]] if sign[a] > 0 else -ctrl_range[twin[a], ::-1]
        if not np.allclose(ctrl_range[a], mirrored, rtol=1e-6, atol=1e-9):
            own, its = np.round(ctrl_range[a], 4).tolist(), np.round(ctrl_range[twin[a]], 4).tolist()
            raise ConfigError(f"mirror: actuator {name[a]!r} has the range {own}, which does not mirror its twin "
                              f"{name[twin[a]]!r}'s {its}")


def _end_effector_positions(data: mujoco.MjData, layout: RobotLayout) -> np.ndarray:
    """World positions of the end-effectors (their geoms or bodies), `(n_ee, 3)`."""
    return np.array([(data.xpos if body else data.geom_xpos)[i] for i, body in zip(layout.ee_ids, layout.ee_is_body)])


def _check_plan(plan: ContactPlan, positions: np.ndarray) -> None:
    """ConfigError unless each end-effector has a mirror twin (positions in the base frame) that is in
    contact at the same steps."""
    contact = plan.patch != NO_CONTACT
    for e, label in enumerate(plan.end_effectors):
        distance = np.linalg.norm(positions - MIRROR * positions[e], axis=1)
        twin = int(np.argmin(distance))
        if distance[twin] >= TOLERANCE:
            raise ConfigError(f"mirror: end-effector {label!r} has no mirror twin (the robot is not left-right "
                              "symmetric)")
        differ = np.flatnonzero(contact[:, e] != contact[:, twin])
        if differ.size:
            t = int(differ[0])
            raise ConfigError(f"mirror: the contact plan is not left-right symmetric: {label!r} is "
                              f"{'in' if contact[t, e] else 'out of'} contact at step {t} and its mirror twin "
                              f"{plan.end_effectors[twin]!r} is not (mirror suits plans whose feet move in "
                              "mirrored pairs: pronk, bound, hop)")
