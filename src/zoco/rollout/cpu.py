"""CPU rollouts on MuJoCo's threaded C rollout (`mujoco.rollout.Rollout`).

Every sample starts from the stance's full physics state *and* its constraint-solver warm start
(`initial_warmstart`), so a sample's trajectory does not depend on which thread ran it or what
that thread simulated before: results are bit-identical for any thread count.

The ``found`` contact sensors are evaluated inside `mj_step` before integration, so the sensor
row recorded after step k describes the state *before* step k. The backend therefore simulates
T + 1 steps (the last control repeated) and pairs state row t with sensor row t + 1.
"""

from __future__ import annotations

import time

import mujoco
import numpy as np
from mujoco import rollout as mj_rollout

from zoco.rollout.base import RolloutBackend, RolloutResult
from zoco.stance import STATE_SPEC


class CpuRollout(RolloutBackend):
    name = "cpu"

    def __init__(self, compiled, stance, horizon, threads=None):
        super().__init__(compiled, stance, horizon, threads)
        model = compiled.model
        self._model = model
        self._datas = [mujoco.MjData(model) for _ in range(self.threads)]
        self._pool = mj_rollout.Rollout(nthread=self.threads)
        self._nstate = mujoco.mj_stateSize(model, STATE_SPEC)
        self._batch = 0
        self.restart(stance)

    def restart(self, stance):
        self.stance = stance
        if self._batch:
            self._initial[:] = stance.state
            self._warmstart[:] = stance.warmstart
        self._expected_time = stance.state[0] + self._model.opt.timestep * np.arange(1, self.horizon + 2)

    def _allocate(self, n: int) -> None:
        if n == self._batch:
            return
        model, steps = self._model, self.horizon + 1
        self._initial = np.ascontiguousarray(np.broadcast_to(self.stance.state, (n, self._nstate)))
        self._warmstart = np.ascontiguousarray(np.broadcast_to(self.stance.warmstart, (n, model.nv)))
        self._control = np.empty((n, steps, model.nu))
        self._state = np.empty((n, steps, self._nstate))
        self._sensordata = np.empty((n, steps, model.nsensordata))
        self._batch = n

    def control_buffer(self, n: int) -> np.ndarray:
        self._allocate(n)
        return self._control[:, :self.horizon]

    def rollout(self, ctrl: np.ndarray) -> RolloutResult:
        self._check_controls(ctrl)
        n, horizon, _ = ctrl.shape
        self._allocate(n)
        if ctrl.base is not self._control:
            self._control[:, :horizon] = ctrl
        self._control[:, horizon] = ctrl[:, -1]
        start = time.perf_counter()
        self._pool.rollout(
            [self._model] * n, self._datas, self._initial, self._control,
            control_spec=mujoco.mjtState.mjSTATE_CTRL.value, skip_checks=True, nstep=horizon + 1,
            initial_warmstart=self._warmstart, state=self._state, sensordata=self._sensordata,
        )
        self.stepping_time += time.perf_counter() - start
        return self._unpack(horizon)

    def _unpack(self, horizon: int) -> RolloutResult:
        model, compiled = self._model, self.compiled
        states = self._state[:, :horizon]
        qpos = states[..., 1:1 + model.nq]
        qvel = states[..., 1 + model.nq:1 + model.nq + model.nv]
        touching, robot_contacts = compiled.read_contacts(self._sensordata[:, 1:])
        # MuJoCo resets a simulation whose state turns non-finite or huge to qpos0 and time 0 at
        # the next step, so the clock of the T + 1 simulated steps flags any divergence in x_1..x_T.
        clock_ok = np.abs(self._state[..., 0] - self._expected_time).max(-1) < 1e-6
        return RolloutResult(qpos, qvel, touching, robot_contacts, ~clock_ok)

    def close(self) -> None:
        if self._pool is not None:
            self._pool.close()
            self._pool = None
