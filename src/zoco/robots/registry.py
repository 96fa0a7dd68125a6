"""The robots zoco knows: the built-in Go2, any registered with `register_robot`, and robot files."""

from __future__ import annotations

from zoco.plugins import Registry
from zoco.robots.base import Robot
from zoco.robots.go2 import Go2
from zoco.robots.mjcf import is_robot_file, load_robot_file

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
    """A registered robot by name, or the robot of a robot file (a path ending in .yaml or .yml)."""
    return load_robot_file(name) if is_robot_file(name) else ROBOTS.get(name)
