"""The tasks zoco knows by name: the built-in ones, and any registered with `register_task`."""

from __future__ import annotations

from zoco.plugins import Registry
from zoco.tasks.base import Task
from zoco.tasks.gaits import GAIT_TASKS
from zoco.tasks.gap import GapTask

TASKS: Registry[Task] = Registry("task", {task.name: task for task in (*GAIT_TASKS, GapTask())})


def register_task(task: Task, *, replace: bool = False) -> Task:
    """Make `task` known as ``task.name`` (``zoco solve NAME``, ``task: NAME`` in configs and batch
    specs); returns it."""
    if not isinstance(task, Task):
        raise TypeError(f"register_task takes a zoco.tasks.Task instance, got {task!r}")
    return TASKS.register(task.name, task, replace)


def all_tasks() -> dict[str, Task]:
    """Every known task by name, plug-ins included."""
    return TASKS.all()


def get_task(name: str) -> Task:
    return TASKS.get(name)
