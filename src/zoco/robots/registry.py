"""The robots zoco knows by name: the built-in Go2, and any registered with `register_robot`."""

from __future__ import annotations

from zoco.plugins import Registry
from zoco.robots.base import Robot
from zoco.robots.go2 import Go2

ROBOTS: Registry[Robot] = Registry("robot", {"go2": Go2()})


def register_robot(robot: Robot, *, replace: bool = False) -> Robot:
    """Make `robot` known as ``robot.name`` (``robot: NAME`` in configs, ``--robot NAME``); returns it."""
    if not isinstance(robot, Robot):
        raise TypeError(f"register_robot takes a zoco.robots.Robot instance, got {robot!r}")
    return ROBOTS.register(robot.name, robot, replace)


def all_robots() -> dict[str, Robot]:
    """Every known robot by name, plug-ins included."""
    return ROBOTS.all()


def get_robot(name: str) -> Robot:
    return ROBOTS.get(name)
