"""Batch specs: a grid of solves expanded into jobs, each with a content hash for resuming.

A spec is YAML (see ``examples/batch/small.yaml`` and ``docs/batch.md``)::

    name: small                          # optional, defaults to the file name
    task: trot                           # task of every job (scene and default settings)
    base:                                # config fields for every job, as in a config file
      horizon: 100
      optimizer: {samples: 32, iterations: 3}
    grid:                                # every combination of these values is one job
      gait: [trot, pronk]                # gait presets, or {preset: trot, period: 0.4, ...}
      gait.duty: [0.5, 0.6]              # a dotted key sets one nested field
      v_des: {linspace: [0.2, 0.6, 3]}   # a number is the forward speed (v, 0, 0)
      seed: {range: 4}                   # range: N | [start, stop] | [start, stop, step]

Each grid key takes a list of choices, a ``range``/``linspace``, or one value; a list-valued field
takes a list of lists (``gait.offsets: [[0, 0.5, 0.5, 0]]``). ``grid`` may also be a list of such
mappings, whose jobs are concatenated. Values apply in this order: the task's defaults, ``base``,
the grid; a ``gait`` preset replaces the whole gait before ``gait.*`` fields change it;
a ``preset`` then ``optimizer.name`` go before the other fields (switching keeps the budget and spread);
``plan_file`` (relative to the spec's folder) replaces the gait; a robot file (``robot``, relative
to the spec's folder too) is named by its absolute path. ``task`` may be a grid key too. ``cem.*``
keys (zoco 0.1) are the cem optimizer's ``optimizer.*``.

A job's identity (`Job.job_id`, `zoco.batch.identity`) is a hash of its resolved config, with a plan
file's content in place of its path, so rerunning a spec skips the jobs already in the dataset
(`zoco.batch.run`).
"""

from __future__ import annotations

import functools
import json
import math
import socket
from collections.abc import Iterator
from dataclasses import dataclass
from itertools import product
from pathlib import Path
from typing import Any

import yaml

from zoco.batch.grid import MAX_JOBS, choices
from zoco.batch.identity import job_id
from zoco.batch.robustness import parse_robustness
from zoco.config import LEGACY_PRESET, GaitConfig, SolveConfig, switched_optimizer, validate, with_preset
from zoco.errors import ConfigError, PlanError
from zoco.files import read_data_file, short
from zoco.gaits import GAITS
from zoco.outputs.dataset import Entry
from zoco.plan import ContactPlan
from zoco.robots.mjcf import is_robot_file
from zoco.robots.registry import get_robot
from zoco.scenes.compile import CompiledScene, build
from zoco.settings import ModelConfig
from zoco.tasks.registry import get_task

_SPEC_KEYS = {"name", "task", "base", "grid", "robustness"}


@dataclass(frozen=True)
class Job:
    """One solve of a batch.

    Attributes:
        index: position in the spec's job order.
        job_id: the job's key in a dataset (`job_id`).
        config: the resolved config; threads unset, `plan_file` as written in the spec.
        params: the grid values that define this job.
        plan: a plan file's content (plan-file mapping), shipped with the job so that workers need
            no access to the spec's files; None for gaits.
        robustness: the spec's ``robustness`` section with its perturbations (`zoco.batch.robustness`),
            or None.
    """

    index: int
    job_id: str
    config: SolveConfig
    params: dict[str, Any]
    plan: dict[str, Any] | None = None
    robustness: dict[str, Any] | None = None

    def label(self) -> str:
        return " ".join(f"{k}={_short(v)}" for k, v in self.params.items()) or self.job_id

    def entry(self, status: str = "pending", error: str = "") -> Entry:
        """The job as a dataset entry without a trajectory: pending, or failed with `error`."""
        return Entry(self.job_id, status, self.config.model_dump(mode="json"), self.params, error=error,
                     host=socket.gethostname() if status == "failed" else "")


@dataclass(frozen=True)
class BatchSpec:
    """An expanded spec: its jobs in order, how many grid points repeated an earlier job, and the
    spec's YAML text (stored in the dataset)."""

    name: str
    jobs: list[Job]
    duplicates: int = 0
    text: str = ""


