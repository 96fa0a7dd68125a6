"""A spec's ``robustness:`` section: every solved trajectory replayed open loop on plants drawn from
a perturb file (`zoco.plant`), its survival stored with the trajectory's metrics.

    robustness:
      draws: 8               # plants per trajectory
      perturb: family.yaml   # a perturb file (relative to the spec's folder), or the mapping itself
      seed: 0                # of the draws (the same plants for every trajectory)
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from pydantic import Field, ValidationError

from zoco.errors import ConfigError
from zoco.plant import PerturbConfig, read_perturb_file, robustness
from zoco.problem import Problem
from zoco.settings import Strict, problems


class RobustnessSpec(Strict):
    draws: int = Field(8, ge=1, le=10_000, description="plants drawn per trajectory")
    perturb: PerturbConfig = Field(description="the family of plants (a perturb file's mapping)")
    seed: int = Field(0, ge=0, description="seed of the draws")


def parse_robustness(data: Any, base_dir: Path) -> dict[str, Any] | None:
    """The spec's ``robustness`` section, checked, its perturb file read: JSON data for the jobs
    (workers need no access to the spec's files); None without one."""
    if data is None:
        return None
    if not isinstance(data, dict):
        raise ConfigError("spec robustness: expected a mapping with keys draws, perturb, seed")
    data = dict(data)
    if isinstance(data.get("perturb"), str):
        data["perturb"] = read_perturb_file(str(base_dir / data["perturb"])).model_dump(mode="json")
    try:
        return RobustnessSpec.model_validate(data).model_dump(mode="json")
    except ValidationError as err:
        raise ConfigError(f"spec robustness: {problems(err)}") from None


def measure(section: dict[str, Any], problem: Problem, ctrl: np.ndarray) -> dict[str, Any]:
    """The trajectory `ctrl` on the section's plants: draws, seed, the share survived (no fall) and
    each draw's realized contact error and fall."""
    spec = RobustnessSpec.model_validate(section)
    records = robustness(problem, ctrl, spec.perturb, spec.draws, spec.seed)
    fell = [r["fell"] for r in records]
    return {"draws": spec.draws, "seed": spec.seed, "survival": 1.0 - sum(fell) / spec.draws,
            "contact_errors": [r["realized_contact_error"] for r in records], "fell": fell}
