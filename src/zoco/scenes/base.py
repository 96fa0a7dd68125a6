"""Scenes: named contact patches (the surfaces a contact plan refers to) and where the robot starts.

A *patch* is a named world geom that a contact plan can refer to (``floor``, ``wall_left``, ...).
A patch is its geom's upper face (local +z): an end-effector touches a box patch only where the
contact normal lies within the patch's `face_angle` of that face's normal, so a foot against a
platform's side or on a wall slab's end does not count as standing on it. `zoco.scenes.compile`
turns a scene and a robot into one MuJoCo model with the contact sensors zoco reads.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal


@dataclass(frozen=True)
class Patch:
    """A named contact surface.

    Attributes:
        name: name used by contact plans.
        kind: ``"plane"`` (infinite, `size` ignored except for drawing) or ``"box"``.
        pos: centre, world frame (m).
        size: box half-sizes (m); for a plane, the drawn half-extent in x and y.
        euler: XYZ Euler angles (deg) of the geom frame; a box rotated about x makes an inclined wall.
        rgba: colour, also used for this patch in contact charts.
        friction: sliding friction coefficient.
        face_angle: a box patch counts a foot contact whose normal is at most this far (deg) from
            its upper face's normal; 45 splits an edge between the top and the side it joins, 180
            counts every face. Ignored for planes.
    """

    name: str
    kind: Literal["plane", "box"] = "box"
    pos: tuple[float, float, float] = (0.0, 0.0, 0.0)
    size: tuple[float, float, float] = (1.0, 1.0, 0.05)
    euler: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rgba: tuple[float, float, float, float] = (0.5, 0.5, 0.5, 1.0)
    friction: float = 1.0
    face_angle: float = 45.0

    def __post_init__(self) -> None:
        if not 0.0 <= self.face_angle <= 180.0:
            raise ValueError(f"patch {self.name!r}: face_angle must be in [0, 180] degrees, got {self.face_angle}")

    @property
    def checks_face(self) -> bool:
        """Whether contacts are filtered by their normal (box patches not counting every face)."""
        return self.kind == "box" and self.face_angle < 180.0

    def top_height(self) -> float:
        """Height of the patch's upper surface at its centre (m); meaningful for level patches."""
        return self.pos[2] + (self.size[2] if self.kind == "box" else 0.0)


@dataclass(frozen=True)
class Scene:
    """What to build: patches, where the robot starts, and which patches get whole-robot sensors.

    Attributes:
        name: scene name.
        patches: contact patches, in the order used by patch indices.
        start_xy: initial base position in the plane (m); the robot stands on `start_patch`.
        start_patch: name of the patch the robot starts on.
        robot_contact_patches: patches for which the number of touching robot bodies is recorded.
    """

    name: str
    patches: tuple[Patch, ...]
    start_xy: tuple[float, float] = (0.0, 0.0)
    start_patch: str = "floor"
    robot_contact_patches: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        names = [p.name for p in self.patches]
        if len(set(names)) != len(names):
            raise ValueError(f"patch names must be unique, got {names}")
        for name in (self.start_patch, *self.robot_contact_patches):
            if name not in names:
                raise ValueError(f"scene {self.name!r} has no patch {name!r}; patches are {names}")

    @property
    def patch_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.patches)

    def patch(self, name: str) -> Patch:
        return self.patches[self.patch_names.index(name)]


def flat_scene() -> Scene:
    """One infinite ground plane, the patch ``floor``."""
    return Scene("flat", (Patch("floor", kind="plane", size=(10.0, 10.0, 0.05), rgba=(0.55, 0.6, 0.65, 1)),))
