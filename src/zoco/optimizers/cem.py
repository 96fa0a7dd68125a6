"""Cross-entropy method with momentum on a diagonal Gaussian (the paper's optimizer, Table I).

One iteration:

1. draw z_i = clip(mu + sigma * eps_i, -1, 1), eps_i ~ N(0, I), i = 1..N (with
   ``include_mean``, sample 0 is clip(mu) itself, so the current mean is always evaluated);
2. the elite set E is the ceil(rho N) samples of lowest finite cost (infinite costs, e.g.
   diverged rollouts, never enter it);
3. with m_E and v_E the elite set's per-coordinate mean and (biased) variance, the momentum
   update is

       mu      <- beta_mu    * m_E + (1 - beta_mu)    * mu
       sigma^2 <- beta_Sigma * v_E + (1 - beta_Sigma) * sigma^2
       sigma   <- max(sigma, sigma_min)

   i.e. beta is the weight of the *new* elite statistics (Table I: beta_mu = 0.99 follows the
   elites almost fully, beta_Sigma = 0.3 shrinks the spread slowly), and sigma_min keeps the
   search from collapsing before the iteration budget is spent. The first ``frozen_knots`` rows
   (knots) keep their mean and a zero spread.

If fewer than one sample has a finite cost, the distribution is left unchanged.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from pydantic import Field

from zoco.optimizers.base import Optimizer, OptimizerConfig


class CEMConfig(OptimizerConfig):
    """Cross-entropy method settings (Table I defaults)."""

    name: Literal["cem"] = "cem"
    elite_fraction: float = Field(0.05, gt=0, le=1, description="rho, the share of samples in the elite set")
    beta_mean: float = Field(0.99, ge=0, le=1, description="beta_mu, weight of the elites' mean in the update")
    beta_cov: float = Field(0.3, ge=0, le=1, description="beta_Sigma, weight of the elites' variance")
    min_std: float = Field(0.01, ge=0, description="floor on the std of the normalized knots")
    include_mean: bool = Field(True, description="evaluate the current mean as one of the N samples")


@dataclass
class Gaussian:
    """The search distribution: `mean (d...)`, `var (d...)` (same shape)."""

    mean: np.ndarray
    var: np.ndarray


def elite_count(samples: int, elite_fraction: float) -> int:
    return max(1, math.ceil(elite_fraction * samples))


class CEM(Optimizer):
    """The paper's CEM with momentum (module docstring)."""

    name = "cem"
    config_class = CEMConfig
    description = "cross-entropy method with momentum on a diagonal Gaussian (the paper's, Table I)"
    settings: CEMConfig

    def init(self, mean: np.ndarray) -> Gaussian:
        """Spread `init_std` around `mean (s, ...)`, the first `frozen_knots` rows with none."""
        var = np.full_like(mean, self.settings.init_std**2)
        var[:self.settings.frozen_knots] = 0.0
        return Gaussian(mean, var)

    def sample(self, state: Gaussian, rng: np.random.Generator, out: np.ndarray) -> np.ndarray:
        rng.standard_normal(out=out)
        out *= np.sqrt(state.var)
        out += state.mean
        if self.settings.include_mean:
            out[0] = state.mean
        return np.clip(out, -1.0, 1.0, out=out)

    def update(self, state: Gaussian, samples: np.ndarray, costs: np.ndarray) -> Gaussian:
        c = self.settings
        finite = np.flatnonzero(np.isfinite(costs))
        if finite.size == 0:
            return state
        k = min(elite_count(len(costs), c.elite_fraction), finite.size)
        order = finite[np.argsort(costs[finite], kind="stable")[:k]]
        elites = samples[order]
        mean = c.beta_mean * elites.mean(axis=0) + (1.0 - c.beta_mean) * state.mean
        var = c.beta_cov * elites.var(axis=0) + (1.0 - c.beta_cov) * state.var
        np.maximum(var, c.min_std**2, out=var)
        frozen = slice(0, c.frozen_knots)
        mean[frozen], var[frozen] = state.mean[frozen], 0.0  # exactly: the elites' mean of equal values can round
        return Gaussian(mean, var)

    def record(self, state: Gaussian) -> dict[str, float]:
        return {"mean_std": float(np.sqrt(state.var).mean())}
