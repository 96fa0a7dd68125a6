"""The gap scene: its patches, wall contacts and reach (the task's plan and solves: test_gap.py)."""

import math

import mujoco
import numpy as np
import pytest
from scipy.optimize import least_squares

from zoco import stance
from zoco.config import ConfigError
from zoco.robots import get_robot
from zoco.robots.go2_constants import FEET, FOOT_RADIUS, HOME_JOINTS
from zoco.scenes import build
from zoco.scenes.gap import DEFAULTS, PATCHES, gap_scene

P = DEFAULTS
GO2 = get_robot("go2")
WALL_OF = {"FL": "wall_left", "RL": "wall_left", "FR": "wall_right", "RR": "wall_right"}


@pytest.fixture(scope="module")
def compiled(gap_compiled):
    return gap_compiled


def _data(compiled, qpos):
    data = mujoco.MjData(compiled.model)
    data.qpos[:] = qpos
    mujoco.mj_forward(compiled.model, data)
    return data


def _face(compiled, data, wall, height=0.0):
    """Point on the middle of `wall`'s upper face, `height` above the start platform, and the face normal."""
    gid = compiled.patch_geoms[compiled.patch_names.index(wall)]
    normal = data.geom_xmat[gid].reshape(3, 3)[:, 2]
    side = 1.0 if wall == "wall_left" else -1.0
    y = P["wall_distance"] + height / math.tan(math.radians(P["wall_angle"]))
    return np.array([P["gap_length"] / 2, side * y, P["start_height"] + height]), normal


def _found(compiled, data):
    """`(n_ee, n_patches)` bool from the scene's found-contact sensors."""
    return compiled.read_contacts(data.sensordata)[0]


def test_patches_are_named_and_placed_as_specified(compiled):
    sc = compiled.scene
    assert sc.patch_names == PATCHES and sc.start_patch == "start" and sc.robot_contact_patches == ("floor",)
    start, goal = sc.patch("start"), sc.patch("goal")
    assert start.pos[0] + start.size[0] == pytest.approx(0.0)  # start edge at x = 0
    assert goal.pos[0] - goal.size[0] == pytest.approx(P["gap_length"])  # gap of l_gap
    assert start.top_height() == pytest.approx(P["start_height"])
    assert goal.top_height() == pytest.approx(P["goal_height"])
    data = _data(compiled, compiled.model.qpos0)
    for wall, side in (("wall_left", 1.0), ("wall_right", -1.0)):
        point, normal = _face(compiled, data, wall, height=0.1)
        a = math.radians(P["wall_angle"])
        np.testing.assert_allclose(normal, [0, -side * math.sin(a), math.cos(a)], atol=1e-9)  # faces the centre, 45 deg
        gid = compiled.patch_geoms[compiled.patch_names.index(wall)]
        centre, half = data.geom_xpos[gid], compiled.model.geom_size[gid]
        assert (point - centre) @ normal == pytest.approx(half[2])  # the point lies on the upper face
        assert centre[0] - half[0] == pytest.approx(0.0) and centre[0] + half[0] == pytest.approx(P["gap_length"])


def test_a_foot_placed_on_each_wall_is_detected_on_that_wall_only(compiled):
    for i, foot in enumerate(FEET):
        qpos = compiled.model.qpos0.copy()
        qpos[7:] = HOME_JOINTS
        data = _data(compiled, qpos)
        point, normal = _face(compiled, data, WALL_OF[foot], height=0.1)
        # Shift the whole robot so this foot sphere sinks 1 mm into the face; the others stay in the air.
        qpos[:3] += point + (FOOT_RADIUS - 1e-3) * normal - data.geom_xpos[compiled.robot.ee_ids[i]]
        data = _data(compiled, qpos)
        expected = np.zeros((4, len(PATCHES)), bool)
        expected[i, compiled.patch_names.index(WALL_OF[foot])] = True
        np.testing.assert_array_equal(_found(compiled, data), expected, err_msg=foot)
        assert data.sensordata[compiled.robot_sensor_adr].sum() == 0  # nothing on the floor


def test_robot_starts_on_start_near_its_edge_and_touches_the_floor_when_dropped(compiled):
    st = stance.settle(compiled)
    data = st.data(compiled.model)
    mujoco.mj_forward(compiled.model, data)
    found = _found(compiled, data)
    assert found[:, 0].all() and not found[:, 1:].any()  # every foot on start and nothing else
    front_x = data.geom_xpos[compiled.robot.ee_ids[:2], 0]
    assert np.all((front_x > -0.1) & (front_x < -FOOT_RADIUS))
    assert st.height == pytest.approx(P["start_height"] + 0.28, abs=0.02)
    data.qpos[:3] = (P["gap_length"] / 2, 0.0, 0.2)  # in the pit, feet through the floor
    mujoco.mj_forward(compiled.model, data)
    assert found.shape == (4, 5) and _found(compiled, data)[:, 4].all()
    assert data.sensordata[compiled.robot_sensor_adr].sum() == 4  # the four calves (feet's bodies)


