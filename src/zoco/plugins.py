"""Registries of plug-ins (tasks, robots, optimizers, rollout backends), and plug-ins from other
packages: modules named under the ``zoco.plugins`` entry-point group.

A package that adds a task, robot or optimizer declares, in its ``pyproject.toml``::

    [project.entry-points."zoco.plugins"]
    my_tasks = "my_package.zoco_tasks"     # a module that calls zoco.register_task(...) on import

zoco imports every such module once, the first time a registry is asked for its names, so that the
command line (and batch workers) know the plug-ins without being told.
"""

from __future__ import annotations

from collections.abc import Iterator
from importlib.metadata import entry_points
from typing import Generic, TypeVar

from zoco.errors import ConfigError

GROUP = "zoco.plugins"
_loaded: list[str] | None = None

T = TypeVar("T")


def load_plugins() -> tuple[str, ...]:
    """Import every module of the ``zoco.plugins`` entry points, once; their names. A plug-in that
    looks a name up while it is imported sees the plug-ins loaded before it."""
    global _loaded
    if _loaded is None:
        _loaded = []
        for point in entry_points(group=GROUP):
            try:
                point.load()
            except Exception as err:
                raise ConfigError(f"plug-in {point.name!r} ({point.value}) failed to import: {err}") from err
            _loaded.append(point.name)
    return tuple(_loaded)


class Registry(Generic[T]):
    """Named entries of one kind (e.g. "robot"): the built-in ones, then any registered.

    Args:
        kind: what an entry is, for messages ("unknown robot 'spot'; available robots: go2").
        entries: the built-in entries by name.
    """

    def __init__(self, kind: str, entries: dict[str, T]):
        self.kind = kind
        self.entries = dict(entries)

    def register(self, name: str, entry: T, replace: bool = False) -> T:
        if name in self.entries and not replace:
            raise ValueError(f"{self.kind} {name!r} is already registered (replace=True replaces it)")
        self.entries[name] = entry
        return entry

    def all(self) -> dict[str, T]:
        """Every entry by name, plug-ins included."""
        load_plugins()
        return dict(self.entries)

    def get(self, name: str) -> T:
        """The entry `name`; ConfigError listing the known names otherwise."""
        known = self.all()
        if name not in known:
            raise ConfigError(f"unknown {self.kind} {name!r}; available {self.kind}s: {', '.join(sorted(known))}")
        return known[name]

    def __iter__(self) -> Iterator[str]:
        return iter(sorted(self.all()))
