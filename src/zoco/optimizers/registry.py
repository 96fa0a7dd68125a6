"""The optimizers zoco knows by name: the built-in ones (the paper's CEM, momentum CEM, MPPI, CMA-ES)
and any registered with `register_optimizer`."""

from __future__ import annotations

from zoco.optimizers.base import Optimizer
from zoco.optimizers.cem import CEM
from zoco.optimizers.cmaes import CMAES
from zoco.optimizers.mcem import MomentumCEM
from zoco.optimizers.mppi import MPPI
from zoco.plugins import Registry

OPTIMIZERS: Registry[type[Optimizer]] = Registry("optimizer", {o.name: o for o in (CEM, MomentumCEM, MPPI, CMAES)})

DEFAULT = "cem"
"""The optimizer of a config that names none (and of every zoco 0.1 config)."""


def register_optimizer(optimizer: type[Optimizer], *, replace: bool = False) -> type[Optimizer]:
    """Make the `Optimizer` subclass known as its ``name`` (``optimizer: {name: NAME}`` in configs,
    ``--optimizer NAME``); returns it, so that it can decorate the class."""
    if not (isinstance(optimizer, type) and issubclass(optimizer, Optimizer)):
        raise TypeError(f"register_optimizer takes a zoco.optimizers.Optimizer subclass, got {optimizer!r}")
    if optimizer.config_class.model_fields["name"].default != optimizer.name:
        raise ValueError(f"{optimizer.__name__}.config_class must default its name to {optimizer.name!r}")
    return OPTIMIZERS.register(optimizer.name, optimizer, replace)


def all_optimizers() -> dict[str, type[Optimizer]]:
    """Every known optimizer by name, plug-ins included."""
    return OPTIMIZERS.all()


def get_optimizer(name: str) -> type[Optimizer]:
    return OPTIMIZERS.get(name)
