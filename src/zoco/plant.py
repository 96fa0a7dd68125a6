"""The plant: a second simulation of a problem's robot and scene that stands for the real system,
changed by the perturbations of a perturb file, and open-loop replays of trajectories on it.

Perturbations (`PerturbConfig`; all off by default, and then a replay is bit for bit the solve's
own rollout of the same controls):

- ``friction``: a scale of the sliding friction of each named patch (its contact pairs);
- ``payload``: mass added to the base, as a share of the robot's mass (0.2: 20 %);
- ``mass_scale``: every robot body's mass and inertia scaled;
- ``gain_scale``: every servo's stiffness and damping scaled;
- ``pushes``: impulses (N s, world frame) on a body (the base by default) at a time, each given
  over the one control step that contains that time;
- ``delay``: the servos get each target this many control steps late (the stance's targets before);
- ``qpos_noise``, ``qvel_noise``: std of the Gaussian noise on the state the plant lets a planner
  see (`Plant.observe`).

Every number but ``delay`` may be a range ``[low, high]``: a file then describes a family of plants,
`PerturbConfig.draw` picks one (uniformly, every range in one fixed order: friction, the single
numbers, pushes) and a seed fixes the draws.
"""

from __future__ import annotations

import copy
import math
from collections import deque
from dataclasses import dataclass
from typing import Annotated, Any, Union

import mujoco
import numpy as np
from pydantic import Field, PlainSerializer, PlainValidator, ValidationError, field_validator

from zoco.cost import contact_mismatch
from zoco.errors import ConfigError
from zoco.files import read_data_file, short
from zoco.metrics import FALLEN
from zoco.problem import Problem
from zoco.robots.base import BASE_POS
from zoco.settings import Strict, problems
from zoco.stance import STATE_SPEC


def _as_range(value: Any) -> float | tuple[float, float]:
    """A number, or [low, high] with low <= high, every bound finite; ValueError otherwise."""
    def number(x: Any) -> bool:
        return isinstance(x, (int, float)) and not isinstance(x, bool)

    if number(value):
        bounds = (float(value),)
    elif isinstance(value, (list, tuple)) and len(value) == 2 and all(number(x) for x in value):
        bounds = (float(value[0]), float(value[1]))
    else:
        raise ValueError(f"expected a number or a range [low, high], got {short(value)}")
    if not all(math.isfinite(x) for x in bounds):
        raise ValueError(f"must be finite, got {short(value)}")
    if len(bounds) == 2 and bounds[0] > bounds[1]:
        raise ValueError(f"a range [low, high] needs low <= high, got {list(bounds)}")
    return bounds[0] if len(bounds) == 1 else bounds


Range = Annotated[Union[float, tuple[float, float]], PlainValidator(_as_range),
                  PlainSerializer(lambda v: list(v) if isinstance(v, tuple) else v)]
"""A number, or [low, high] to draw from uniformly."""


def _at_least(value: Range, low: float, strict: bool) -> Range:
    for bound in (value if isinstance(value, tuple) else (value,)):
        if bound < low or (strict and bound == low):
            raise ValueError(f"must be {'>' if strict else '>='} {low:g}, got {bound:g}")
    return value


def _pick(value: Range, rng: np.random.Generator) -> float:
    return float(rng.uniform(*value)) if isinstance(value, tuple) else float(value)


class Push(Strict):
    """An impulse on a robot body."""

    time: Range = Field(description="seconds from the start of the trajectory")
    impulse: tuple[Range, Range, Range] = Field(description="N s, world frame")
    body: str | None = Field(None, description="a robot body's name; default: the base")

    _time = field_validator("time")(lambda v: _at_least(v, 0.0, False))