def load_spec(path: str | Path) -> BatchSpec:
    """Read and expand a spec file (plan files are resolved relative to its folder)."""
    path = Path(path)
    data, text = read_data_file(path, "spec", ConfigError)
    return parse_spec(data, path.parent, text, default_name=path.stem)


def parse_spec(data: Any, base_dir: str | Path = ".", text: str = "", default_name: str = "batch") -> BatchSpec:
    """Expand spec `data` (the mapping of a spec file) into jobs."""
    if not isinstance(data, dict):
        raise ConfigError("spec: expected a mapping with keys task, base, grid")
    unknown = sorted(set(data) - _SPEC_KEYS)
    if unknown:
        raise ConfigError(f"spec: unknown key(s) {unknown}; known keys: {sorted(_SPEC_KEYS)}")
    base = data.get("base") or {}
    if not isinstance(base, dict):
        raise ConfigError("spec base: expected a mapping of config fields")
    if "task" in base:
        raise ConfigError("spec base: set the task at the top level (or as a grid key), not in base")
    grids = data.get("grid") or [{}]
    grids = [grids] if isinstance(grids, dict) else grids
    if not isinstance(grids, list) or not all(isinstance(g, dict) for g in grids):
        raise ConfigError("spec grid: expected a mapping of keys to values, or a list of such mappings")
    bad = [key for mapping in (base, *grids) for key in mapping if not isinstance(key, str)]
    if bad:
        raise ConfigError(f"spec: grid keys must be config field names, got {short(bad[0])}")
    base_pairs = list(_flatten(base))
    checks = parse_robustness(data.get("robustness"), Path(base_dir))
    jobs: list[Job] = []
    seen: set[str] = set()
    duplicates = 0
    for grid in grids:
        axes = [(key, choices(key, raw)) for key, raw in grid.items()]
        size = math.prod(len(values) for _, values in axes)
        if len(jobs) + size > MAX_JOBS:
            raise ConfigError(f"spec grid: {size:,} combinations, more than {MAX_JOBS:,} jobs")
        for combo in product(*(values for _, values in axes)):
            params = {key: value for (key, _), value in zip(axes, combo)}
            job = _make_job(len(jobs), data.get("task"), base_pairs, params, Path(base_dir), checks)
            if job.job_id in seen:
                duplicates += 1
                continue
            seen.add(job.job_id)
            jobs.append(job)
    return BatchSpec(str(data.get("name") or default_name), jobs, duplicates,
                     text or yaml.safe_dump(data, sort_keys=False))


def _flatten(mapping: dict[str, Any], prefix: str = "") -> Iterator[tuple[str, Any]]:
    """Nested base fields as dotted keys; a gait preset mapping and scene_params stay whole."""
    for key, value in mapping.items():
        path = f"{prefix}{key}"
        if isinstance(value, dict) and path != "scene_params" and not (path == "gait" and "preset" in value):
            yield from _flatten(value, path + ".")
        else:
            yield path, value


def _make_job(index: int, task: Any, base_pairs: list[tuple[str, Any]], params: dict[str, Any],
              base_dir: Path, checks: dict[str, Any] | None) -> Job:
    where = f"spec job {index} ({', '.join(f'{k}={_short(v)}' for k, v in params.items()) or 'base'})"
    task = params.get("task", task)
    if not isinstance(task, str):
        raise ConfigError(f"{where}: no task; set `task:` at the top level of the spec or as a grid key")
    data = get_task(task).default_config().model_dump(mode="json")
    given = base_pairs + [(k, v) for k, v in params.items() if k != "task"]
    legacy = any(k == "cem" or k.startswith("cem.") for k, _ in given)
    pairs = [(_current_key(k), v) for k, v in given] + ([("preset", LEGACY_PRESET)] if legacy and all(
        k != "preset" for k, _ in given) else [])
    # A gait preset replaces the whole gait, a config preset some settings (the optimizer among them)
    # and a new optimizer its settings: they go before fields that change them.
    for key, value in sorted(pairs, key=lambda kv: (kv[0] != "gait", kv[0] != "preset", kv[0] != "optimizer.name")):
        _assign(data, key, value, where)
    if isinstance(data["robot"], str) and is_robot_file(data["robot"]):  # relative to the spec, as plan files
        data["robot"] = str((base_dir / data["robot"]).resolve())
    try:
        config = validate(data, where)
    except ConfigError as err:  # name the fields as the spec does
        raise ConfigError(str(err).replace("optimizer.", "cem.") if legacy else str(err)) from None
    plan, checked = None, config
    if config.plan_file is not None:
        resolved = base_dir / config.plan_file
        checked = config.model_copy(update={"plan_file": str(resolved)})
        try:
            plan = ContactPlan.load(resolved).to_dict()
        except PlanError as err:
            raise ConfigError(f"{where}: {err}") from None
    try:
        _check_plan(checked)
    except (PlanError, ConfigError) as err:
        raise ConfigError(f"{where}: {err}") from None
    return Job(index, job_id(config, plan, checks), config, params, plan, checks)


