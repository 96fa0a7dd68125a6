"""A batch job's identity: a content hash of its resolved config, stable across zoco versions.

Settings added since a dataset layout are hashed only when they differ from their defaults, so that
datasets written by older versions resume without rerunning their jobs.
"""

from __future__ import annotations

import hashlib
import json
from typing import Any

from zoco.config import ADDED_SINCE_SAVED_FIELDS, DEFAULT_ROBOT, SolveConfig
from zoco.optimizers.cem import CEMConfig
from zoco.robots.registry import get_robot
from zoco.settings import ModelConfig

_CEM_SINCE_0_1 = {"anneal_color", "keep_elites", "min_elites", "noise_exponent"}
"""CEM settings zoco 0.1 did not have: hashed only when they differ from their defaults."""
_MODEL_SINCE_0_2 = {"contact_dampratio"}
"""Model settings zoco 0.2 did not have: hashed likewise, so that 0.2's datasets resume too."""
_OPTIMIZER_SINCE_0_2 = {"cmaes": {"elite_fraction", "parents"},
                        "mcem": {"anneal_color", "min_elites", "noise_exponent"},
                        "mppi": {"anneal_color", "noise_exponent"}}
"""Other optimizers' settings zoco 0.2 did not have, by optimizer: hashed likewise."""


def job_id(config: SolveConfig, plan: dict[str, Any] | None, robustness: dict[str, Any] | None = None) -> str:
    """16 hex digits of SHA-256 over the config (threads and the preset's name aside), with
    the plan file's content `plan` in place of its path, and the spec's `robustness` section if any
    (it changes what the entry holds). A config that zoco 0.1 could express is
    hashed in 0.1's layout (CEM's settings under ``cem``, the default robot unnamed and its collision
    set named), so that datasets written by 0.1 resume without rerunning their jobs."""
    data = config.model_dump(mode="json")
    del data["threads"], data["preset"]  # its values are hashed, not the name that set them
    if plan is not None:
        data["plan_file"] = plan
    data = _without_added_defaults(data, set(ADDED_SINCE_SAVED_FIELDS), SolveConfig(task=config.task))  # newer fields
    data["model"] = _without_added_defaults(data["model"], _MODEL_SINCE_0_2, ModelConfig())
    if data["robot"] == DEFAULT_ROBOT:
        del data["robot"]
        if data["model"]["collision"] is None:
            data["model"]["collision"] = get_robot(DEFAULT_ROBOT).collision_sets[0]
    if data["optimizer"]["name"] == "cem":
        cem = {k: v for k, v in data.pop("optimizer").items() if k != "name"}
        data["cem"] = _without_added_defaults(cem, _CEM_SINCE_0_1, CEMConfig())
    else:
        added = _OPTIMIZER_SINCE_0_2.get(data["optimizer"]["name"], set())
        data["optimizer"] = _without_added_defaults(data["optimizer"], added, type(config.optimizer)())
    if robustness is not None:
        data["robustness"] = robustness
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:16]


def _without_added_defaults(section: dict[str, Any], added: set[str], defaults: Any) -> dict[str, Any]:
    """`section` without the settings of `added` (newer than the hashed layout) that are at their defaults."""
    return {k: v for k, v in section.items() if k not in added or v != getattr(defaults, k)}
