"""Cross-entropy method with momentum on a diagonal Gaussian (the paper's optimizer, Table I).

One iteration:

1. draw z_i = clip(mu + sigma * eps_i, -1, 1), eps_i ~ N(0, I), i = 1..N (with
   ``include_mean``, sample 0 is clip(mu) itself, so the current mean is always evaluated;
   with ``noise_exponent`` beta != 0, eps is colored along each actuator's knots, 1/f^beta);
2. the elite set E is the ceil(rho N) samples of lowest finite cost (infinite costs, e.g.
   diverged rollouts, never enter it); with ``min_elites`` (not in the paper) at least that many,
   as far as a fifth of N;
3. with m_E and v_E the elite set's per-coordinate mean and (biased) variance, the momentum
   update is

       mu      <- beta_mu    * m_E + (1 - beta_mu)    * mu
       sigma^2 <- beta_Sigma * v_E + (1 - beta_Sigma) * sigma^2
       sigma   <- max(sigma, sigma_min)

   i.e. beta is the weight of the *new* elite statistics (Table I: beta_mu = 0.99 follows the
   elites almost fully, beta_Sigma = 0.3 shrinks the spread slowly), and sigma_min keeps the
   search from collapsing before the iteration budget is spent. The first ``frozen_knots`` rows
   (knots) keep their mean and a zero spread.

With ``keep_elites`` (not in the paper; iCEM's memory), that share of the elite set competes again
in the next iteration's elite selection with its known cost (rollouts are deterministic, so it is
not rolled out again). If no sample has a finite cost, the distribution is left unchanged.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from zoco.optimizers.gaussian import EliteConfig, EliteOptimizer, Gaussian


class CEMConfig(EliteConfig):
    """Cross-entropy method settings (Table I defaults)."""

    name: Literal["cem"] = "cem"
    beta_mean: float = Field(0.99, ge=0, le=1, description="beta_mu, weight of the elites' mean in the update")
    beta_cov: float = Field(0.3, ge=0, le=1, description="beta_Sigma, weight of the elites' variance")


class CEM(EliteOptimizer):
    """The paper's CEM with momentum (module docstring)."""

    name = "cem"
    config_class = CEMConfig
    description = "cross-entropy method with momentum on a diagonal Gaussian (the paper's, Table I)"
    settings: CEMConfig

    def fit(self, state: Gaussian, elites: np.ndarray, elite_costs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        c = self.settings
        mean = c.beta_mean * elites.mean(axis=0) + (1.0 - c.beta_mean) * state.mean
        return mean, c.beta_cov * elites.var(axis=0) + (1.0 - c.beta_cov) * state.var
