"""Rollout backends: initial state + controls `(N, T, nu)` -> states and realized contacts.

Every backend implements `RolloutBackend` and returns a `RolloutResult`; the solver never knows
which one runs. Step alignment: the result's row t (t = 0..T-1) is the state x_{t+1} reached
after applying control u_t, and the contacts of that same state. Backends simulate one extra
step internally where their contact data lags the state by one step.
"""

from zoco.rollout.base import RolloutBackend, RolloutResult, default_threads
from zoco.rollout.registry import available_backends, create_backend, register_backend, resolve_backend

__all__ = ["RolloutBackend", "RolloutResult", "available_backends", "create_backend", "default_threads",
           "register_backend", "resolve_backend"]
