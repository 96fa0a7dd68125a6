"""MuJoCo Warp rollouts: N worlds stepped together on a Warp device (a CUDA GPU, or Warp's CPU device).

Same model, initial state, warm start and step alignment as `CpuRollout`: MuJoCo Warp collides
before it integrates, so the backend steps T + 1 times (last control repeated) and pairs state row
t with the contacts found during step t + 1. After every step a small kernel copies qpos and qvel
into a history buffer and counts, for each of the scene's ``found`` contact sensors, the contacts
in MuJoCo Warp's contact list that match it (``dist < includemargin``, as in C MuJoCo's list), so
`touching` and `robot_contacts` mean what the CPU backend's sensors report.

On a CUDA device the T + 1 steps are captured once into a CUDA graph per batch size N and replayed
for every rollout. MuJoCo Warp computes in float32.
"""

from __future__ import annotations

import time

import numpy as np
import warp as wp

# Quiet Warp's banner and its line per loaded kernel module; set before anything initializes Warp.
wp.config.log_level = max(wp.config.log_level, wp.LOG_WARNING)

import mujoco_warp as mjw

from zoco.rollout.base import DIVERGENCE_LIMIT, RolloutBackend, RolloutResult
from zoco.rollout.contacts import found_sensor_table, unpack_found

# State that a rollout restores in every world (the rest of Data is recomputed by each step).
_STATE_FIELDS = ("time", "qpos", "qvel", "act", "qacc_warmstart", "history", "plastic")


def cuda_available() -> bool:
    """Whether Warp sees a CUDA device."""
    wp.init()
    return wp.get_cuda_device_count() > 0


@wp.kernel
def _record(step: int, qpos: wp.array2d(dtype=float), qvel: wp.array2d(dtype=float),
            qacc: wp.array2d(dtype=float), qpos_out: wp.array3d(dtype=float), qvel_out: wp.array3d(dtype=float),
            bad_out: wp.array2d(dtype=int)):
    """Per world: copy the state after `step` and flag NaN or huge values (dim: nworld)."""
    w = wp.tid()
    bad = int(0)  # noqa: UP018  (Warp: int(0) declares a variable the loops may reassign)
    for i in range(qpos.shape[1]):
        x = qpos[w, i]
        qpos_out[step, w, i] = x
        if not (wp.abs(x) < DIVERGENCE_LIMIT):  # also true for NaN
            bad = 1
    for i in range(qvel.shape[1]):
        x = qvel[w, i]
        qvel_out[step, w, i] = x
        if not (wp.abs(x) < DIVERGENCE_LIMIT and wp.abs(qacc[w, i]) < DIVERGENCE_LIMIT):
            bad = 1
    bad_out[step, w] = bad


@wp.kernel
def _count_contacts(step: int, nacon: wp.array(dtype=int), geom: wp.array(dtype=wp.vec2i),
                    dist: wp.array(dtype=float), includemargin: wp.array(dtype=float),
                    frame: wp.array(dtype=wp.mat33), worldid: wp.array(dtype=int), geom_body: wp.array(dtype=int),
                    obj_body: wp.array(dtype=int), obj_id: wp.array(dtype=int), ref_id: wp.array(dtype=int),
                    face_normal: wp.array(dtype=wp.vec3), min_cos: wp.array(dtype=float),
                    found: wp.array3d(dtype=int)):
    """Per contact: add one to every sensor it matches, `found (T + 1, nworld, S)` (dim: naconmax)."""
    c = wp.tid()
    if c >= nacon[0] or not (dist[c] < includemargin[c]):
        return
    g = geom[c]
    if g[0] < 0 or g[1] < 0:  # flex contacts: not about geoms
        return
    normal = frame[c][0]  # from geom 0 to geom 1
    for s in range(obj_id.shape[0]):
        o0 = g[0]
        o1 = g[1]
        if obj_body[s] != 0:
            o0 = geom_body[g[0]]
            o1 = geom_body[g[1]]
        along = wp.dot(normal, face_normal[s])  # the normal out of the reference when it is geom 0
        if (o0 == obj_id[s] and g[1] == ref_id[s] and -along >= min_cos[s]) or (
                o1 == obj_id[s] and g[0] == ref_id[s] and along >= min_cos[s]):
            wp.atomic_add(found, step, worldid[c], s, 1)


def sensor_arrays(compiled) -> dict[str, wp.array]:
    """`found_sensor_table` as Warp arrays on the current device."""
    table = found_sensor_table(compiled)
    arrays = {k: wp.array(table.pop(k), dtype=dtype) for k, dtype in (("face_normal", wp.vec3), ("min_cos", float))}
    return {**arrays, **{k: wp.array(v, dtype=int) for k, v in table.items()}}


def count_inputs(step: int, d: mjw.Data, sensors: dict[str, wp.array]) -> list:
    """`_count_contacts`'s inputs for the contacts in `d` after `step`."""
    c = d.contact
    return [step, d.nacon, c.geom, c.dist, c.includemargin, c.frame, c.worldid,
            *(sensors[k] for k in ("geom_body", "obj_body", "obj_id", "ref_id", "face_normal", "min_cos"))]


