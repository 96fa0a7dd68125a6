"""The rollout-backend interface: initial stance + controls `(N, T, nu)` -> states and contacts."""

from __future__ import annotations

import abc
import os
from dataclasses import dataclass

import numpy as np

from zoco.scenes.compile import CompiledScene
from zoco.stance import Stance

DIVERGENCE_LIMIT = 1e10
"""mjMAXVAL: C MuJoCo resets a simulation whose qpos, qvel or qacc exceed it; the GPU backends flag
those rollouts as diverged the same way."""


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

    def _check_controls(self, ctrl: np.ndarray) -> None:
        """ValueError unless `ctrl` is `(N, T, nu)`."""
        if ctrl.ndim != 3 or ctrl.shape[1:] != (self.horizon, self.compiled.model.nu):
            raise ValueError(f"controls must be (N, {self.horizon}, {self.compiled.model.nu}), got {ctrl.shape}")

    def control_buffer(self, n: int) -> np.ndarray:
        """An `(n, T, nu)` array to write controls into; passing it back to `rollout` lets a
        backend skip copying the controls into its own input buffer."""
        return np.empty((n, self.horizon, self.compiled.model.nu))

    def restart(self, stance: Stance) -> None:
        """Roll out from `stance` from now on (receding-horizon planning, `zoco.mpc`)."""
        raise ValueError(f"the {self.name} backend cannot restart its rollouts from a new state; zoco mpc plans "
                         "on the cpu backend (--backend cpu)")

    def close(self) -> None:  # noqa: B027 - a backend without threads or buffers has nothing to release
        """Release threads and buffers."""

    def __enter__(self) -> RolloutBackend:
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
