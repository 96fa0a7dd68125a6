"""The solve loop: CEM over spline knots, rolled out by a backend, scored by the cost."""

from __future__ import annotations

import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Callable

import numpy as np

from zoco import cem, cost, robot, scene as scenes, stance as stances, tasks
from zoco.config import ConfigError, CostConfig, RefineConfig, SolveConfig
from zoco.plan import ContactPlan
from zoco.rollout import RolloutBackend, RolloutResult, create_backend
from zoco.rollout.base import default_threads
from zoco.robot import RobotOptions
from zoco.spline import KnotControls


@dataclass
class Problem:
    """Everything fixed during a solve, built once from a config."""

    config: SolveConfig
    compiled: scenes.CompiledScene
    stance: stances.Stance
    plan: ContactPlan
    reference: cost.Reference
    controls: KnotControls
    initial_mean: np.ndarray | None = None
    """CEM's initial mean `(s, nu)` of normalized knots; None: the stance's servo targets."""

    @property
    def model(self):
        return self.compiled.model


def build_problem(config: SolveConfig, visual: bool = False) -> Problem:
    """Scene, settled stance, contact plan, references and control map for `config`.

    `visual` adds drawing-only link shapes to the model (for rendering); it changes no physics.
    """
    task = tasks.get_task(config.task)
    scene = task.build_scene(config.scene_params)
    m = config.model
    compiled = scenes.build(
        scene,
        RobotOptions(collision=m.collision, foot_condim=m.foot_condim, foot_friction=m.foot_friction, visual=visual),
        scenes.PhysicsOptions(timestep=m.timestep, integrator=m.integrator, cone=m.cone,
                              iterations=m.solver_iterations, ls_iterations=m.ls_iterations),
    )
    unknown = sorted(set(config.cost.forbidden_patches) - set(scene.patch_names))
    if unknown:
        raise ValueError(f"forbidden_patches {unknown} are not patches of scene {scene.name!r}: "
                         f"{list(scene.patch_names)}")
    missing = sorted(set(config.cost.forbidden_patches) - set(scene.robot_contact_patches))
    if missing:
        raise ValueError(f"forbidden_patches {missing} need whole-robot contact sensors, which scene "
                         f"{scene.name!r} only has for {list(scene.robot_contact_patches)}")
    plan = tasks.contact_plan(config, scene)
    stance = stances.settle(compiled)
    reference = tracking_reference(config.cost, config, stance, plan)
    if config.refine.free_knots and config.refine.cost:
        tracking_reference(config.refine_cost(), config, stance, plan)  # a refinement that cannot run fails now
    controls = KnotControls(robot.ctrl_range(), config.knots, config.horizon)
    initial_mean = None
    if config.warm_start is not None:
        initial_mean = warm_start_knots(config.warm_start, (config.knots, compiled.model.nu))
    return Problem(config, compiled, stance, plan, reference, controls, initial_mean)


def tracking_reference(weights: CostConfig, config: SolveConfig, stance: stances.Stance,
                       plan: ContactPlan) -> cost.Reference:
    """The references the cost `weights` track for `config` from `stance` under `plan` (with
    `rest_on_arrival`, the base's desired motion depends on the plan)."""
    rest_from = None
    if weights.rest_on_arrival:
        rest_from = plan.arrival()
        if rest_from == 0:
            raise ConfigError("cost.rest_on_arrival: every foot of the plan is on the patch it ends on from "
                              "step 0 (a plan on one patch), so there is no arrival to rest after")
    velocity, path = cost.desired_motion(stance.base_pos, np.asarray(config.v_des, dtype=float), config.horizon,
                                         config.horizon * config.model.timestep, rest_from)
    return cost.Reference(height=stance.height, joints=stance.joints, ctrl=stance.ctrl, velocity=velocity, path=path)


def warm_start_knots(source: str | Path, shape: tuple[int, int]) -> np.ndarray:
    """The normalized knots `(s, nu)` of the best trajectory in a result directory (or its
    trajectory.npz), checked against `shape`; ConfigError naming `warm_start` otherwise."""
    path = Path(source)
    path = path / "trajectory.npz" if path.is_dir() else path
    try:
        with np.load(path) as saved:
            knots = saved["knots_normalized"]
    except (OSError, KeyError, ValueError) as err:
        raise ConfigError(f"warm_start: cannot read the knots of a zoco result from {path} ({err})") from None
    if knots.shape != shape:
        raise ConfigError(f"warm_start: {path} holds knots of shape {knots.shape} (knots x actuators); "
                          f"this config needs {shape}")
    return knots


