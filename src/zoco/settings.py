"""What configs and plug-ins share: the strict settings base, and the robot-model and simulator choices.

`ModelConfig` is the ``model:`` section of a config. The simulator's choices (integrator, friction
cone) are the keys of `INTEGRATORS` and `CONES`, which map them onto MuJoCo's enums; which robot
geoms collide (`collision`) is a name the robot defines (`zoco.robots.base.Robot.collision_sets`).
"""

from __future__ import annotations

from typing import Literal, Optional

import mujoco
from pydantic import BaseModel, ConfigDict, Field, ValidationError

INTEGRATORS = {"euler": mujoco.mjtIntegrator.mjINT_EULER,
               "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
               "rk4": mujoco.mjtIntegrator.mjINT_RK4}
CONES = {"pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL, "elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC}


class Strict(BaseModel):
    """A settings model that rejects unknown fields, NaN and infinite numbers, and checks assignments."""

    model_config = ConfigDict(extra="forbid", validate_assignment=True, allow_inf_nan=False)


class ModelConfig(Strict):
    """Robot model and simulator choices (measured; see docs/method.md)."""

    collision: Optional[str] = Field(None, description="which robot geoms collide with the world: one of the "
                                     "robot's collision sets (`zoco robots`); None: the robot's default (the "
                                     "Go2's feet_base: its feet and trunk)")
    foot_condim: Literal[1, 3, 4, 6] = Field(3, description="contact dimensionality of the end-effectors")
    foot_friction: float = Field(0.8, gt=0, description="sliding friction of the end-effectors")
    contact_dampratio: Optional[float] = Field(None, gt=0, description="damping ratio (solref's second number) of "
                                               "every robot-patch contact; None: the geoms' own, MuJoCo's default "
                                               "1. MuJoCo keeps the damping and divides the stiffness by its "
                                               "square: 3 stops the feet's rebound after landings, and the "
                                               "standing Go2 sinks 5 mm (docs/optimizers.md)")
    timestep: float = Field(0.01, gt=0, description="simulation step (s), also the plan's and the cost's step; "
                            "`horizon` counts these steps, so a gait keeps its duration only with the horizon "
                            "scaled to match (0.005 with horizon 400 for the gaits' 2 s)")
    integrator: Literal[tuple(INTEGRATORS)] = "implicitfast"  # type: ignore[valid-type]
    cone: Literal[tuple(CONES)] = "pyramidal"  # type: ignore[valid-type]
    solver_iterations: int = Field(20, ge=1)
    ls_iterations: int = Field(10, ge=1)


def problems(err: ValidationError, alias: dict[str, str] | None = None) -> str:
    """Each error as 'field.path: message'; a whole-model check's message names its fields itself.
    `alias` renames sections (as the input named them) in both."""
    return "; ".join(_problem(e, alias or {}) for e in err.errors())


def _problem(error: dict, alias: dict[str, str]) -> str:
    message = str(error["ctx"]["error"]) if error["type"] == "value_error" else error["msg"]
    if not error["loc"]:
        if error["type"] != "value_error":
            return f"(top level): {message}"
        head, dot, rest = message.partition(".")
        return f"{alias[head]}.{rest}" if dot and head in alias else message
    loc = [alias.get(str(error["loc"][0]), error["loc"][0]), *error["loc"][1:]]
    return f"{'.'.join(map(str, loc))}: {message}"