class PerturbConfig(Strict):
    """How the plant differs from the model the trajectory was optimized on (module docstring)."""

    friction: dict[str, Range] = Field(default_factory=dict, description="patch -> scale of its sliding friction")
    payload: Range = Field(0.0, description="mass added to the base, as a share of the robot's mass")
    mass_scale: Range = Field(1.0, description="scale of every robot body's mass and inertia")
    gain_scale: Range = Field(1.0, description="scale of every servo's stiffness and damping")
    pushes: list[Push] = Field(default_factory=list)
    delay: int = Field(0, ge=0, le=1000, description="control delay, in control steps")
    qpos_noise: Range = Field(0.0, description="std of the noise on the observed qpos (m, rad)")
    qvel_noise: Range = Field(0.0, description="std of the noise on the observed qvel (m/s, rad/s)")

    _scales = field_validator("mass_scale", "gain_scale")(lambda v: _at_least(v, 0.0, True))
    _shares = field_validator("payload", "qpos_noise", "qvel_noise")(lambda v: _at_least(v, 0.0, False))
    _friction = field_validator("friction")(lambda v: {k: _at_least(s, 0.0, True) for k, s in v.items()})

    @property
    def fixed(self) -> bool:
        """Whether no number is a range (one plant, not a family)."""
        numbers = [*self.friction.values(), *(getattr(self, name) for name in _SCALARS),
                   *(x for push in self.pushes for x in (push.time, *push.impulse))]
        return not any(isinstance(x, tuple) for x in numbers)

    def draw(self, rng: np.random.Generator) -> PerturbConfig:
        """One plant of the family: every range replaced by a uniform draw from `rng`."""
        return self.model_copy(update={
            "friction": {patch: _pick(scale, rng) for patch, scale in self.friction.items()},
            **{name: _pick(getattr(self, name), rng) for name in _SCALARS},
            "pushes": [push.model_copy(update={"time": _pick(push.time, rng),
                                               "impulse": tuple(_pick(x, rng) for x in push.impulse)})
                       for push in self.pushes]})


_SCALARS = ("payload", "mass_scale", "gain_scale", "qpos_noise", "qvel_noise")
"""The perturbation's single numbers, in the order `PerturbConfig.draw` draws them (after friction)."""


def read_perturb_file(path: str) -> PerturbConfig:
    """The perturbations in a YAML file; ConfigError naming the file and each field at fault."""
    data, _ = read_data_file(path, "perturb file", ConfigError)
    try:
        return PerturbConfig.model_validate(data or {})
    except ValidationError as err:
        raise ConfigError(f"{path}: {problems(err)}") from None


def perturbed_model(problem: Problem, perturb: PerturbConfig) -> mujoco.MjModel:
    """A copy of `problem`'s model with `perturb`'s friction, masses and servo gains (no ranges)."""
    compiled, model = problem.compiled, copy.deepcopy(problem.model)
    for patch, scale in perturb.friction.items():
        if patch not in compiled.patch_names:
            raise ConfigError(f"perturb.friction: {patch!r} is not a patch of scene {compiled.scene.name!r}: "
                              f"{list(compiled.patch_names)}")
        geom = compiled.patch_geoms[compiled.patch_names.index(patch)]
        model.pair_friction[(model.pair_geom1 == geom) | (model.pair_geom2 == geom), :2] *= scale
    base = compiled.robot.base_body
    bodies = np.flatnonzero(model.body_rootid == base)
    robot_mass = model.body_mass[bodies].sum()
    model.body_mass[bodies] *= perturb.mass_scale
    model.body_inertia[bodies] *= perturb.mass_scale
    model.body_mass[base] += perturb.payload * robot_mass  # a point load at the base's centre of mass
    servos = model.actuator_biastype == mujoco.mjtBias.mjBIAS_AFFINE
    model.actuator_gainprm[servos, 0] *= perturb.gain_scale
    model.actuator_biasprm[servos, 1:3] *= perturb.gain_scale
    mujoco.mj_setConst(model, mujoco.MjData(model))  # what the compiler derives from masses, as if compiled so
    return model


