"""The rollout backends by name, and `auto`'s choice among them."""

from __future__ import annotations

import ctypes.util
import importlib
import logging
import os
import sys

from zoco.plugins import Registry
from zoco.rollout.base import RolloutBackend
from zoco.scenes.compile import CompiledScene
from zoco.stance import Stance

BACKENDS: Registry[str | type[RolloutBackend]] = Registry("rollout backend", {
    "cpu": "zoco.rollout.cpu:CpuRollout",
    "mjx": "zoco.rollout.mjx:MjxRollout",
    "warp": "zoco.rollout.warp:WarpRollout",
})
"""Backends by name: a class, or 'module:Class' imported on first use (a GPU library's import takes seconds)."""
_EXTRAS = ("mjx", "warp")
"""The built-in backends whose packages come with zoco's extra of the same name."""
# GPU backends in the order 'auto' prefers them (MJX is what the paper used), with their GPU probes.
_GPU_PROBES = (("mjx", "gpu_available"), ("warp", "cuda_available"))

log = logging.getLogger("zoco")


def register_backend(name: str, backend: type[RolloutBackend] | str, *, replace: bool = False) -> None:
    """Make a `RolloutBackend` subclass (or 'module:Class', imported when first used) known as
    `name` (``backend: NAME`` in configs, ``--backend NAME``)."""
    if name == "auto":
        raise ValueError("'auto' is zoco's choice among the backends, not a backend's name")
    if not (isinstance(backend, str) or (isinstance(backend, type) and issubclass(backend, RolloutBackend))):
        raise TypeError(f"register_backend takes a RolloutBackend subclass or 'module:Class', got {backend!r}")
    BACKENDS.register(name, backend, replace)


def available_backends() -> list[str]:
    return list(BACKENDS)


def _backend_module(name: str):
    """The module of backend `name`; ValueError naming the extra to install when its packages are missing."""
    entry = BACKENDS.get(name)
    if not isinstance(entry, str):
        return sys.modules[entry.__module__]
    try:
        return importlib.import_module(entry.partition(":")[0])
    except ImportError as err:
        needs = f"needs the [{name}] extra (pip install 'zoco[{name}]')" if name in _EXTRAS else "cannot be imported"
        raise ValueError(f"rollout backend {name!r} {needs}: {err}") from None


def _backend_class(name: str) -> type[RolloutBackend]:
    entry = BACKENDS.get(name)
    return getattr(_backend_module(name), entry.partition(":")[2]) if isinstance(entry, str) else entry


def backend_installed(name: str) -> bool:
    """Whether backend `name`'s packages import."""
    try:
        _backend_module(name)
    except ValueError:
        return False
    return True


def _cuda_driver_present() -> bool:
    return ctypes.util.find_library("cuda") is not None or os.path.exists("/proc/driver/nvidia/version")


def resolve_backend(name: str) -> tuple[str, str]:
    """The backend to use for `name` and why: 'auto' picks the first GPU backend that is installed and
    sees a GPU, else 'cpu'. ValueError for an unknown name or one whose extra is not installed."""
    if name == "auto":
        # Without a CUDA driver no backend can see a GPU: skip importing JAX/Warp (seconds) to ask them.
        if not _cuda_driver_present():
            return "cpu", "auto: no CUDA driver, using cpu"
        for candidate, probe in _GPU_PROBES:
            if backend_installed(candidate) and getattr(_backend_module(candidate), probe)():
                return candidate, f"auto: a GPU is present, using {candidate}"
        return "cpu", "auto: no GPU backend sees a GPU, using cpu"
    if name not in available_backends():
        raise ValueError(f"unknown rollout backend {name!r}; available: {available_backends()} or 'auto'")
    _backend_module(name)
    return name, name


def create_backend(name: str, compiled: CompiledScene, stance: Stance, horizon: int,
                   threads: int | None = None, **options) -> RolloutBackend:
    """Instantiate backend `name` ('cpu', 'mjx', 'warp' or 'auto', see `resolve_backend`); `options`
    go to the backend's constructor (e.g. `x64` for mjx, `device` for warp)."""
    chosen, why = resolve_backend(name)
    if name == "auto":
        log.info("rollout backend %s", why)
    return _backend_class(chosen)(compiled, stance, horizon, threads, **options)
