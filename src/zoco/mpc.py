"""Receding-horizon planning (model-predictive control) on a plant (`zoco.plant`).

Every `replan` steps the planner observes the plant's state (with the perturbation's noise),
optimizes the next `horizon` steps of the course (the task's contact plan and references; a gait
repeated over the whole duration, a task's own plan as it is, held at its last row past its end)
with the config's optimizer, warm-started from the previous plan shifted in time, and the plant runs
the new plan's controls until the next observation. Synchronously (the default) simulated time
waits for the planner; with `real_time` the plant keeps running the previous plan while the
planner works, and a plan takes over as many steps after its observation as its planning took.

Tracking (`course_for_track`): the course is an offline result's contact plan and base motion,
and every plan starts from the result's own controls over its window.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from zoco import solver
from zoco.config import SolveConfig
from zoco.cost import Reference
from zoco.errors import ConfigError
from zoco.mpc_config import GAIT_DURATION, MpcConfig
from zoco.plan import MAX_HORIZON, ContactPlan
from zoco.plant import Execution, PerturbConfig, Plant, outcome, replay
from zoco.problem import Problem, build_problem, tracking_reference
from zoco.result import Best, SolveResult
from zoco.rollout.base import RolloutResult
from zoco.rollout.cpu import CpuRollout
from zoco.spline import KnotControls, interpolation_matrix, knot_steps


@dataclass(frozen=True)
class Course:
    """What the plans follow, `horizon` steps past the executed ones: the contact plan, the cost's
    references and, when tracking, the servo targets every plan starts from `(rows, nu)`."""

    plan: ContactPlan
    reference: Reference
    nominal_ctrl: np.ndarray | None = None


def executed_problem(settings: MpcConfig) -> Problem:
    """The problem of the executed motion: the task's, over `duration` (a gait task; a task with a
    plan of its own runs its plan's length), with knots as dense as a plan's (for the result's fit)."""
    config = settings.solve
    if config.backend not in ("auto", "cpu"):
        raise ConfigError(f"backend: zoco mpc plans on the cpu backend (a plan restarts from the plant's state), "
                          f"not {config.backend!r}")
    if _repeats_gait(config) and settings.track is None:
        steps = round((settings.duration or GAIT_DURATION) / config.model.timestep)
        if not 2 <= steps <= MAX_HORIZON:
            raise ConfigError(f"duration: {settings.duration} s is {steps} steps; allowed 2..{MAX_HORIZON}")
        config = config.updated({"horizon": steps})
    elif settings.duration is not None and abs(settings.duration - config.horizon * config.model.timestep) > 1e-9:
        runs = f"the tracked result {settings.track}" if settings.track else f"task {config.task!r}"
        raise ConfigError(f"duration: {runs} runs its own plan of {config.horizon} steps "
                          f"({config.horizon * config.model.timestep:g} s); leave duration out")
    if settings.track is not None:  # the result's own spline, for its knots' fit
        return build_problem(config.updated({"warm_start": None, "refine": {"free_knots": 0}}))
    knots = min(config.horizon, round((settings.knots - 1) * config.horizon / settings.horizon) + 1)
    return build_problem(config.updated({"knots": knots, "warm_start": None, "refine": {"free_knots": 0}}))


def _repeats_gait(config: SolveConfig) -> bool:
    return config.plan_file is None and config.gait is not None


def course_for_task(problem: Problem, horizon: int) -> Course:
    """The task's plan and references over the executed steps and `horizon` more: a gait's plan
    goes on, any other plan (and its references) holds its last row."""
    config = problem.config
    if not _repeats_gait(config):
        return Course(_held(problem.plan, horizon), _held_reference(problem.reference, horizon))
    longer = config.updated({"horizon": config.horizon + horizon})
    plan = problem.task.plan_for(longer, problem.compiled)
    return Course(plan, tracking_reference(longer.cost, longer, problem.stance, plan))


def course_for_track(problem: Problem, traj: dict[str, np.ndarray], horizon: int) -> Course:
    """An offline result's trajectory (`SolveResult.trajectory` arrays) as the course: its plan, its
    base's positions and velocities as the references, its controls as every plan's start."""
    base = replace(problem.reference, path=traj["qpos"][1:, :3], velocity=traj["qvel"][1:, :3])
    ctrl = np.vstack([traj["ctrl"], np.repeat(traj["ctrl"][-1:], horizon, axis=0)])
    return Course(_held(problem.plan, horizon), _held_reference(base, horizon), ctrl)


def _held(plan: ContactPlan, rows: int) -> ContactPlan:
    patch = np.vstack([plan.patch, np.repeat(plan.patch[-1:], rows, axis=0)])
    return replace(plan, patch=patch)


def _held_reference(reference: Reference, rows: int) -> Reference:
    return replace(reference, velocity=np.vstack([reference.velocity, np.repeat(reference.velocity[-1:], rows, 0)]),
                   path=np.vstack([reference.path, np.repeat(reference.path[-1:], rows, 0)]))


ReplanCallback = Callable[[dict[str, float]], None]


def run(settings: MpcConfig, problem: Problem, course: Course,
        on_replan: ReplanCallback | None = None) -> SolveResult:
    """Execute `problem`'s steps on the plant of `settings.perturb`, planning along `course`; the
    result is the executed motion (scored under `problem`'s cost), with the loop's numbers in
    `extra` and one history row per plan."""
    perturb, rng = plant_of(settings)
    plant = Plant(problem, perturb)
    planner = _Planner(settings, problem, course)
    total, dt = problem.config.horizon, problem.model.opt.timestep
    executed = np.empty((total, problem.model.nu))
    current, origin = np.broadcast_to(problem.stance.ctrl, (1, problem.model.nu)), 0  # the plan being executed
    history: list[dict[str, float]] = []
    start = time.perf_counter()
    try:
        while plant.steps < total:
            observed = plant.steps
            window = planner.plan(observed, plant, rng)
            history.append(window.record(len(history), observed, start))
            if on_replan is not None:
                on_replan(history[-1])
            late = math.ceil(window.seconds / dt - 1e-9) if settings.real_time else 0
            _execute(plant, executed, current, origin, observed + late, total)
            current, origin = window.ctrl, observed
            _execute(plant, executed, current, origin, observed + max(settings.replan, late), total)
    finally:
        planner.close()
    wall = time.perf_counter() - start
    return _result(problem, plant, executed, history, planner, wall, perturb)


def plant_of(settings: MpcConfig) -> tuple[PerturbConfig, np.random.Generator]:
    """The plant's perturbation (drawn from its ranges, if any) and the generator of its
    observation noise, both from `settings.plant_seed`."""
    rng = np.random.default_rng(settings.plant_seed)
    return (settings.perturb if settings.perturb.fixed else settings.perturb.draw(rng)), rng


def track_table(settings: MpcConfig, problem: Problem, traj: dict[str, np.ndarray],
                result: SolveResult) -> dict[str, dict[str, Any]]:
    """The tracked result `traj` closed loop (`result`) beside its controls replayed open loop on the
    same plant: contact error against the plan, fell, final base position error (m)."""
    executed = result.trajectory()
    closed = Execution(executed["qpos"], executed["qvel"], executed["touching"], executed["robot_contacts"],
                       result.extra["mpc"]["diverged"])
    rows = {"closed_loop": closed, "open_loop": replay(problem, traj["ctrl"], plant_of(settings)[0])}
    goal = traj["qpos"][-1, :3]
    table = {}
    for name, run_ in rows.items():
        o = outcome(problem, run_)
        table[name] = {"contact_error": o["realized_contact_error"], "fell": o["fell"],
                       "final_position_error_m": float(np.linalg.norm(run_.qpos[-1, :3] - goal))}
    return table


def _execute(plant: Plant, executed: np.ndarray, ctrl: np.ndarray, origin: int, until: int, total: int) -> None:
    """The plant runs `ctrl` (planned from step `origin`; its last row held past its end) up to step
    `until` (at most `total`); `executed` records the targets sent."""
    while plant.steps < min(until, total):
        executed[plant.steps] = ctrl[min(plant.steps - origin, len(ctrl) - 1)]
        plant.step(executed[plant.steps])


@dataclass
class _Window:
    """One plan: its solve and the wall time it took."""

    solved: SolveResult
    seconds: float

    @property
    def ctrl(self) -> np.ndarray:
        """The plan's servo targets `(H, nu)`."""
        return self.solved.best.ctrl

    def record(self, index: int, step: int, start: float) -> dict[str, float]:
        best, pairs = self.solved.best, self.solved.problem.plan.patch.size
        return {"iteration": index, "phase": 0, "step": step, "best_cost": best.cost,
                "mean_contact_error": best.contact_errors / pairs, "replan_ms": 1e3 * self.seconds,
                "elapsed_s": time.perf_counter() - start}


class _Planner:
    """Plans `settings.horizon` steps of `course` from an observed state, warm-started from its last
    plan shifted to the new observation (or, tracking, from the course's controls)."""

    def __init__(self, settings: MpcConfig, problem: Problem, course: Course):
        self.settings, self.problem, self.course = settings, problem, course
        h, s = settings.horizon, settings.knots
        self.config = problem.config.updated({"horizon": h, "knots": s})
        self.controls = KnotControls(problem.compiled.robot.ctrl_range, s, h)
        self.backend = CpuRollout(problem.compiled, problem.stance, h, self.config.threads)
        self.last: tuple[int, np.ndarray] | None = None  # (step, normalized knots) of the last plan
        self.stage_time = dict.fromkeys(solver.STAGES, 0.0)
        self.iterations = 0

    def plan(self, step: int, plant: Plant, rng: np.random.Generator) -> _Window:
        qpos, qvel = plant.observe(rng)
        state = plant.state()
        nq = plant.model.nq
        state[1:1 + nq], state[1 + nq:1 + nq + plant.model.nv] = qpos, qvel
        stance = replace(self.problem.stance, state=state, warmstart=plant.data.qacc_warmstart.copy())
        rows = slice(step, step + self.settings.horizon)
        c = self.course
        window = replace(self.problem, config=self.config.model_copy(update={"seed": self.config.seed + step}),
                         stance=stance, plan=replace(c.plan, patch=c.plan.patch[rows]), controls=self.controls,
                         reference=replace(c.reference, velocity=c.reference.velocity[rows],
                                           path=c.reference.path[rows]),
                         initial_mean=self._start(step))
        began = time.perf_counter()
        self.backend.restart(stance)
        solved = solver.run(window, self.backend)
        seconds = time.perf_counter() - began
        if solved.interrupted:
            raise KeyboardInterrupt("interrupted while planning")
        self.last = (step, solved.best.knots)
        for name, t in solved.stage_time_s.items():
            self.stage_time[name] += t
        self.iterations += solved.iterations_done
        return _Window(solved, seconds)

    def _start(self, step: int) -> np.ndarray:
        """The optimizer's initial mean `(s, nu)` for a plan from `step`."""
        if self.course.nominal_ctrl is not None:
            return self.controls.fit(self.course.nominal_ctrl[step:step + self.settings.horizon])
        if self.last is None:
            return np.broadcast_to(self.controls.normalize(self.problem.stance.ctrl),
                                   (self.settings.knots, self.problem.model.nu)).copy()
        before, knots = self.last
        h, s = self.settings.horizon, self.settings.knots
        at = np.minimum(knot_steps(s, h) + (step - before), h - 1)  # past the last plan's end: its last value
        return interpolation_matrix(s, h, at) @ knots

    def close(self) -> None:
        self.backend.close()


def _result(problem: Problem, plant: Plant, ctrl: np.ndarray, history: list[dict[str, float]], planner: _Planner,
            wall: float, perturb: PerturbConfig) -> SolveResult:
    """The executed motion as a solve's result, scored under `problem`'s cost."""
    run_ = plant.execution()
    rollout = RolloutResult(run_.qpos[None, 1:], run_.qvel[None, 1:], run_.touching[None], run_.robot_contacts[None],
                            np.array([run_.diverged]))
    scores = solver.score(problem, rollout, ctrl[None])
    best = Best(float(scores.total[0]), problem.controls.fit(ctrl), ctrl, run_.qpos[1:], run_.qvel[1:], run_.touching,
                run_.robot_contacts, scores.as_dict(0), int(scores.contact_errors[0]), len(history) - 1)
    settings = planner.settings
    replan_ms = np.array([row["replan_ms"] for row in history])
    duration = problem.config.horizon * problem.model.opt.timestep
    extra: dict[str, Any] = {
        "realized_contact_error": best.contact_errors / run_.touching[..., 0].size,
        "replan_ms": {"median": float(np.median(replan_ms)), "p95": float(np.percentile(replan_ms, 95)),
                      "max": float(replan_ms.max())},
        "real_time_factor": duration / wall,
        "mpc": {"horizon": settings.horizon, "knots": settings.knots, "replan": settings.replan,
                "duration_s": duration, "real_time": settings.real_time, "plans": len(history),
                "samples": planner.config.optimizer.samples, "iterations": planner.config.optimizer.iterations,
                "perturb": perturb.model_dump(mode="json"), "diverged": run_.diverged}}
    n = planner.config.optimizer.samples
    phase = {"samples": n, "iterations": planner.iterations, "best_cost": best.cost,
             "contact_errors": best.contact_errors}
    return SolveResult(problem, best, history, wall, planner.stage_time, planner.iterations, False,
                       planner.backend.describe(), [phase], [wall], extra)