@dataclass
class Best:
    """The lowest-cost sample seen so far."""

    cost: float = np.inf
    knots: np.ndarray | None = None
    ctrl: np.ndarray | None = None
    qpos: np.ndarray | None = None
    qvel: np.ndarray | None = None
    touching: np.ndarray | None = None
    robot_contacts: np.ndarray | None = None
    terms: dict[str, float] = field(default_factory=dict)
    contact_errors: int = 0
    iteration: int = -1


@dataclass
class SolveResult:
    """A finished (or interrupted) solve."""

    problem: Problem
    best: Best
    history: list[dict[str, float]]
    wall_time_s: float
    stage_time_s: dict[str, float]
    iterations_done: int
    interrupted: bool
    backend: str = ""
    """The backend that ran the rollouts, e.g. 'cpu (2 threads)' (the config may say 'auto')."""
    phases: list[dict[str, Any]] = field(default_factory=list)
    """Per CEM phase (the search, then the refinement if any): samples, iterations done, best cost
    and contact errors at its end."""
    phase_time_s: list[float] = field(default_factory=list)
    """Wall time of each phase."""

    @property
    def config(self) -> SolveConfig:
        return self.problem.config

    @property
    def rollouts(self) -> int:
        """Rollouts simulated in all phases."""
        return sum(phase["samples"] * phase["iterations"] for phase in self.phases)

    def trajectory(self) -> dict[str, np.ndarray]:
        """Arrays of the best trajectory: qpos/qvel `(T + 1, ·)` including x_0, ctrl `(T, nu)`,
        knots `(s, nu)` (servo targets) and knots_normalized, touching `(T, n_ee, n_patches)`,
        realized_patch and planned_patch `(T, n_ee)` (-1: no contact)."""
        p, b = self.problem, self.best
        nq, nv = p.model.nq, p.model.nv
        x0q = p.stance.state[1:1 + nq]
        x0v = p.stance.state[1 + nq:1 + nq + nv]
        return {
            "time": p.model.opt.timestep * np.arange(p.config.horizon + 1),
            "qpos": np.vstack([x0q, b.qpos]),
            "qvel": np.vstack([x0v, b.qvel]),
            "ctrl": b.ctrl,
            "knots": p.controls.low + (b.knots + 1.0) * p.controls.half_span,
            "knots_normalized": b.knots,
            "touching": b.touching,
            "realized_patch": cost.realized_patch(b.touching),
            "planned_patch": p.plan.patch,
            "robot_contacts": b.robot_contacts,
        }


ProgressCallback = Callable[[dict[str, float]], None]
STAGES = ("sample", "spline", "stepping", "contact_extraction", "cost", "update")
"""Stages of one CEM iteration timed in `SolveResult.stage_time_s` (stepping: the backend's
simulation call alone; contact_extraction: the rest of the backend's rollout)."""


class _SampleBlocks:
    """Runs a stage on contiguous blocks of the N samples, one per thread, so that the spline and
    the cost use every core as the rollouts do (numpy releases the GIL in its loops). Samples are
    independent, so the results are bit-identical for any number of blocks."""

    def __init__(self, n: int, threads: int):
        bounds = np.linspace(0, n, min(threads, n) + 1).astype(int)
        self.slices = [slice(int(a), int(b)) for a, b in zip(bounds[:-1], bounds[1:])]
        self._pool = ThreadPoolExecutor(len(self.slices)) if len(self.slices) > 1 else None

    def map(self, stage: Callable[[slice], Any]) -> list[Any]:
        if self._pool is None:
            return [stage(self.slices[0])]
        return list(self._pool.map(stage, self.slices))

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown()


