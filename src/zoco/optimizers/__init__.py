"""Sampling optimizers: the `Optimizer` interface, the paper's CEM, and the registry."""

from zoco.optimizers.base import Optimizer, OptimizerConfig
from zoco.optimizers.cem import CEM, CEMConfig
from zoco.optimizers.registry import all_optimizers, get_optimizer, register_optimizer

__all__ = ["CEM", "CEMConfig", "Optimizer", "OptimizerConfig", "all_optimizers", "get_optimizer", "register_optimizer"]
