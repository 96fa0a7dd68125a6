"""MuJoCo XLA (MJX) rollouts: `jit(vmap(scan(step)))` over the samples, on any JAX device.

Same model, same initial state and warm start, same step alignment as `CpuRollout`: MJX also
collides before it integrates, so the contacts found during step k describe the state before it;
the backend simulates T + 1 steps (last control repeated) and pairs state row t with the contacts
of step t + 1.

Contacts are read from MJX's contact list (geom pair, distance, margin) and matched against the
scene's own ``found`` contact sensors (their object and reference ids), so `touching` and
`robot_contacts` mean exactly what the CPU backend's sensors report: a contact counts when
``dist < includemargin``, as in C MuJoCo's contact list.

Precision: x64 by default when JAX runs on the CPU (then MJX matches C MuJoCo to ~1e-15 over short
horizons), float32 on a GPU (speed; trajectories then drift from C MuJoCo at float32 round-off,
amplified by contact events). `jax_enable_x64` is process-wide: it is set when the backend is built.

One deviation from stock MJX (3.17), kept so that MJX reproduces C MuJoCo: with the implicitfast
integrator, C MuJoCo drops the velocity derivative of actuators whose force is clamped by
forcerange (`mjd_actuator_vel`), MJX does not; with the Go2's +-24 N m limit this changed qpos by
~6e-3 after two steps. The backend zeroes the kv term of saturated actuators for the integration
(`_implicitfast_step`).

XLA's CPU runtime (jax 0.10) deadlocks on this rollout, every thread parked and none working, for
N >= 256 with its concurrency-optimized scheduler; the module turns that scheduler off through
``XLA_FLAGS`` before JAX starts its CPU backend (XLA reads the flags once per process, so import
this module, or set the flag yourself, before anything else initializes JAX). The flag is
CPU-only; an explicit setting in ``XLA_FLAGS`` is left as it is.
"""

from __future__ import annotations

import functools
import os
import time
from dataclasses import dataclass

_SCHEDULER_FLAG = "xla_cpu_enable_concurrency_optimized_scheduler"
if _SCHEDULER_FLAG not in os.environ.get("XLA_FLAGS", ""):
    os.environ["XLA_FLAGS"] = f"{os.environ.get('XLA_FLAGS', '')} --{_SCHEDULER_FLAG}=false".strip()

import jax  # after XLA_FLAGS
import numpy as np
from jax import numpy as jp
from mujoco import mjx

from zoco.rollout.base import DIVERGENCE_LIMIT, RolloutBackend, RolloutResult
from zoco.rollout.contacts import found_sensor_table, unpack_found


def gpu_available() -> bool:
    """Whether JAX sees a GPU."""
    try:
        return bool(jax.devices("gpu"))
    except RuntimeError:  # no GPU platform installed or initialized
        return False


class MjxRollout(RolloutBackend):
    """Rollouts with MJX.

    Args (beyond `RolloutBackend`'s; `threads` is ignored):
        x64: double precision; None: on when JAX's default device is a CPU.

    Attributes:
        compile_time_s: seconds spent compiling, per batch size N (0.0 where another backend with the
            same model layout, horizon and precision had already compiled it).
    """

    name = "mjx"

    def __init__(self, compiled, stance, horizon, threads=None, x64: bool | None = None):
        super().__init__(compiled, stance, horizon, threads)
        self.x64 = jax.default_backend() == "cpu" if x64 is None else x64
        jax.config.update("jax_enable_x64", self.x64)
        model = compiled.model
        try:
            self._mx = mjx.put_model(model)
        except NotImplementedError as err:
            raise ValueError(f"MJX does not support this model: {err}") from None
        self._d0 = mjx.put_data(model, stance.data(model))
        self._sensors = _ContactSensors.of(compiled)
        self._dtype = jp.float64 if self.x64 else jp.float32
        self.compile_time_s: dict[int, float] = {}
        device = jax.devices()[0]
        self.device = f"{device} {device.device_kind}" if device.platform == "gpu" else str(device)

    def _executable(self, n: int) -> jax.stages.Compiled:
        """The rollout compiled for batch size `n`, shared by every backend with the same model layout."""
        spec = jax.ShapeDtypeStruct((n, self.horizon + 1, self.compiled.model.nu), self._dtype)
        leaves, tree = jax.tree.flatten((self._mx, self._d0))
        # The treedef holds MJX's static (numpy) model fields by content; leaves only matter by type.
        key = (tree, tuple((x.shape, x.dtype) for x in leaves), self._sensors, spec.shape, spec.dtype)
        if key not in _EXECUTABLES:
            t0 = time.perf_counter()
            _EXECUTABLES[key] = _rollout.lower(self._mx, self._d0, spec, self._sensors).compile()
            self.compile_time_s[n] = time.perf_counter() - t0
        self.compile_time_s.setdefault(n, 0.0)
        return _EXECUTABLES[key]

    def compile(self, n: int) -> float:
        """Compile for batch size `n` ahead of the first rollout; returns the compile time (s), 0 if cached."""
        self._executable(n)
        return self.compile_time_s[n]

    def rollout(self, ctrl: np.ndarray) -> RolloutResult:
        self._check_controls(ctrl)
        n, horizon, _ = ctrl.shape
        padded = np.concatenate([ctrl, ctrl[:, -1:]], axis=1)
        executable = self._executable(n)
        start = time.perf_counter()
        out = jax.block_until_ready(executable(self._mx, self._d0, jp.asarray(padded, self._dtype)))
        self.stepping_time += time.perf_counter() - start
        qpos, qvel, found, bad = jax.device_get(out)
        qpos, qvel = np.asarray(qpos[:, :horizon], float), np.asarray(qvel[:, :horizon], float)
        touching, robot_contacts = unpack_found(self.compiled, found[:, 1:])
        diverged = bad[:, :horizon].any(-1) | ~(np.isfinite(qpos).all((-1, -2)) & np.isfinite(qvel).all((-1, -2)))
        return RolloutResult(qpos, qvel, touching, robot_contacts, diverged)

    def describe(self) -> str:
        return f"mjx ({self.device}, {'x64' if self.x64 else 'float32'})"