def run(problem: Problem, backend: RolloutBackend | None = None,
        on_iteration: ProgressCallback | None = None) -> SolveResult:
    """Optimize `problem`: CEM over all knots, then, with `refine.free_knots`, a second CEM phase
    over the end of the best trajectory (`refinement`). History rows number the iterations of both
    phases in one sequence, with their `phase` (0: the search, 1: the refinement); a refinement
    with its own cost (`refine.cost`) scores from scratch, so its best cost is under that cost.
    Ctrl-C stops after the current iteration's rollouts and returns the best result so far (with
    `interrupted` set; an interrupted first phase skips the second)."""
    config = problem.config
    own_backend = backend is None
    if own_backend:
        backend = create_backend(config.backend, problem.compiled, problem.stance, config.horizon, config.threads)
    start = time.perf_counter()
    try:
        phases = [_cem_phase(problem, backend, 0, Best(), 0, start, on_iteration)]
        if config.refine.free_knots and not phases[0].interrupted:
            first = phases[0]
            carried = Best() if config.refine.cost else first.best  # a cost under other weights is no bar to beat
            phases.append(_cem_phase(refinement(problem, first.best.knots), backend, 1, carried,
                                     first.iterations_done, start, on_iteration))
    finally:
        if own_backend:
            backend.close()
    best = next((phase.best for phase in reversed(phases) if phase.best.knots is not None), None)
    if best is None:
        raise KeyboardInterrupt("interrupted before the first iteration finished")
    stage_time = {name: sum(phase.stage_time[name] for phase in phases) for name in STAGES}
    return SolveResult(problem, best, [row for phase in phases for row in phase.history],
                       time.perf_counter() - start, stage_time, sum(phase.iterations_done for phase in phases),
                       phases[-1].interrupted, backend.describe(), [phase.summary() for phase in phases],
                       [phase.wall_time_s for phase in phases])


def refinement(problem: Problem, knots: np.ndarray) -> Problem:
    """`problem`'s second phase, started from `knots (s, nu)` (normalized): the same problem with
    `refine`'s samples, iterations, initial std and cost changes, and every knot but the last
    `refine.free_knots` frozen. At the same seed it runs exactly as a solve warm-started from a
    result holding `knots` under that config (``refine.free_knots: 0``) would."""
    config = problem.config
    r = config.refine
    staged = config.updated({"cem": {"samples": r.samples, "iterations": r.iterations, "init_std": r.init_std,
                                     "frozen_knots": config.knots - r.free_knots},
                             "cost": config.refine_cost().model_dump(mode="json")}
                            ).model_copy(update={"refine": RefineConfig()})
    reference = tracking_reference(staged.cost, staged, problem.stance, problem.plan) if r.cost else problem.reference
    return replace(problem, config=staged, reference=reference, initial_mean=knots.copy())


@dataclass
class _Phase:
    """What one CEM phase did."""

    samples: int
    best: Best
    history: list[dict[str, float]]
    stage_time: dict[str, float]
    iterations_done: int
    interrupted: bool
    wall_time_s: float

    def summary(self) -> dict[str, Any]:
        found = self.best.knots is not None  # else interrupted before its first iteration, with a cost of its own
        return {"samples": self.samples, "iterations": self.iterations_done,
                "best_cost": self.best.cost if found else None,
                "contact_errors": self.best.contact_errors if found else None}


