"""The optimizer interface: Algorithm 1 of the paper, with the sampling distribution's update left open.

A sampling optimizer searches the normalized spline knots, a box [-1, 1]^(s x nu) (see
`zoco.spline.KnotControls`). The solver drives it (hydrax's `SamplingBasedController` split):

    state = optimizer.init(mean)                      # mean (s, nu): the starting knots
    for k in range(settings.iterations):
        optimizer.sample(state, rng, out=knots)       # (N, s, nu), each in [-1, 1]
        costs = rollout and score knots               # (N,), inf where a rollout diverged
        state = optimizer.update(state, knots, costs)
        history row |= optimizer.record(state)

The solver keeps the best sample ever seen (the paper's "return best control sequence"), times the
stages, handles warm starts and the refinement phase, and makes the first `frozen_knots` knots of
every sample those of `init`'s mean, whatever the optimizer drew. An optimizer is one file: a
settings class (a subclass of `OptimizerConfig` whose `name` is a ``Literal``) and an `Optimizer`
subclass, made known with `zoco.register_optimizer`.
"""

from __future__ import annotations

import abc
from typing import Any, ClassVar

import numpy as np
from pydantic import Field

from zoco.settings import Strict


class OptimizerConfig(Strict):
    """The settings every optimizer has (the ``optimizer:`` section of a config; each optimizer's
    own settings extend these). `samples` and `iterations` are the budget, N and K."""

    name: str = Field(description="which optimizer (see `zoco optimizers`)")
    samples: int = Field(1024, ge=2, description="N, samples per iteration")
    iterations: int = Field(200, ge=1, description="K, iterations")
    init_std: float = Field(0.15, gt=0, description="initial spread (std) of the normalized knots")
    frozen_knots: int = Field(0, ge=0, description="the first this many knots of every actuator keep the initial "
                              "mean: with warm_start, only the end of a result is searched (the spline is global: "
                              "the controls between frozen knots change too, less the further back)")


class Optimizer(abc.ABC):
    """A sampling optimizer over normalized knots (see the module docstring).

    Attributes:
        name: the name configs use (``optimizer: {name: ...}``) and ``--optimizer`` takes.
        config_class: its settings class.
        description: one line for ``zoco optimizers``.
    """

    name: ClassVar[str]
    config_class: ClassVar[type[OptimizerConfig]]
    description: ClassVar[str] = ""

    def __init__(self, settings: OptimizerConfig):
        if not isinstance(settings, self.config_class):
            raise TypeError(f"{type(self).__name__} takes {self.config_class.__name__}, got {type(settings).__name__}")
        self.settings = settings

    @abc.abstractmethod
    def init(self, mean: np.ndarray) -> Any:
        """The search state to start from, around `mean (s, nu)` (normalized knots)."""

    @abc.abstractmethod
    def sample(self, state: Any, rng: np.random.Generator, out: np.ndarray) -> np.ndarray:
        """Draw `out.shape[0]` samples of knots into `out (N, s, nu)`, each in [-1, 1]; returns `out`."""

    @abc.abstractmethod
    def update(self, state: Any, samples: np.ndarray, costs: np.ndarray) -> Any:
        """The next state from the scored samples: `samples (N, s, nu)`, `costs (N,)` (may hold inf)."""

    def record(self, state: Any) -> dict[str, float]:
        """Numbers of `state` for the iteration's history row (e.g. the sampling spread)."""
        return {}