def _check_plan(config: SolveConfig) -> None:
    """Check the job's contact plan against its scene and robot as the solve will."""
    compiled = _compiled(config.task, config.robot, json.dumps(config.scene_params, sort_keys=True),
                         config.model.model_dump_json())
    get_task(config.task).plan_for(config, compiled)


@functools.lru_cache(maxsize=64)
def _compiled(task: str, robot: str, scene_params: str, model: str) -> CompiledScene:
    """The compiled scene of a job's task, robot and model (the same for most jobs of a spec)."""
    return build(get_task(task).scene(json.loads(scene_params)), get_robot(robot),
                 ModelConfig.model_validate_json(model))


def _current_key(key: str) -> str:
    """A spec key as today's config names it: zoco 0.1's ``cem.*`` are the cem optimizer's ``optimizer.*``."""
    return "optimizer" + key[3:] if key == "cem" or key.startswith("cem.") else key


def _assign(data: dict[str, Any], key: str, value: Any, where: str) -> None:
    if key == "threads":
        raise ConfigError(f"{where}: threads are chosen at run time (zoco batch --threads), not in the spec")
    if key == "gait":
        data["gait"] = _gait(value, data.get("gait"), where)
        return
    if key == "optimizer.name":
        data["optimizer"] = switched_optimizer(data["optimizer"], value)
        return
    if key == "preset" and value is not None:
        try:
            data.update(with_preset(data, value))
        except ConfigError as err:
            raise ConfigError(f"{where}: {err}") from None
    if key == "v_des" and isinstance(value, (int, float)) and not isinstance(value, bool):
        value = [float(value), 0.0, 0.0]
    *parents, leaf = key.split(".")
    node = data
    for i, part in enumerate(parents):
        if not isinstance(node.get(part), dict):
            missing = ".".join(parents[:i + 1])
            hint = " (the task has no gait: set gait to a preset first)" if missing == "gait" else ""
            raise ConfigError(f"{where}: {key!r}: {missing!r} is not a config section{hint}")
        node = node[part]
    if leaf not in node and parents not in (["scene_params"], ["optimizer"]):  # the optimizer's settings check theirs
        raise ConfigError(f"{where}: unknown config field {key!r}")
    node[leaf] = value


def _gait(value: Any, current: dict[str, Any] | None, where: str) -> dict[str, Any] | None:
    if value is None:
        return None
    if isinstance(value, str):
        preset, changes = value, {}
    elif isinstance(value, dict):
        changes = dict(value)
        preset = changes.pop("preset", None)
    else:
        raise ConfigError(f"{where}: gait must be a preset name or a mapping, got {short(value)}")
    if preset is not None:
        if not isinstance(preset, str) or preset not in GAITS:
            raise ConfigError(f"{where}: unknown gait preset {short(preset)}; presets: {', '.join(GAITS)}")
        gait = GaitConfig.of(GAITS[preset]).model_dump(mode="json")
    elif current is not None:
        gait = dict(current)
    else:
        raise ConfigError(f"{where}: a gait mapping without preset needs a task with a gait")
    gait.update(changes)
    return gait


def _short(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, (list, tuple)):
        return "[" + ",".join(_short(v) for v in value) + "]"
    return str(value)
