"""CEM with an extrapolating momentum and temperature-weighted elites (the paper's authors' later
variant; not the paper's Table I, which is `cem`).

One iteration, on a diagonal Gaussian (mu, sigma^2):

1. draw N samples as `cem` does (sample 0 the mean with ``include_mean``);
2. the elite set E: the ceil(rho N) samples of lowest finite cost (at least ``min_elites``, as far
   as a fifth of N), plus the elites kept from the last iteration with ``keep_elites`` (their
   known costs; rollouts are deterministic);
3. elite weights w_e = exp(-c~_e / tau) / sum, with c~_e = (c_e - c_min) / (c_max - c_min) the
   elite costs scaled to [0, 1] (tau = ``temperature``; none: equal weights, as in `cem`);
4. with m_E, v_E the weighted mean and variance of the elites and kappa = gamma / (1 - gamma)
   (gamma = ``momentum``; gamma = 0.5 gives kappa = 1, the elites' statistics themselves):

       mu      <- mu      + kappa   * (m_E - mu)
       sigma^2 <- sigma^2 + kappa_S * (v_E - sigma^2),   sigma <- max(sigma, sigma_min)

   gamma > 0.5 extrapolates past the elites along their direction of improvement, and the spread
   shrinks (or grows) faster in the same proportion (kappa_S from ``cov_momentum``).

Diagonal, not full covariance: the elite set of N = 1024 (51 samples) cannot estimate a full
covariance over s x nu = 240 knots (it is rank-deficient). The first ``frozen_knots`` rows keep
their mean and a zero spread.
"""

from __future__ import annotations

from typing import Literal, Optional

import numpy as np
from pydantic import Field

from zoco.optimizers.gaussian import EliteConfig, EliteOptimizer, Gaussian


class MomentumCEMConfig(EliteConfig):
    """Momentum CEM settings."""

    name: Literal["mcem"] = "mcem"
    momentum: float = Field(0.5, ge=0, lt=1, description="gamma of the mean's step gamma / (1 - gamma) toward the "
                            "elites (0.5: onto them; more: past them)")
    cov_momentum: float = Field(0.25, ge=0, lt=1, description="gamma of the variance's step toward the elites'")
    temperature: Optional[float] = Field(None, gt=0, description="tau, elite weights exp(-c~/tau) over the elite "
                                         "costs scaled to [0, 1]; none: equal weights")


def elite_weights(costs: np.ndarray, temperature: float | None) -> np.ndarray:
    """Normalized weights of elites of `costs` (finite, lowest first): equal without a temperature."""
    if temperature is None:
        return np.full(costs.size, 1.0 / costs.size)
    spread = costs[-1] - costs[0]
    scaled = (costs - costs[0]) / spread if spread > 0 else np.zeros_like(costs)
    weights = np.exp(-scaled / temperature)
    return weights / weights.sum()


class MomentumCEM(EliteOptimizer):
    """CEM with an extrapolating momentum and temperature-weighted elites (module docstring)."""

    name = "mcem"
    config_class = MomentumCEMConfig
    description = "CEM with momentum gamma / (1 - gamma), temperature-weighted and optionally kept elites"
    settings: MomentumCEMConfig

    def fit(self, state: Gaussian, elites: np.ndarray, elite_costs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        c = self.settings
        w = elite_weights(elite_costs, c.temperature).reshape((-1,) + (1,) * (elites.ndim - 1))
        elite_mean = (w * elites).sum(axis=0)
        elite_var = (w * (elites - elite_mean) ** 2).sum(axis=0)
        kappa, kappa_cov = c.momentum / (1.0 - c.momentum), c.cov_momentum / (1.0 - c.cov_momentum)
        mean = np.clip(state.mean + kappa * (elite_mean - state.mean), -1.0, 1.0)  # extrapolation stays in the box
        return mean, state.var + kappa_cov * (elite_var - state.var)
