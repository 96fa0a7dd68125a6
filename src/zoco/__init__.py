"""zoco: contact-explicit zero-order trajectory optimization of legged robots in MuJoCo."""

from zoco.config import CEMConfig, ConfigError, CostConfig, ModelConfig, SolveConfig
from zoco.plan import GAITS, ContactPlan, Gait, PlanError
from zoco.solver import SolveResult, build_problem, solve
from zoco.tasks import TASKS, get_task

__version__ = "0.1.0"

__all__ = ["CEMConfig", "ConfigError", "ContactPlan", "CostConfig", "GAITS", "Gait", "ModelConfig", "PlanError",
           "SolveConfig", "SolveResult", "TASKS", "build_problem", "get_task", "solve", "__version__"]
