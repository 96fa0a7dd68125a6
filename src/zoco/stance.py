"""The settled initial stance every task starts from.

With Kp = 30 and no gravity compensation the Go2 sags far below its home height and its rear
legs fold; the home keyframe also starts the feet inside the floor. So zoco never starts from
the keyframe directly. It places the robot with its feet just touching the start patch, then
runs a slow integral action on the servo targets (u += ki (q_home - q) every step) until the
joints hold the home angles, and finally holds those targets fixed and lets the robot come to
rest. The result is a physically consistent equilibrium of the PD-controlled robot:

- `ctrl`: the servo targets that hold the stance (home angles plus gravity compensation), used
  as the CEM's initial mean and as the control-regularization reference;
- `joints` and `height`: the joint angles and base height (world z) the robot actually holds,
  used as the cost's nominal joint positions and nominal height;
- `state` and `warmstart`: the full physics state and the constraint solver's warm start, which
  every rollout restores so that all samples start identically.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from zoco import robot
from zoco.scene import CompiledScene

STATE_SPEC = mujoco.mjtState.mjSTATE_FULLPHYSICS


@dataclass(frozen=True)
class Stance:
    """A settled stance. Arrays: `state (nstate,)`, `warmstart (nv,)`, `ctrl (nu,)`, `joints (nu,)`."""

    state: np.ndarray
    warmstart: np.ndarray
    ctrl: np.ndarray
    joints: np.ndarray
    height: float
    base_pos: np.ndarray
    residual_speed: float

    def data(self, model: mujoco.MjModel) -> mujoco.MjData:
        """A new MjData of `model` in this stance, solver warm start included."""
        data = mujoco.MjData(model)
        mujoco.mj_setState(model, data, self.state, STATE_SPEC)
        data.qacc_warmstart[:] = self.warmstart
        return data


def settle(compiled: CompiledScene, integral_gain: float = 0.01, integral_time: float = 2.0,
           hold_time: float = 2.0) -> Stance:
    """Settle the Go2 on the scene's start patch (see module docstring).

    Args:
        compiled: the compiled scene.
        integral_gain: per-step gain of the integral action on the servo targets.
        integral_time: simulated seconds of integral action.
        hold_time: simulated seconds with the targets held fixed afterwards.
    """
    model = compiled.model
    scene = compiled.scene
    data = mujoco.MjData(model)
    ground = scene.patch(scene.start_patch).top_height()
    data.qpos[:2] = scene.start_xy
    data.qpos[3:7] = (1, 0, 0, 0)
    data.qpos[7:] = robot.HOME_JOINTS
    mujoco.mj_kinematics(model, data)
    lowest_foot = min(data.geom_xpos[g, 2] for g in compiled.foot_geoms) - robot.FOOT_RADIUS
    data.qpos[2] += ground - lowest_foot + 1e-4

    ctrl = robot.HOME_JOINTS.copy()
    for _ in range(round(integral_time / model.opt.timestep)):
        data.ctrl[:] = ctrl
        mujoco.mj_step(model, data)
        ctrl += integral_gain * (robot.HOME_JOINTS - data.qpos[7:])
    data.ctrl[:] = ctrl
    for _ in range(round(hold_time / model.opt.timestep)):
        mujoco.mj_step(model, data)
    if not np.all(np.isfinite(data.qpos)):
        raise RuntimeError("the robot did not settle: the simulation diverged")

    data.time = 0.0
    state = np.empty(mujoco.mj_stateSize(model, STATE_SPEC))
    mujoco.mj_getState(model, data, state, STATE_SPEC)
    return Stance(
        state=state,
        warmstart=data.qacc_warmstart.copy(),
        ctrl=ctrl,
        joints=data.qpos[7:].copy(),
        height=float(data.qpos[2]),
        base_pos=data.qpos[:3].copy(),
        residual_speed=float(np.abs(data.qvel).max()),
    )
