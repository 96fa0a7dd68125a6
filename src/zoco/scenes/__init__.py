"""Scenes: contact patches and start poses (`base`), compiled with a robot into a model (`compile`)."""

from zoco.scenes.base import Patch, Scene, flat_scene
from zoco.scenes.compile import CompiledScene, build

__all__ = ["CompiledScene", "Patch", "Scene", "build", "flat_scene"]
