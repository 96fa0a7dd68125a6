"""Robots: the `Robot` interface, what zoco reads from a robot's model, and the registry."""

from zoco.robots.base import Robot, RobotLayout
from zoco.robots.registry import all_robots, get_robot, register_robot

__all__ = ["Robot", "RobotLayout", "all_robots", "get_robot", "register_robot"]
