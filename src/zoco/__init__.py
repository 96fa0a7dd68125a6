"""zoco: contact-explicit zero-order trajectory optimization of legged robots in MuJoCo.

The method's path through the package: a contact plan (`plan`, `gaits`) -> a robot (`robots`) in
a scene (`scenes`) -> a problem (`problem`: the settled `stance`, the `cost`'s references, the
`spline` map) -> an optimizer's samples (`optimizers`) -> a rollout backend (`rollout`) -> the cost
-> the optimizer's update (`solver`) -> the result (`result`, `metrics`) -> what is written
(`outputs`) and drawn (`pictures`); `tasks` bundle a scene, a plan and settings, `batch` runs many
solves into a dataset, `cli` is the command line.
"""

from importlib.metadata import version

from zoco.api import solve
from zoco.config import CostConfig, GaitConfig, RefineConfig, SolveConfig
from zoco.errors import ConfigError, PlanError
from zoco.gaits import GAITS, Gait
from zoco.optimizers import CEMConfig, Optimizer, OptimizerConfig, get_optimizer, register_optimizer
from zoco.plan import ContactPlan
from zoco.problem import Problem, build_problem
from zoco.result import SolveResult
from zoco.robots import Robot, get_robot, register_robot
from zoco.rollout import RolloutBackend, register_backend
from zoco.settings import ModelConfig
from zoco.tasks import Task, get_task, register_task

__version__ = version("zoco")

__all__ = ["CEMConfig", "ConfigError", "ContactPlan", "CostConfig", "GAITS", "Gait", "GaitConfig", "ModelConfig",
           "Optimizer", "OptimizerConfig", "PlanError", "Problem", "RefineConfig", "Robot", "RolloutBackend",
           "SolveConfig", "SolveResult", "Task", "build_problem", "get_optimizer", "get_robot", "get_task",
           "register_backend", "register_optimizer", "register_robot", "register_task", "solve", "__version__"]
