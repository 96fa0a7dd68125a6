"""The settled initial stance every task starts from.

With the paper's Kp = 30 and no gravity compensation the Go2 sags far below its home height and
its rear legs fold; its home keyframe also starts the feet inside the floor. So zoco never starts
from the home pose directly. It places the robot upright in its home pose with its lowest
end-effector just touching the start patch, then runs a slow integral action on the servo targets
(u += ki (q_home - q) every step) until the joints hold the home angles, and finally holds those
targets fixed and lets the robot come to rest. The result is a physically consistent equilibrium of
the PD-controlled robot:

- `ctrl`: the servo targets that hold the stance (home angles plus gravity compensation), used
  as the optimizer's initial mean and as the control-regularization reference;
- `joints` and `height`: the joint angles and base height (world z) the robot actually holds,
  used as the cost's nominal joint positions and nominal height;
- `state` and `warmstart`: the full physics state and the constraint solver's warm start, which
  every rollout restores so that all samples start identically.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from zoco.robots.base import BASE_POS, BASE_QUAT, JOINT_QPOS
from zoco.scenes.compile import CompiledScene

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
    """Settle the robot on the scene's start patch (see module docstring).

    Args:
        compiled: the compiled scene.
        integral_gain: per-step gain of the integral action on the servo targets.
        integral_time: simulated seconds of integral action.
        hold_time: simulated seconds with the targets held fixed afterwards.
    """
    model, scene, robot = compiled.model, compiled.scene, compiled.robot
    data = mujoco.MjData(model)
    ground = scene.patch(scene.start_patch).top_height()
    data.qpos[:2] = scene.start_xy
    data.qpos[BASE_QUAT] = (1, 0, 0, 0)
    data.qpos[JOINT_QPOS] = robot.home_joints
    mujoco.mj_kinematics(model, data)
    data.qpos[2] += ground - robot.lowest_ee_point(model, data) + 1e-4

    home, joints = robot.home_ctrl, robot.actuated_qpos
    ctrl = home.copy()
    for _ in range(round(integral_time / model.opt.timestep)):
        data.ctrl[:] = ctrl
        mujoco.mj_step(model, data)
        ctrl += integral_gain * (home - data.qpos[joints])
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
        joints=data.qpos[JOINT_QPOS].copy(),
        height=float(data.qpos[2]),
        base_pos=data.qpos[BASE_POS].copy(),
        residual_speed=float(np.abs(data.qvel).max()),
    )
