"""Model predictive path integral (MPPI): the exponentially weighted average of Algorithm 1.

One iteration, around a mean mu with a spread sigma that MPPI does not learn:

1. draw z_i = clip(mu + sigma * eps_i, -1, 1), i = 1..N (sample 0 the mean with ``include_mean``;
   eps white, or colored along the knots with ``noise_exponent``, as in `cem`);
2. weights w_i = exp(-(c_i - c_min) / lambda) / sum over the samples of finite cost, lambda the
   ``temperature`` in cost units; with ``adaptive_ess``, lambda is chosen every iteration (by
   bisection) so that the weights' effective sample size (sum w)^2 / sum w^2 is that share of the
   finite samples: the update then does not depend on the scale of the cost;
3. mu <- sum_i w_i z_i, and sigma <- max(sigma * ``std_decay``, ``min_std``): a decay below 1
   anneals the noise (as DIAL-MPC does over its iterations).

The first ``frozen_knots`` rows keep their mean and a zero spread. If no sample has a finite cost,
the state is left unchanged.
"""

from __future__ import annotations

import math
from typing import Literal, Optional

import numpy as np
from pydantic import Field

from zoco.optimizers.gaussian import Gaussian, GaussianConfig, GaussianOptimizer


class MPPIConfig(GaussianConfig):
    """MPPI settings."""

    name: Literal["mppi"] = "mppi"
    temperature: float = Field(1.0, gt=0, description="lambda, in cost units (ignored with adaptive_ess)")
    adaptive_ess: Optional[float] = Field(None, gt=0, le=1, description="choose lambda each iteration so that the "
                                          "weights' effective sample size is this share of the finite samples")
    std_decay: float = Field(1.0, gt=0, le=1, description="the spread is multiplied by this after every update "
                             "(1: fixed noise; less: annealing)")
    min_std: float = Field(0.0, ge=0, description="floor on the annealed std")


def path_integral_weights(costs: np.ndarray, temperature: float) -> np.ndarray:
    """exp(-(c - c_min) / temperature), normalized, for finite `costs`."""
    weights = np.exp(-(costs - costs.min()) / temperature)
    return weights / weights.sum()


def effective_share(weights: np.ndarray) -> float:
    """The effective sample size of normalized `weights` as a share of their number, in (0, 1]."""
    return 1.0 / (weights.size * float(np.square(weights).sum()))


def adaptive_temperature(costs: np.ndarray, share: float) -> float:
    """The temperature whose weights over `costs` have an effective sample size of `share` of them:
    bisection on log(lambda), the share growing with lambda (from 1/n at 0 to 1 at infinity)."""
    spread = float(costs.max() - costs.min())
    if spread == 0.0:
        return 1.0  # every weight equal at any temperature
    low, high = math.log(spread * 1e-9), math.log(spread * 1e9)
    for _ in range(60):
        middle = 0.5 * (low + high)
        if effective_share(path_integral_weights(costs, math.exp(middle))) < share:
            low = middle
        else:
            high = middle
    return math.exp(high)


class MPPI(GaussianOptimizer):
    """MPPI with an optional adaptive temperature and noise annealing (module docstring)."""

    name = "mppi"
    config_class = MPPIConfig
    description = "model predictive path integral: exponentially weighted mean, fixed or annealed noise"
    settings: MPPIConfig

    def update(self, state: Gaussian, samples: np.ndarray, costs: np.ndarray) -> Gaussian:
        c = self.settings
        finite = np.flatnonzero(np.isfinite(costs))
        if finite.size == 0:
            return state
        scored = costs[finite]
        temperature = adaptive_temperature(scored, c.adaptive_ess) if c.adaptive_ess else c.temperature
        weights = path_integral_weights(scored, temperature)
        return self.next_state(state, np.tensordot(weights, samples[finite], axes=1), state.var * c.std_decay**2)
