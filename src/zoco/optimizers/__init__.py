"""Sampling optimizers: the `Optimizer` interface, the built-in optimizers, and the registry."""

from zoco.optimizers.base import Optimizer, OptimizerConfig
from zoco.optimizers.cem import CEM, CEMConfig
from zoco.optimizers.cmaes import CMAES, CMAESConfig
from zoco.optimizers.mcem import MomentumCEM, MomentumCEMConfig
from zoco.optimizers.mppi import MPPI, MPPIConfig
from zoco.optimizers.registry import all_optimizers, get_optimizer, register_optimizer

__all__ = ["CEM", "CMAES", "MPPI", "CEMConfig", "CMAESConfig", "MPPIConfig", "MomentumCEM", "MomentumCEMConfig",
           "Optimizer", "OptimizerConfig", "all_optimizers", "get_optimizer", "register_optimizer"]
