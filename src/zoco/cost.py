"""The trajectory cost: the paper's Table II plus the contact term of Eq. (3)-(4).

Every term is a weighted *squared* l2 distance to its reference (``norm: squared``, written out
below), or with ``norm: l2`` the l2 distance itself (|x| for |x|^2; the velocity term becomes
|diag(w_lin_vel) (v_t - vd_t)|), as the paper's "weighted sum of l2 norms" can also be read. With
states x_1..x_T (the states the controls produce; x_0 is the same for every sample) and controls
u_0..u_{T-1}:

running, summed over t = 1..T and multiplied by ``running_scale``:
    w_height (z_t - h_nom)^2 + w_orientation angle(q_t, q_upright)^2 + w_joints |qj_t - qj_nom|^2
    + sum_k w_lin_vel[k] (v_t[k] - vd_t[k])^2 + w_ang_vel |omega_t|^2
    + w_position |p_t - pd_t|^2   (not in Table II: weight 0 unless configured)
regularization, summed likewise:
    w_joint_vel |qdot_j,t|^2 + w_ctrl |u_t - u_nom|^2
terminal, on x_T:
    w_terminal_position |p_T - pd_T|^2 + w_terminal_orientation angle(q_T, q_upright)^2
    + w_terminal_joints |qj_T - qj_nom|^2
contacts:
    w_contact * iota_C, iota_C = number of (t, foot) pairs whose realized contact disagrees with
    the plan (planned patch p: the foot does not touch p; planned swing: the foot touches any patch);
    w_forbidden * number of (t, robot body) pairs touching a forbidden patch (contact-implicit mode).

The desired base velocity is vd_t = v_des and the desired position pd_t = p_0 + v_des t dt, as in
Table II; with ``rest_on_arrival`` (not in Table II) the base is asked to come to rest on the
plan's arrival step a (`zoco.plan.ContactPlan.arrival`): vd_t = v_des T / a before it and 0 from
it, so the goal pd_T = p_0 + v_des T dt stays the same (`desired_motion`).

Choices the paper leaves open: the orientation error is the geodesic angle 2 acos |<q, q_ref>|
(yaw included, so upright means the initial heading); the control reference u_nom is the servo
target that holds the settled stance (zero deviation from it, not u = 0, which would be a
crouch-breaking target); base linear velocity is in the world frame, angular velocity in the
base frame (MuJoCo's free-joint convention).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from zoco.config import CostConfig
from zoco.plan import ContactPlan
from zoco.robots.base import BASE_ANG_VEL, BASE_LIN_VEL, BASE_POS, BASE_QUAT, JOINT_QPOS, JOINT_QVEL


@dataclass(frozen=True)
class Reference:
    """What the cost tracks (`desired_motion` gives the base's velocity and path).

    Attributes:
        height: nominal base height h_nom (world z, m).
        joints: nominal joint positions, `(nu,)`.
        ctrl: control-regularization reference u_nom, `(nu,)`.
        velocity: desired base linear velocity v_t for t = 1..T, `(T, 3)`.
        path: desired base position p_t for t = 1..T, `(T, 3)`; p_T is the goal.
    """

    height: float
    joints: np.ndarray
    ctrl: np.ndarray
    velocity: np.ndarray
    path: np.ndarray

    @property
    def goal(self) -> np.ndarray:
        """p_T, `(3,)`."""
        return self.path[-1]


def desired_motion(start: np.ndarray, v_des: np.ndarray, steps: int, duration: float,
                   rest_from: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The base's desired velocity and position for t = 1..T (T = `steps`, dt = duration / T),
    each `(T, 3)`, from `start (3,)` and `v_des (3,)`.

    Without `rest_from`: v_t = v_des and p_t = p_0 + v_des t dt. With it (a step index a, 0 < a
    <= T, as in a plan's `(T, n_ee)` rows): v_des T / a in rows 0..a-1 and 0 from row a on, p_t
    its sum times dt, so that p_T = p_0 + v_des T dt is the same goal either way.
    """
    if rest_from is None:
        velocity = np.broadcast_to(v_des, (steps, 3))
        return velocity, start + np.outer(np.arange(1, steps + 1) / steps, v_des * duration)
    if not 0 < rest_from <= steps:
        raise ValueError(f"rest_from must be a step in 1..{steps}, got {rest_from}")
    velocity = np.tile(v_des, (steps, 1))
    velocity[:rest_from] *= steps / rest_from
    velocity[rest_from:] = 0.0
    return velocity, start + np.cumsum(velocity, axis=0) * (duration / steps)


TERMS = ("height", "orientation", "joints", "lin_vel", "ang_vel", "joint_vel", "ctrl",
         "terminal_position", "terminal_orientation", "terminal_joints", "contact", "forbidden", "position")
"""Names of the cost terms, in the order of `CostBreakdown.terms`."""


@dataclass
class CostBreakdown:
    """Per-sample cost terms: `terms (N, len(TERMS))`, `total (N,)` (inf where diverged),
    `contact_errors (N,)` = iota_C, `mismatch (N, T, n_ee)` bool."""

    terms: np.ndarray
    total: np.ndarray
    contact_errors: np.ndarray
    mismatch: np.ndarray

    @classmethod
    def concatenate(cls, parts: list[CostBreakdown]) -> CostBreakdown:
        """The breakdowns of consecutive blocks of samples as one."""
        if len(parts) == 1:
            return parts[0]
        return cls(*(np.concatenate([getattr(p, f.name) for p in parts]) for f in dataclasses.fields(cls)))

    def as_dict(self, index: int) -> dict[str, float]:
        return {name: float(v) for name, v in zip(TERMS, self.terms[index])}


def orientation_error(quat: np.ndarray, reference: np.ndarray | None = None) -> np.ndarray:
    """Geodesic angle (rad) between unit quaternions `(..., 4)` and `reference (4,)` (default
    identity); returns `(...)`."""
    # <q, identity> is q_w: read it instead of multiplying the other three components by 0
    dot = quat[..., 0] if reference is None else np.einsum("...i,i->...", quat, reference)
    dot = np.abs(dot) / np.sqrt(_sum_sq(quat, "...i->..."))
    return 2.0 * np.arccos(np.clip(dot, 0.0, 1.0))


def _sum_sq(x: np.ndarray, spec: str) -> np.ndarray:
    """Sum of squares of `x` over the axes `spec` drops (einsum: no squared temporary)."""
    lhs, out = spec.split("->")
    return np.einsum(f"{lhs},{lhs}->{out}", x, x)


def contact_mismatch(touching: np.ndarray, plan: ContactPlan) -> np.ndarray:
    """I_C of Eq. (3) for every sample, step and foot.

    Args:
        touching: `(N, T, n_ee, n_patches)` bool, foot i touches patch j at step t.
        plan: contact plan with indices into the same patch order.

    Returns:
        `(N, T, n_ee)` bool, true where the realized contact disagrees with the plan.
    """
    planned_patch = plan.patch[..., None] == np.arange(touching.shape[-1])  # (T, n_ee, n_patches), one-hot
    on_planned = (touching & planned_patch).any(axis=-1)
    return np.where(plan.contact[None], ~on_planned, touching.any(axis=-1))


def realized_patch(touching: np.ndarray) -> np.ndarray:
    """`(…, n_patches)` bool -> `(…)` int: the first touched patch, or -1."""
    return np.where(touching.any(axis=-1), np.argmax(touching, axis=-1), -1)


def evaluate(qpos: np.ndarray, qvel: np.ndarray, ctrl: np.ndarray, touching: np.ndarray,
             forbidden_contacts: np.ndarray, diverged: np.ndarray, plan: ContactPlan,
             reference: Reference, weights: CostConfig) -> CostBreakdown:
    """Cost of every sample.

    Args:
        qpos: `(N, T, nq)` states x_1..x_T (the base's free joint first: position, quaternion; then joints).
        qvel: `(N, T, nv)`.
        ctrl: `(N, T, nu)` controls u_0..u_{T-1}.
        touching: `(N, T, n_ee, n_patches)` bool.
        forbidden_contacts: `(N, T)` number of robot bodies touching a forbidden patch.
        diverged: `(N,)` bool; those samples get an infinite total.
        plan: contact plan (indices in the scene's patch order).
        reference: tracking references.
        weights: cost weights.
    """
    w = weights
    run = w.running_scale
    pos, quat, joints = qpos[..., BASE_POS], qpos[..., BASE_QUAT], qpos[..., JOINT_QPOS]
    lin_vel, ang_vel, joint_vel = qvel[..., BASE_LIN_VEL], qvel[..., BASE_ANG_VEL], qvel[..., JOINT_QVEL]
    tilt = orientation_error(quat)
    n = qpos.shape[0]
    terms = np.empty((n, len(TERMS)))
    squared = w.norm == "squared"

    def size(x: np.ndarray, spec: str) -> np.ndarray:
        """Per sample: the sum over the steps of |x|^2 (`_sum_sq(x, spec)`), or of |x| (l2 norm)."""
        if squared:
            return _sum_sq(x, spec)
        lhs = spec.split("->")[0]
        per = "nt" if "t" in lhs else "n"
        norms = np.sqrt(_sum_sq(x, f"{lhs}->{per}"))
        return norms.sum(-1) if per == "nt" else norms

    dv = lin_vel - reference.velocity
    terms[:, 0] = run * w.height * size(pos[..., 2] - reference.height, "nt->n")
    terms[:, 1] = run * w.orientation * size(tilt, "nt->n")
    terms[:, 2] = run * w.joints * size(joints - reference.joints, "ntj->n")
    if squared:
        terms[:, 3] = run * np.einsum("ntk,ntk,k->n", dv, dv, np.asarray(w.lin_vel))
    else:  # the weights scale the components inside the norm: |diag(w) dv|
        terms[:, 3] = run * size(dv * np.asarray(w.lin_vel), "ntk->n")
    terms[:, 4] = run * w.ang_vel * size(ang_vel, "ntk->n")
    terms[:, 5] = run * w.joint_vel * size(joint_vel, "ntj->n")
    terms[:, 6] = run * w.ctrl * size(ctrl - reference.ctrl, "ntj->n")
    terms[:, 7] = w.terminal_position * size(pos[:, -1] - reference.goal, "nk->n")
    terms[:, 8] = w.terminal_orientation * size(tilt[:, -1], "n->n")
    terms[:, 9] = w.terminal_joints * size(joints[:, -1] - reference.joints, "nj->n")
    mismatch = contact_mismatch(touching, plan)
    contact_errors = mismatch.sum((-1, -2))
    terms[:, 10] = w.contact * contact_errors
    terms[:, 11] = w.forbidden * forbidden_contacts.sum(-1)
    terms[:, 12] = run * w.position * size(pos - reference.path, "ntk->n") if w.position else 0.0
    total = terms.sum(-1)
    bad = diverged | ~np.isfinite(total)
    total[bad] = np.inf
    return CostBreakdown(terms, total, contact_errors, mismatch)