class Plant:
    """`problem`'s robot and scene under one fixed `perturb`, stepped one control at a time from the
    problem's stance (`reset`). The servo targets reach it `perturb.delay` steps late; a push acts
    over the control step that contains its time."""

    def __init__(self, problem: Problem, perturb: PerturbConfig | None = None):
        perturb = perturb or PerturbConfig()
        if not perturb.fixed:
            raise ValueError("a plant needs one fixed perturbation: draw one from the ranges first")
        self.problem, self.perturb = problem, perturb
        self.model = perturbed_model(problem, perturb)
        dt = self.model.opt.timestep
        self._pushes: dict[int, list[tuple[int, np.ndarray]]] = {}
        for push in perturb.pushes:
            body = problem.compiled.robot.base_body if push.body is None else self._body(push.body)
            step = int(np.floor(push.time / dt + 1e-9))  # the step whose interval [k dt, (k + 1) dt) holds it
            self._pushes.setdefault(step, []).append((body, np.array(push.impulse) / dt))
        self.reset()

    def _body(self, name: str) -> int:
        body = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, name)
        if body < 0 or self.model.body_rootid[body] != self.problem.compiled.robot.base_body:
            raise ConfigError(f"perturb.pushes: {name!r} is not a body of robot {self.problem.compiled.robot.name!r}")
        return body

    def reset(self) -> None:
        """Back to the stance at step 0, the servos holding the stance's targets."""
        stance = self.problem.stance
        self.data = stance.data(self.model)
        self.steps = 0
        self._targets = deque([stance.ctrl.copy() for _ in range(self.perturb.delay)])
        self.sensordata: list[np.ndarray] = []
        """Sensor values of every step; those recorded by step k describe the state before it."""
        self.qpos, self.qvel = [self.data.qpos.copy()], [self.data.qvel.copy()]
        """The states x_0, x_1, ... the plant went through."""

    def step(self, ctrl: np.ndarray) -> None:
        """One control step with servo targets `ctrl (nu,)` (applied `delay` steps later)."""
        self._targets.append(np.asarray(ctrl, dtype=float))
        self.data.ctrl[:] = self._targets.popleft()
        self.data.xfrc_applied[:] = 0.0
        for body, force in self._pushes.get(self.steps, ()):
            self.data.xfrc_applied[body, :3] += force
        mujoco.mj_step(self.model, self.data)
        self.sensordata.append(self.data.sensordata.copy())
        self.qpos.append(self.data.qpos.copy())
        self.qvel.append(self.data.qvel.copy())
        self.steps += 1

    def execution(self) -> Execution:
        """What the plant did so far (one more step, holding the last targets, senses the contacts
        of the last state, as the rollouts do; the plant is done after it)."""
        steps = self.steps
        self.step(self._targets[-1] if self._targets else self.data.ctrl.copy())
        touching, robot_contacts = self.problem.compiled.read_contacts(np.array(self.sensordata[1:]))
        # MuJoCo resets a diverging simulation to time 0: the clock tells.
        diverged = abs(self.data.time - self.problem.stance.state[0] - self.steps * self.model.opt.timestep) > 1e-6
        return Execution(np.array(self.qpos[:steps + 1]), np.array(self.qvel[:steps + 1]), touching, robot_contacts,
                         bool(diverged))

    def state(self) -> np.ndarray:
        """The full physics state (as `zoco.stance.Stance.state`)."""
        state = np.empty(mujoco.mj_stateSize(self.model, STATE_SPEC))
        mujoco.mj_getState(self.model, self.data, state, STATE_SPEC)
        return state

    def observe(self, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """The state a planner sees: qpos and qvel with the perturbation's noise (the base's
        quaternion renormalized)."""
        qpos = self.data.qpos + rng.normal(0.0, self.perturb.qpos_noise, self.model.nq)
        qvel = self.data.qvel + rng.normal(0.0, self.perturb.qvel_noise, self.model.nv)
        if self.perturb.qpos_noise:
            qpos[3:7] /= np.linalg.norm(qpos[3:7])
        return qpos, qvel


@dataclass
class Execution:
    """What a plant did: qpos `(T + 1, nq)` and qvel `(T + 1, nv)` from x_0, touching
    `(T, n_ee, n_patches)` and robot_contacts `(T, n_robot_patches)` of x_1..x_T, and whether the
    simulation diverged."""

    qpos: np.ndarray
    qvel: np.ndarray
    touching: np.ndarray
    robot_contacts: np.ndarray
    diverged: bool


def replay(problem: Problem, ctrl: np.ndarray, perturb: PerturbConfig | None = None) -> Execution:
    """Servo targets `ctrl (T, nu)` executed open loop on the plant of `perturb` (fixed)."""
    plant = Plant(problem, perturb)
    for target in ctrl:
        plant.step(target)
    return plant.execution()


def outcome(problem: Problem, execution: Execution) -> dict[str, Any]:
    """How an execution realized the problem's contact plan: `realized_contact_error` (the share of
    (step, end-effector) pairs off the plan), `fell` (the base below 70 % of the stance's height, or
    a diverged simulation) and `distance_m` (the base's horizontal travel)."""
    steps, n_ee = execution.touching.shape[:2]
    errors = int(contact_mismatch(execution.touching[None], problem.plan).sum())
    travel = execution.qpos[-1, BASE_POS][:2] - execution.qpos[0, BASE_POS][:2]
    fell = execution.diverged or bool(execution.qpos[:, 2].min() < FALLEN * problem.stance.height)
    return {"realized_contact_error": errors / (steps * n_ee), "fell": fell,
            "distance_m": float(np.linalg.norm(travel))}


def robustness(problem: Problem, ctrl: np.ndarray, perturb: PerturbConfig, draws: int,
               seed: int = 0) -> list[dict[str, Any]]:
    """`ctrl (T, nu)` replayed open loop on `draws` plants drawn from `perturb` (seeded): per draw,
    the drawn perturbation and its `outcome`."""
    rng = np.random.default_rng(seed)
    records = []
    for index in range(draws):
        drawn = perturb.draw(rng)
        records.append({"draw": index, "perturb": drawn.model_dump(mode="json"),
                        **outcome(problem, replay(problem, ctrl, drawn))})
    return records