@pytest.mark.parametrize("angle, on_start", [(0, True), (30, True), (60, False), (90, False)])
def test_a_foot_counts_on_a_box_patch_only_on_its_upper_face(compiled, front_feet_at_start_edge, angle, on_start):
    data = front_feet_at_start_edge(angle)
    start = compiled.patch_names.index("start")
    np.testing.assert_array_equal(data.sensordata[compiled.ee_sensor_adr[:, start]] > 0, [1, 1, 0, 0])  # in contact
    expected = np.zeros((4, len(PATCHES)), bool)
    expected[:2, start] = on_start  # but standing on `start` only within 45 degrees of its top's normal
    np.testing.assert_array_equal(_found(compiled, data), expected)


def test_face_angle_180_counts_every_face_of_a_box(front_feet_at_start_edge):
    every_face = build(gap_scene(face_angle=180), GO2)
    assert np.isneginf(every_face.face_min_cos).all() and every_face.model.nsensordata < 40  # found counts only
    touching = _found(every_face, front_feet_at_start_edge(90, every_face))
    assert touching[:2, 0].all() and not touching[2:].any()
    with pytest.raises(ConfigError, match="face_angle"):
        gap_scene(face_angle=200)


def test_a_foot_on_a_wall_slabs_end_does_not_count_as_on_the_wall(compiled):
    qpos = compiled.model.qpos0.copy()
    qpos[7:] = HOME_JOINTS
    data = _data(compiled, qpos)
    # The end face of `wall_right` at x = 0 faces -x; press FR into it from behind, halfway up the face.
    point, _ = _face(compiled, data, "wall_right", height=0.1)
    point[0] = -(FOOT_RADIUS - 1e-3)
    point[1:] -= 0.01 * compiled.face_normals[compiled.patch_names.index("wall_right")][1:]  # inside the slab
    qpos[:3] += point - data.geom_xpos[compiled.robot.ee_ids[FEET.index("FR")]]
    data = _data(compiled, qpos)
    wall = compiled.patch_names.index("wall_right")
    assert data.sensordata[compiled.ee_sensor_adr[FEET.index("FR"), wall]] > 0
    assert not _found(compiled, data)[:, wall].any()


def _feet_on_walls_pose(compiled, base_z):
    """Joint angles (IK) putting each foot on its wall, base level at (l_gap / 2, 0, base_z)."""
    model = compiled.model
    data = mujoco.MjData(model)
    data.qpos[:7] = (P["gap_length"] / 2, 0, base_z, 1, 0, 0, 0)
    mujoco.mj_kinematics(model, data)
    targets = []
    for foot in FEET:
        point, normal = _face(compiled, _data(compiled, model.qpos0), WALL_OF[foot])
        point[0] = data.xpos[model.body(f"{foot}_thigh").id, 0]
        targets.append(point + FOOT_RADIUS * normal)

    def residual(q):
        data.qpos[7:] = q
        mujoco.mj_kinematics(model, data)
        return (data.geom_xpos[compiled.robot.ee_ids] - targets).ravel()

    fit = least_squares(residual, HOME_JOINTS, bounds=(model.jnt_range[1:, 0], model.jnt_range[1:, 1]))
    return data.qpos.copy(), np.abs(fit.fun).max()


def test_the_walls_are_within_reach_and_carry_the_robot(compiled):
    # Base 0.25 m above the platforms, 3 cm below the settled stance: each foot reaches its wall.
    qpos, error = _feet_on_walls_pose(compiled, P["start_height"] + 0.25)
    assert error < 1e-4
    hips = qpos[7::3]
    assert np.all(np.abs(hips) < 0.2)  # ~5 degrees of abduction, far inside the +-60 degree range
    model = compiled.model
    data = _data(compiled, qpos)
    ctrl = qpos[7:].copy()
    for _ in range(100):  # hold the pose 1 s, integral action on the targets as in the stance settle
        data.ctrl[:] = ctrl
        mujoco.mj_step(model, data)
        ctrl += 0.01 * (qpos[7:] - data.qpos[7:])
    assert data.qpos[2] > P["start_height"] + 0.15
    found = _found(compiled, data)
    for i, foot in enumerate(FEET):
        assert found[i, compiled.patch_names.index(WALL_OF[foot])], foot
    assert data.sensordata[compiled.robot_sensor_adr].sum() == 0
