"""The gait tasks (paper Section IV-B): a periodic gait preset on flat ground."""

from __future__ import annotations

from dataclasses import dataclass

from zoco.config import GaitConfig, SolveConfig
from zoco.errors import ConfigError
from zoco.gaits import GAITS
from zoco.scenes.base import Scene, flat_scene
from zoco.tasks.base import Task


@dataclass(frozen=True)
class GaitTask(Task):
    """A gait preset of `zoco.gaits.GAITS` (named as the task) on the flat scene, the paper's
    settings (N 1024, K 200, v_des 0.5 m/s)."""

    name: str
    description: str = ""

    def scene(self, params: dict[str, float]) -> Scene:
        if params:
            raise ConfigError(f"the flat scene takes no scene_params, got {sorted(params)}")
        return flat_scene()

    def default_config(self) -> SolveConfig:
        return SolveConfig(task=self.name, gait=GaitConfig.of(GAITS[self.name]))


GAIT_TASKS = (
    GaitTask("trot", "flat ground, diagonal pairs alternate, v_des = 0.5 m/s"),
    GaitTask("pronk", "flat ground, all feet together, v_des = 0.5 m/s"),
    GaitTask("bound", "flat ground, front pair then rear pair, v_des = 0.5 m/s"),
)
