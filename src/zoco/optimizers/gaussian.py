"""What the Gaussian sampling optimizers share: the search distribution, its samples (white or
colored noise over the knots), the elite set and the memory of last iteration's elites (iCEM's
elite reuse and colored noise, Pinneri et al. 2020)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from colorednoise import powerlaw_psd_gaussian
from pydantic import Field

from zoco.optimizers.base import Optimizer, OptimizerConfig


@dataclass
class Gaussian:
    """A diagonal Gaussian over the knots: `mean (d...)`, `var (d...)` (same shape). `kept (m, d...)`
    and `kept_costs (m,)` are the elites an update carries into the next one (none by default)."""

    mean: np.ndarray
    var: np.ndarray
    kept: np.ndarray | None = None
    kept_costs: np.ndarray | None = None


def frozen_spread(mean: np.ndarray, std: float, frozen_knots: int) -> np.ndarray:
    """The variance `std`^2 everywhere but on the first `frozen_knots` rows (knots), which get none."""
    var = np.full_like(mean, std**2)
    var[:frozen_knots] = 0.0
    return var


def draw(state: Gaussian, rng: np.random.Generator, out: np.ndarray, include_mean: bool,
         noise_exponent: float = 0.0) -> np.ndarray:
    """`out (N, s, ...)` filled with clip(mean + std * eps, -1, 1); with `include_mean`, row 0 is the mean.

    eps is standard normal, white by default; with `noise_exponent` beta != 0 it is colored along the
    knots (axis 1): each actuator's deviations over its s knots have a power spectrum 1 / f^beta (unit
    variance about their own mean), so that neighbouring knots move together for beta > 0 (iCEM's
    pink and red noise) and apart for beta < 0 (blue noise), more so the larger |beta|.
    """
    if noise_exponent:
        time_last = (out.shape[0], *out.shape[2:], out.shape[1])
        out[...] = np.moveaxis(powerlaw_psd_gaussian(noise_exponent, time_last, random_state=rng), -1, 1)
    else:
        rng.standard_normal(out=out)  # not the colored path at beta 0: the paper's runs stay bit for bit
    out *= np.sqrt(state.var)
    out += state.mean
    if include_mean:
        out[0] = state.mean
    return np.clip(out, -1.0, 1.0, out=out)


MIN_ELITES_SHARE = 0.2
"""The most of N that ``min_elites`` raises the elite set to: with N no larger than the floor, the
elites would be every sample and CEM would not select at all. A fifth is the best share measured on
the pronk at N 128 (26 elites; 52 there was worse, docs/optimizers.md)."""


def elite_count(samples: int, elite_fraction: float, min_elites: int = 1) -> int:
    """ceil(`elite_fraction` N), raised to `min_elites` but by that floor to no more than
    ceil(`MIN_ELITES_SHARE` N); at least 1."""
    floor = min(min_elites, math.ceil(MIN_ELITES_SHARE * samples))
    return max(1, floor, math.ceil(elite_fraction * samples))


def with_kept(state: Gaussian, samples: np.ndarray, costs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The iteration's samples and costs, with the elites `state` kept from the last update appended."""
    if state.kept is None:
        return samples, costs
    return np.concatenate([samples, state.kept]), np.concatenate([costs, state.kept_costs])


def lowest(costs: np.ndarray, count: int) -> np.ndarray:
    """Indices of the `count` lowest finite costs, lowest first (ties: the earlier sample); fewer if
    fewer are finite (an infinite or NaN cost, e.g. a diverged rollout, never counts)."""
    finite = np.flatnonzero(np.isfinite(costs))
    return finite[np.argsort(costs[finite], kind="stable")[:count]]


def keep(state: Gaussian, samples: np.ndarray, costs: np.ndarray, order: np.ndarray, share: float) -> None:
    """Sets `state.kept` to the best `share` of the elites `order` (copies: the solver reuses its buffers)."""
    if share <= 0 or order.size == 0:
        return
    best = order[:max(1, math.ceil(share * order.size))]
    state.kept, state.kept_costs = samples[best].copy(), costs[best].copy()


