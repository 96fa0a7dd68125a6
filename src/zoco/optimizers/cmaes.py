"""CMA-ES (Hansen's `cma` package, the ``[cma]`` extra) behind the optimizer interface, for comparison.

`cma.CMAEvolutionStrategy` runs as it does on its own, with a population of N over the knots that
are not frozen: `sample` is its ``ask`` clipped to [-1, 1] (the strategy is told the unclipped
solutions: a projection, so the starting mean is evaluated exactly, which cma's boundary
transformation would not do near the bounds), `update` its ``tell``. The first ask includes the
starting mean (``inject``), as the Gaussian optimizers' ``include_mean`` does, so a warm start is
never lost. It draws its normal deviates from the solver's generator (`cma`'s ``randn`` option): a
seed fixes a run as for the other optimizers, and numpy's global random state is left alone. A
non-finite cost (a diverged rollout) is told as a cost worse than every finite one (CMA-ES only
ranks the costs). `parents` (a count) or `elite_fraction` (a share of N) sets how many of the best
samples recombine into the next mean (cma's ``CMA_mu``); cma's default, half the population, is
hundreds of parents at zoco's N.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from pydantic import Field, model_validator

from zoco.errors import ConfigError
from zoco.optimizers.base import Optimizer, OptimizerConfig
from zoco.optimizers.gaussian import elite_count


class CMAESConfig(OptimizerConfig):
    """CMA-ES settings: the shared ones (init_std is sigma_0), how many parents; the rest is `cma`'s default."""

    name: Literal["cmaes"] = "cmaes"
    elite_fraction: float | None = Field(None, gt=0, le=1, description="share of the population whose weighted "
                                         "mean is the next mean (cma's CMA_mu = ceil(share N)); null: cma's half")
    parents: int | None = Field(None, ge=1, description="how many of the best samples recombine into the next mean "
                                "(cma's CMA_mu; at most the population: a refinement with fewer samples uses them "
                                "all); null: elite_fraction's")

    @model_validator(mode="after")
    def _one_parent_setting(self) -> CMAESConfig:
        if self.parents is not None and self.elite_fraction is not None:
            raise ValueError(f"parents ({self.parents}) and elite_fraction ({self.elite_fraction}) both set: "
                             "give one, a count or a share of the samples")
        return self

    def parent_count(self, population: int) -> int | None:
        """cma's CMA_mu for `population` samples; None: cma's own (half)."""
        if self.parents is not None:
            return min(self.parents, population)
        return None if self.elite_fraction is None else elite_count(population, self.elite_fraction)


@dataclass
class CMAState:
    """The mean to start from and, from the first `sample` on, the running strategy."""

    mean: np.ndarray
    strategy: Any = None
    asked: list | None = None


def _cma() -> Any:
    try:
        import cma
    except ImportError as err:
        raise ConfigError("optimizer cmaes needs the cma package: pip install 'zoco[cma]'") from err
    return cma


class CMAES(Optimizer):
    """CMA-ES from `cma` (module docstring)."""

    name = "cmaes"
    config_class = CMAESConfig
    description = "CMA-ES with full covariance, from the cma package (the [cma] extra)"

    def __init__(self, settings: OptimizerConfig):
        super().__init__(settings)
        self._cma = _cma()

    def init(self, mean: np.ndarray) -> CMAState:
        return CMAState(np.clip(mean, -1.0, 1.0))

    def sample(self, state: CMAState, rng: np.random.Generator, out: np.ndarray) -> np.ndarray:
        frozen = self.settings.frozen_knots
        if state.strategy is None:
            options = {"popsize": out.shape[0], "seed": float("nan"), "verbose": -9,
                       "randn": lambda *shape: rng.standard_normal(shape)}
            if (parents := self.settings.parent_count(out.shape[0])) is not None:
                options["CMA_mu"] = parents
            free = state.mean[frozen:].ravel()
            state.strategy = self._cma.CMAEvolutionStrategy(free, self.settings.init_std, options)
            state.strategy.inject([free], force=True)
        state.asked = state.strategy.ask()
        out[:, :frozen] = state.mean[:frozen]
        out[:, frozen:] = np.reshape(state.asked, (out.shape[0], -1, *out.shape[2:]))
        return np.clip(out, -1.0, 1.0, out=out)

    def update(self, state: CMAState, samples: np.ndarray, costs: np.ndarray) -> CMAState:
        finite = np.isfinite(costs)
        if not finite.any():
            return state
        worst = float(costs[finite].max())
        state.strategy.tell(state.asked, np.where(finite, costs, worst + 1.0 + abs(worst)).tolist())
        return state

    def record(self, state: CMAState) -> dict[str, float]:
        return {"sigma": float(state.strategy.sigma)} if state.strategy is not None else {}
