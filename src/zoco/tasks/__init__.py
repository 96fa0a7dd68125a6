"""Tasks: the `Task` interface, the built-in gait and gap tasks, and the registry."""

from zoco.tasks.base import Task
from zoco.tasks.gaits import GaitTask
from zoco.tasks.gap import GapTask
from zoco.tasks.registry import all_tasks, get_task, register_task

__all__ = ["GaitTask", "GapTask", "Task", "all_tasks", "get_task", "register_task"]