class GaussianConfig(OptimizerConfig):
    """The settings of an optimizer that samples a `Gaussian` (`GaussianOptimizer`)."""

    include_mean: bool = Field(True, description="evaluate the current mean as one of the N samples")
    noise_exponent: float = Field(0.0, ge=-8, le=8, description="beta of colored noise: the deviations' power "
                                  "spectrum along each actuator's knots is 1/f^beta (iCEM's > 0: neighbouring knots "
                                  "together; < 0: apart; 0: white, the paper)")
    anneal_color: bool = Field(False, description="scale noise_exponent by the searched knots' mean std over init_std "
                               "(at most 1): colored while the search is wide, toward white as it narrows")


class GaussianOptimizer(Optimizer):
    """An optimizer whose state is a `Gaussian`: it starts at `init_std` around the mean (no spread on
    the frozen knots) and draws with `draw`; its settings are a `GaussianConfig`. Subclasses update."""

    def init(self, mean: np.ndarray) -> Gaussian:
        """Spread `init_std` around `mean (s, ...)`, the first `frozen_knots` rows with none."""
        return Gaussian(mean, frozen_spread(mean, self.settings.init_std, self.settings.frozen_knots))

    def sample(self, state: Gaussian, rng: np.random.Generator, out: np.ndarray) -> np.ndarray:
        return draw(state, rng, out, self.settings.include_mean, self.noise_exponent(state))

    def noise_exponent(self, state: Gaussian) -> float:
        """The colored noise's beta for `state`: `noise_exponent`, with `anneal_color` times the
        searched (unfrozen) knots' mean std over `init_std`, at most 1."""
        c = self.settings
        searched = state.var[c.frozen_knots:]
        if not (c.anneal_color and c.noise_exponent and searched.size):
            return c.noise_exponent
        return c.noise_exponent * min(1.0, float(np.sqrt(searched).mean()) / c.init_std)

    def record(self, state: Gaussian) -> dict[str, float]:
        row = {"mean_std": float(np.sqrt(state.var).mean())}
        if self.settings.anneal_color:
            row["noise_exponent"] = self.noise_exponent(state)
        return row

    def elites(self, state: Gaussian, samples: np.ndarray,
               costs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The samples and costs with the elites `state` kept appended, and the indices of the elite
        set (`EliteConfig.elite_count` lowest finite costs) in them, lowest first; empty if none is finite."""
        count = self.settings.elite_count(len(costs))
        samples, costs = with_kept(state, samples, costs)
        return samples, costs, lowest(costs, count)

    def next_state(self, state: Gaussian, mean: np.ndarray, var: np.ndarray) -> Gaussian:
        """The Gaussian of `mean` and `var` floored at `min_std`, the frozen knots as in `state` with no spread."""
        np.maximum(var, self.settings.min_std**2, out=var)
        frozen = slice(0, self.settings.frozen_knots)
        mean[frozen], var[frozen] = state.mean[frozen], 0.0  # exactly: the elites' mean of equal values can round
        return Gaussian(mean, var)


class EliteConfig(GaussianConfig):
    """The settings of an optimizer that refits a Gaussian to its elite set (`EliteOptimizer`)."""

    elite_fraction: float = Field(0.05, gt=0, le=1, description="rho, the share of samples in the elite set")
    min_elites: int = Field(1, ge=1, description="floor on the elite set's size, ceil(rho N) otherwise; the floor "
                            "takes at most a fifth of N (1: none, the paper)")
    min_std: float = Field(0.01, ge=0, description="floor on the std of the normalized knots")
    keep_elites: float = Field(0.0, ge=0, le=1, description="share of the elite set that competes again in the next "
                               "iteration with its known cost (iCEM's memory; 0: none, the paper)")

    def elite_count(self, samples: int) -> int:
        """The elite set's size among `samples` new samples (`elite_count`, the module function)."""
        return elite_count(samples, self.elite_fraction, self.min_elites)


class EliteOptimizer(GaussianOptimizer):
    """A Gaussian optimizer that refits to its elite set (its settings an `EliteConfig`): subclasses
    say how, in `fit`."""

    def fit(self, state: Gaussian, elites: np.ndarray, elite_costs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The next mean and variance from `elites (m, d...)`, lowest cost first."""
        raise NotImplementedError

    def update(self, state: Gaussian, samples: np.ndarray, costs: np.ndarray) -> Gaussian:
        samples, costs, order = self.elites(state, samples, costs)
        if order.size == 0:
            return state
        new = self.next_state(state, *self.fit(state, samples[order], costs[order]))
        keep(new, samples, costs, order, self.settings.keep_elites)
        return new
