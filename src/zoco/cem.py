"""Cross-entropy method with momentum on a diagonal Gaussian.

Samples live in a normalized box [-1, 1]^d (see `zoco.spline.KnotControls`). One iteration:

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

import numpy as np

from zoco.config import CEMConfig


@dataclass
class Gaussian:
    """The search distribution: `mean (d...)`, `var (d...)` (same shape)."""

    mean: np.ndarray
    var: np.ndarray


def initial(mean: np.ndarray, config: CEMConfig) -> Gaussian:
    """The distribution CEM starts from: `mean (s, ...)`, spread `init_std`, the first
    `frozen_knots` rows with none."""
    var = np.full_like(mean, config.init_std**2)
    var[:config.frozen_knots] = 0.0
    return Gaussian(mean, var)


def elite_count(samples: int, elite_fraction: float) -> int:
    return max(1, math.ceil(elite_fraction * samples))


def sample(dist: Gaussian, n: int, rng: np.random.Generator, include_mean: bool,
           out: np.ndarray | None = None) -> np.ndarray:
    """`(n, *dist.mean.shape)` samples clipped to [-1, 1]."""
    shape = (n, *dist.mean.shape)
    out = np.empty(shape) if out is None else out
    rng.standard_normal(out=out)
    out *= np.sqrt(dist.var)
    out += dist.mean
    if include_mean:
        out[0] = dist.mean
    return np.clip(out, -1.0, 1.0, out=out)


def update(dist: Gaussian, samples: np.ndarray, costs: np.ndarray, config: CEMConfig) -> Gaussian:
    """One momentum CEM update (module docstring).

    Args:
        dist: current distribution, arrays of shape `(s, ...)` (knots first).
        samples: `(N, s, ...)`.
        costs: `(N,)`, may hold inf.
    """
    finite = np.flatnonzero(np.isfinite(costs))
    if finite.size == 0:
        return dist
    k = min(elite_count(len(costs), config.elite_fraction), finite.size)
    order = finite[np.argsort(costs[finite], kind="stable")[:k]]
    elites = samples[order]
    mean = config.beta_mean * elites.mean(axis=0) + (1.0 - config.beta_mean) * dist.mean
    var = config.beta_cov * elites.var(axis=0) + (1.0 - config.beta_cov) * dist.var
    np.maximum(var, config.min_std**2, out=var)
    frozen = slice(0, config.frozen_knots)
    mean[frozen], var[frozen] = dist.mean[frozen], 0.0  # exactly: the elites' mean of equal values can round
    return Gaussian(mean, var)