class WarpRollout(RolloutBackend):
    """Rollouts with MuJoCo Warp.

    Args (beyond `RolloutBackend`'s; `threads` is ignored):
        device: Warp device ("cuda:0", "cpu"); None: Warp's default (a GPU when there is one).
        nconmax: contacts allocated per world; None: MuJoCo Warp's default for the model.

    Attributes:
        compile_time_s: wall time of `compile(n)` per batch size N: kernel compilation (or loading
            from Warp's kernel cache), CUDA graph capture and one rollout.
    """

    name = "warp"

    def __init__(self, compiled, stance, horizon, threads=None, device: str | None = None,
                 nconmax: int | None = None):
        super().__init__(compiled, stance, horizon, threads)
        wp.init()
        self.device = wp.get_device(device)
        model = compiled.model
        self._data0 = stance.data(model)
        self._nconmax = nconmax
        with wp.ScopedDevice(self.device):
            self._m = mjw.put_model(model)
            self._sensors = sensor_arrays(compiled)
        self._batch = 0
        self._graph = None
        self.compile_time_s: dict[int, float] = {}

    def _allocate(self, n: int) -> None:
        if n == self._batch:
            return
        model, steps = self.compiled.model, self.horizon + 1
        with wp.ScopedDevice(self.device):
            self._d = mjw.put_data(model, self._data0, nworld=n, nconmax=self._nconmax)
            initial = mjw.put_data(model, self._data0, nworld=n, nconmax=self._nconmax)
            self._initial = [(getattr(self._d, f), getattr(initial, f)) for f in _STATE_FIELDS
                             if hasattr(self._d, f) and getattr(self._d, f).size]
            self._ctrl = wp.zeros((steps, n, model.nu), dtype=float)
            self._qpos = wp.zeros((steps, n, model.nq), dtype=float)
            self._qvel = wp.zeros((steps, n, model.nv), dtype=float)
            self._bad = wp.zeros((steps, n), dtype=int)
            self._found = wp.zeros((steps, n, self._sensors["obj_id"].shape[0]), dtype=int)
        self._batch, self._graph = n, None

    def _simulate(self) -> None:
        """Restore the stance in every world and step T + 1 times, recording (capturable)."""
        for dst, src in self._initial:
            wp.copy(dst, src)
        self._found.zero_()
        d, s, n = self._d, self._sensors, self._batch
        for k in range(self.horizon + 1):
            wp.copy(d.ctrl, self._ctrl[k])
            mjw.step(self._m, d)
            wp.launch(_record, dim=n, inputs=[k, d.qpos, d.qvel, d.qacc], outputs=[self._qpos, self._qvel, self._bad])
            wp.launch(_count_contacts, dim=d.contact.dist.shape[0], inputs=count_inputs(k, d, s), outputs=[self._found])

    def _run(self) -> None:
        with wp.ScopedDevice(self.device):
            if not self.device.is_cuda:
                self._simulate()
                return
            if self._graph is None:
                self._simulate()  # compiles (or loads) every kernel before capture
                with wp.ScopedCapture() as capture:
                    self._simulate()
                self._graph = capture.graph
            wp.capture_launch(self._graph)

    def compile(self, n: int) -> float:
        """Warm up for batch size `n`: compile (or load) the kernels, capture the CUDA graph and run one
        rollout of the stance controls; returns its wall time (s)."""
        t0 = time.perf_counter()
        self.rollout(np.broadcast_to(self.stance.ctrl, (n, self.horizon, self.compiled.model.nu)))
        self.compile_time_s[n] = time.perf_counter() - t0
        return self.compile_time_s[n]

    def rollout(self, ctrl: np.ndarray) -> RolloutResult:
        self._check_controls(ctrl)
        n, horizon, _ = ctrl.shape
        self._allocate(n)
        steps = np.concatenate([ctrl, ctrl[:, -1:]], axis=1).transpose(1, 0, 2)  # (T + 1, N, nu)
        self._ctrl.assign(np.ascontiguousarray(steps, dtype=np.float32))
        start = time.perf_counter()
        self._run()
        wp.synchronize_device(self.device)
        self.stepping_time += time.perf_counter() - start
        # (T + 1, N, ·) -> (N, T, ·); contacts of step t + 1 describe state row t.
        qpos = self._qpos.numpy()[:horizon].transpose(1, 0, 2).astype(float)
        qvel = self._qvel.numpy()[:horizon].transpose(1, 0, 2).astype(float)
        found = self._found.numpy()[1:].transpose(1, 0, 2)
        touching, robot_contacts = unpack_found(self.compiled, found)
        diverged = self._bad.numpy()[:horizon].any(0).astype(bool)
        return RolloutResult(qpos, qvel, touching, robot_contacts, diverged)

    def describe(self) -> str:
        name = f"{self.device.alias} {self.device.name}" if self.device.is_cuda else self.device.alias
        return f"warp ({name}, float32)"