def _cem_phase(problem: Problem, backend: RolloutBackend, phase: int, best: Best, first_iteration: int,
               start: float, on_iteration: ProgressCallback | None) -> _Phase:
    """CEM under `problem.config.cem` from `problem`'s initial mean; `best` is the best sample seen
    before it, history rows are numbered from `first_iteration` with elapsed time from `start`."""
    config = problem.config
    c = config.cem
    rng = np.random.default_rng(config.seed)
    blocks = _SampleBlocks(c.samples, config.threads or default_threads())
    nu = problem.model.nu
    if problem.initial_mean is None:
        mean = np.broadcast_to(problem.controls.normalize(problem.stance.ctrl), (config.knots, nu)).copy()
    else:
        mean = problem.initial_mean.copy()
    dist = cem.initial(mean, c)
    knots = np.empty((c.samples, config.knots, nu))
    ctrl = backend.control_buffer(c.samples)
    history: list[dict[str, float]] = []
    pairs = config.horizon * problem.plan.patch.shape[1]
    stage_time = dict.fromkeys(STAGES, 0.0)
    clock = time.perf_counter
    phase_start = clock()
    interrupted = False
    done = 0
    try:
        for k in range(c.iterations):
            t0 = clock()
            cem.sample(dist, c.samples, rng, c.include_mean, out=knots)
            t1 = clock()
            blocks.map(lambda b: problem.controls.to_ctrl(knots[b], out=ctrl[b]))
            t2 = clock()
            stepping_before = backend.stepping_time
            result = backend.rollout(ctrl)
            t3 = clock()
            scores = cost.CostBreakdown.concatenate(blocks.map(lambda b: score(problem, result, ctrl, b)))
            t4 = clock()
            i = int(np.argmin(scores.total))
            if scores.total[i] < best.cost:
                best = Best(float(scores.total[i]), knots[i].copy(), ctrl[i].copy(), result.qpos[i].copy(),
                            result.qvel[i].copy(), result.touching[i].copy(), result.robot_contacts[i].copy(),
                            scores.as_dict(i), int(scores.contact_errors[i]), first_iteration + k)
            dist = cem.update(dist, knots, scores.total, c)
            t5 = clock()
            stepping = backend.stepping_time - stepping_before
            for name, dt in zip(STAGES, (t1 - t0, t2 - t1, stepping, t3 - t2 - stepping, t4 - t3, t5 - t4)):
                stage_time[name] += dt
            done = k + 1
            record = {
                "iteration": first_iteration + k,
                "phase": phase,
                "best_cost": best.cost,
                "iteration_best_cost": float(scores.total[i]),
                "mean_contact_error": best.contact_errors / pairs,
                "iteration_mean_contact_error": float(scores.contact_errors[i]) / pairs,
                "diverged": int(np.count_nonzero(~np.isfinite(scores.total))),
                "mean_std": float(np.sqrt(dist.var).mean()),
                "elapsed_s": clock() - start,
            }
            history.append(record)
            if on_iteration is not None:
                on_iteration(record)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        blocks.close()
    return _Phase(c.samples, best, history, stage_time, done, interrupted, clock() - phase_start)


def score(problem: Problem, rollout: RolloutResult, ctrl: np.ndarray,
          rows: slice = slice(None)) -> cost.CostBreakdown:
    """Cost of the rolled-out samples `rows` under `problem`'s plan, references and weights;
    `ctrl (N, T, nu)` are the controls that produced `rollout`."""
    r = rollout
    names = problem.compiled.scene.robot_contact_patches
    cols = [names.index(p) for p in problem.config.cost.forbidden_patches]
    forbidden = r.robot_contacts[rows][..., cols].sum(-1)  # (n, T) robot bodies touching a forbidden patch
    return cost.evaluate(r.qpos[rows], r.qvel[rows], ctrl[rows], r.touching[rows], forbidden, r.diverged[rows],
                         problem.plan, problem.reference, problem.config.cost)


def solve(task: str = "trot", *, config: SolveConfig | None = None, out: str | Path | None = None,
          progress: bool = True, **overrides: Any) -> SolveResult:
    """Solve `task` in one call (the Python API of ``zoco solve``).

    Args:
        task: task name (ignored when `config` is given).
        config: a full config; defaults to the task's.
        out: result directory to write (config, plan, arrays, metrics, figures); None writes nothing.
        progress: show a progress display.
        **overrides: shortcuts `samples`, `iterations`, `seed`, `threads`, `backend`, or any
            top-level `SolveConfig` field.

    Example:
        >>> result = zoco.solve("trot", samples=64, iterations=3, out="runs/quick")
    """
    from zoco import outputs

    config = config or tasks.get_task(task).default_config()
    config = apply_overrides(config, overrides)
    problem = build_problem(config)
    display = outputs.ProgressDisplay(config) if progress else None
    try:
        result = run(problem, on_iteration=display.update if display else None)
    finally:
        if display:
            display.close()
    if out is not None:
        outputs.write_result(result, Path(out))
    return result


def apply_overrides(config: SolveConfig, overrides: dict[str, Any]) -> SolveConfig:
    """Apply keyword shortcuts (samples, iterations -> cem.*) and top-level fields."""
    changes: dict[str, Any] = {}
    for key, value in overrides.items():
        if value is None:
            continue
        if key in ("samples", "iterations"):
            changes.setdefault("cem", {})[key] = value
        else:
            changes[key] = value
    return config.updated(changes) if changes else config
