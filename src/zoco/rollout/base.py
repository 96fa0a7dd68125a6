"""The rollout-backend interface and the backend registry."""

from __future__ import annotations

import abc
import importlib
import os
from dataclasses import dataclass

import numpy as np

from zoco.scene import CompiledScene
from zoco.stance import Stance


@dataclass
class RolloutResult:
    """What one batch of rollouts produced (row t is state x_{t+1}).

    Attributes:
        qpos: `(N, T, nq)`.
        qvel: `(N, T, nv)`.
        touching: `(N, T, n_ee, n_patches)` bool, foot i touches patch j.
        robot_contacts: `(N, T, n_robot_patches)` int, number of robot bodies touching each of the
            scene's `robot_contact_patches`.
        diverged: `(N,)` bool, the simulation went unstable (NaN, or MuJoCo reset the state).
    """

    qpos: np.ndarray
    qvel: np.ndarray
    touching: np.ndarray
    robot_contacts: np.ndarray
    diverged: np.ndarray


class RolloutBackend(abc.ABC):
    """Rolls out open-loop servo targets from one fixed initial stance.

    Args:
        compiled: compiled scene (model and sensor layout).
        stance: initial state and solver warm start, restored for every sample.
        horizon: T.
        threads: worker threads, or None for all cores (backends that do not use threads ignore it).
    """

    name: str = "base"
    stepping_time: float = 0.0
    """Seconds spent in the simulator call itself, accumulated over `rollout` calls."""

    def __init__(self, compiled: CompiledScene, stance: Stance, horizon: int, threads: int | None = None):
        self.compiled = compiled
        self.stance = stance
        self.horizon = horizon
        self.threads = threads or default_threads()

    @abc.abstractmethod
    def rollout(self, ctrl: np.ndarray) -> RolloutResult:
        """Roll out `ctrl (N, T, nu)` from the stance."""

    def close(self) -> None:
        """Release threads and buffers."""

    def __enter__(self) -> "RolloutBackend":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def describe(self) -> str:
        return f"{self.name} ({self.threads} threads)"


def default_threads() -> int:
    """All cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


_BACKENDS = {
    "cpu": ("zoco.rollout.cpu", "CpuRollout"),
}


def available_backends() -> list[str]:
    return sorted(_BACKENDS)


def create_backend(name: str, compiled: CompiledScene, stance: Stance, horizon: int,
                   threads: int | None = None) -> RolloutBackend:
    """Instantiate backend `name` ('cpu', ...)."""
    if name not in _BACKENDS:
        raise ValueError(f"unknown rollout backend {name!r}; available: {available_backends()}")
    module, cls = _BACKENDS[name]
    return getattr(importlib.import_module(module), cls)(compiled, stance, horizon, threads)