_EXECUTABLES: dict[tuple, jax.stages.Compiled] = {}


@functools.partial(jax.jit, static_argnums=3)
def _rollout(mx: mjx.Model, d0: mjx.Data, ctrl: jax.Array, sensors: _ContactSensors):
    """`ctrl (N, T + 1, nu)` from `d0` -> qpos `(N, T + 1, nq)`, qvel `(N, T + 1, nv)`, found `(N, T + 1, S)`,
    bad `(N, T + 1)` (row k: after step k + 1)."""
    step = _implicitfast_step if mx.opt.integrator == mjx.IntegratorType.IMPLICITFAST else mjx.step

    def body(d, u):
        new = step(mx, d.replace(ctrl=u))
        # MJX returns int64 contact ids under x64 where put_data made int32: keep the carry's types.
        new = jax.tree.map(lambda a, b: a.astype(b.dtype), new, d)
        bad = jp.stack([_bad(new.qpos), _bad(new.qvel), _bad(new.qacc)]).any()
        return new, (new.qpos, new.qvel, sensors.found(new), bad)

    return jax.vmap(lambda c: jax.lax.scan(body, d0, c)[1])(ctrl)


def _bad(x: jax.Array) -> jax.Array:
    return ~jp.all(jp.isfinite(x) & (jp.abs(x) < DIVERGENCE_LIMIT))


def _implicitfast_step(mx: mjx.Model, d: mjx.Data) -> mjx.Data:
    """`mjx.step` for implicitfast, with C MuJoCo's rule for saturated actuators (module docstring)."""
    d = mjx.forward(mx, d)
    lo, hi = mx.actuator_forcerange[:, 0], mx.actuator_forcerange[:, 1]
    force = d.actuator_force
    clamped = jp.asarray(mx.actuator_forcelimited) & ((force <= lo) | (force >= hi))
    keep = jp.where(clamped, 0.0, 1.0)
    integration_model = mx.replace(actuator_biasprm=mx.actuator_biasprm.at[:, 2].multiply(keep),
                                   actuator_gainprm=mx.actuator_gainprm.at[:, 2].multiply(keep))
    return mjx.implicit(integration_model, d)


@dataclass(frozen=True)
class _ContactSensors:
    """`found_sensor_table` as tuples (hashable: a jit static argument), evaluated on MJX's contact list.

    Sensor s matches a contact when one geom is its object (a geom, or any geom of a body), the
    other its reference geom, and the contact's normal out of the reference passes its face check;
    its value is the number of matching contacts.
    """

    obj_body: tuple[int, ...]
    obj_id: tuple[int, ...]
    ref_id: tuple[int, ...]
    geom_body: tuple[int, ...]
    face_normal: tuple[tuple[float, float, float], ...]
    min_cos: tuple[float, ...]

    @classmethod
    def of(cls, compiled) -> _ContactSensors:
        table = found_sensor_table(compiled)
        face_normal, min_cos = table.pop("face_normal"), table.pop("min_cos")
        return cls(**{k: tuple(int(x) for x in v) for k, v in table.items()},
                   face_normal=tuple(tuple(float(x) for x in n) for n in face_normal),
                   min_cos=tuple(float(x) for x in min_cos))

    def found(self, d: mjx.Data) -> jax.Array:
        """`(S,)` int32 number of contacts matching each sensor."""
        contact = d._impl.contact  # MJX keeps the contact list in its implementation data
        geom = contact.geom  # (C, 2)
        active = contact.dist < contact.includemargin  # (C,)
        body = jp.asarray(self.geom_body)[jp.maximum(geom, 0)]  # (C, 2)
        obj_body = np.array(self.obj_body, bool)[:, None]
        obj_id, ref_id = np.array(self.obj_id)[:, None], np.array(self.ref_id)[:, None]
        obj = [jp.where(obj_body, body[None, :, k], geom[None, :, k]) == obj_id for k in (0, 1)]
        ref = [geom[None, :, k] == ref_id for k in (0, 1)]
        # The normal points from geom 0 to geom 1: out of the reference when the reference is geom 0.
        along = jp.asarray(self.face_normal, contact.frame.dtype) @ contact.frame[:, 0].T  # (S, C)
        min_cos = np.array(self.min_cos)[:, None]
        on_face = [along >= min_cos, -along >= min_cos]
        match = ((obj[0] & ref[1] & on_face[1]) | (obj[1] & ref[0] & on_face[0])) & active[None]  # (S, C)
        return match.sum(-1, dtype=jp.int32)
