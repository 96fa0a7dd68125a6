"""Physical facts of the Unitree Go2 (the public MuJoCo Menagerie description, BSD-3-Clause): link
offsets, masses, inertias, joint ranges, foot spheres, torque limit and home pose, with the paper's
servo gains."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

FEET = ("FL", "FR", "RL", "RR")
"""End-effector labels (the foot spheres' geom names), front-left, front-right, rear-left, rear-right."""

LEG_JOINTS = ("hip", "thigh", "calf")
KP = 30.0
KD = 1.0
TORQUE_LIMIT = 24.0
FOOT_RADIUS = 0.022
HOME_JOINTS = np.array([0.0, 0.9, -1.8] * 4)
"""Home joint angles (hip, thigh, calf per leg, legs in `FEET` order), rad."""
HOME_HEIGHT = 0.27
HIP_X = 0.1934
"""Distance (m) along the trunk from its centre to the front and rear hips."""
HIP_Y = 0.0465
THIGH_Y = 0.0955
CALF_Z = -0.213
FOOT_OFFSET = (-0.002, 0, -0.213)
"""The foot sphere's centre in the calf frame."""

JOINT_RANGE = {
    "hip": (-1.0472, 1.0472),
    "front_thigh": (-1.5708, 3.4907),
    "rear_thigh": (-0.5236, 4.5379),
    "calf": (-2.7227, -0.83776),
}
CTRL_MARGIN = 0.1
"""Servo targets stay this far (rad) inside the joint range, as in the reference description."""


def joint_range(leg: str, joint: str) -> tuple[float, float]:
    """Joint range (rad) of `joint` ('hip', 'thigh', 'calf') on `leg` ('FL', ...)."""
    if joint == "thigh":
        return JOINT_RANGE["front_thigh" if leg[0] == "F" else "rear_thigh"]
    return JOINT_RANGE[joint]


@dataclass(frozen=True)
class Inertial:
    pos: tuple[float, float, float]
    quat: tuple[float, float, float, float]
    mass: float
    diaginertia: tuple[float, float, float]


BASE_INERTIAL = Inertial(
    (0.021112, 0, -0.005366), (-0.000543471, 0.713435, -0.00173769, 0.700719), 6.921,
    (0.107027, 0.0980771, 0.0244531),
)
HIP_INERTIAL = {
    "FL": Inertial((-0.0054, 0.00194, -0.000105), (0.497014, 0.499245, 0.505462, 0.498237), 0.678,
                   (0.00088403, 0.000596003, 0.000479967)),
    "FR": Inertial((-0.0054, -0.00194, -0.000105), (0.498237, 0.505462, 0.499245, 0.497014), 0.678,
                   (0.00088403, 0.000596003, 0.000479967)),
    "RL": Inertial((0.0054, 0.00194, -0.000105), (0.505462, 0.498237, 0.497014, 0.499245), 0.678,
                   (0.00088403, 0.000596003, 0.000479967)),
    "RR": Inertial((0.0054, -0.00194, -0.000105), (0.499245, 0.497014, 0.498237, 0.505462), 0.678,
                   (0.00088403, 0.000596003, 0.000479967)),
}
THIGH_INERTIAL = {
    "left": Inertial((-0.00374, -0.0223, -0.0327), (0.829533, 0.0847635, -0.0200632, 0.551623), 1.152,
                     (0.00594973, 0.00584149, 0.000878787)),
    "right": Inertial((-0.00374, 0.0223, -0.0327), (0.551623, -0.0200632, 0.0847635, 0.829533), 1.152,
                      (0.00594973, 0.00584149, 0.000878787)),
}
CALF_INERTIAL = {
    "left": Inertial((0.00629595, -0.000622121, -0.141417), (0.710672, 0.00154099, -0.00450087, 0.703508),
                     0.241352, (0.0014901, 0.00146356, 5.31397e-05)),
    "right": Inertial((0.00629595, 0.000622121, -0.141417), (0.703508, -0.00450087, 0.00154099, 0.710672),
                      0.241352, (0.0014901, 0.00146356, 5.31397e-05)),
}
