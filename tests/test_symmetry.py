"""Mirror symmetry (`mirror: true`, zoco.symmetry): the twins read from the geometry, the projection,
the checks' messages, and that mirrored controls move the robot mirrored."""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import zoco
from zoco.batch.identity import job_id
from zoco.errors import ConfigError
from zoco.problem import build_problem
from zoco.rollout.registry import create_backend
from zoco.symmetry import Mirror, mirror_of
from zoco.tasks.registry import get_task

EXAMPLES = Path(__file__).parents[1] / "examples" / "robots"


def _problem(task: str, **changes):
    return build_problem(get_task(task).default_config().updated({"mirror": True, **changes}))


def test_the_go2s_twins_are_its_other_sides_legs_with_the_abduction_opposite():
    mirror = _problem("pronk").mirror  # actuators FL, FR, RL, RR x (hip, thigh, calf)
    assert mirror.twin.tolist() == [3, 4, 5, 0, 1, 2, 9, 10, 11, 6, 7, 8]
    assert mirror.sign.tolist() == [-1, 1, 1] * 4


def test_the_humanoids_midline_roll_and_yaw_are_held_and_its_pitch_is_free():
    mirror = _problem("hop", robot=str(EXAMPLES / "humanoid.yaml")).mirror
    assert mirror.twin[:3].tolist() == [0, 1, 2] and mirror.sign[:3].tolist() == [1, -1, -1]  # abdomen y, z, x
    assert mirror.twin[3:9].tolist() == [9, 10, 11, 12, 13, 14] and (mirror.sign[3:] == 1).all()  # right leg: left's


def test_project_copies_each_later_twin_with_its_sign_and_zeroes_an_opposite_midline_actuator():
    mirror = Mirror(twin=np.array([1, 0, 2, 3]), sign=np.array([-1.0, -1.0, 1.0, -1.0]))
    knots = np.array([[[0.25, 0.9, -0.5, 0.7]], [[-1.0, 0.0, 1.0, -0.3]]])
    assert mirror.project(knots).tolist() == [[[0.25, -0.25, -0.5, 0.0]], [[-1.0, 1.0, 1.0, 0.0]]]


def test_mirrored_controls_move_the_go2_mirrored_and_others_do_not():
    problem = _problem("pronk", horizon=100)
    backend = create_backend("cpu", problem.compiled, problem.stance, 100, threads=1)
    rng = np.random.default_rng(0)
    knots = np.clip(problem.start_knots() + 0.3 * rng.standard_normal((2, *problem.start_knots().shape)), -1, 1)
    problem.mirror.project(knots[:1])
    ctrl = backend.control_buffer(2)
    problem.controls.to_ctrl(knots, out=ctrl)
    qpos = backend.rollout(ctrl).qpos
    left_right = qpos[..., 7:10] * [-1, 1, 1] - qpos[..., 10:13]  # FL's joints against FR's
    assert np.ptp(qpos[0, :, 0]) > 0.01  # it moves ...
    assert np.abs(qpos[0, :, 1]).max() < 1e-4 and np.abs(left_right[0]).max() < 1e-3  # ... mirrored
    assert np.abs(qpos[1, :, 1]).max() > 1e-3 and np.abs(left_right[1]).max() > 0.1


def test_a_mirrored_solve_searches_mirrored_knots_only():
    result = zoco.solve("pronk", samples=16, iterations=2, threads=1, mirror=True, progress=False)
    knots = result.best.knots
    assert (knots[:, 3:6] == knots[:, 0:3] * [-1, 1, 1]).all() and (knots[:, 9:] == knots[:, 6:9] * [-1, 1, 1]).all()
    assert result.config.mirror and result.config.model_dump()["mirror"] is True


def test_a_plan_that_does_not_mirror_is_refused_with_the_foot_and_step():
    with pytest.raises(ConfigError) as err:
        _problem("trot")
    assert str(err.value) == ("mirror: the contact plan is not left-right symmetric: 'FL' is in contact at step 25 "
                              "and its mirror twin 'FR' is not (mirror suits plans whose feet move in mirrored pairs: "
                              "pronk, bound, hop)")


def test_a_robot_that_does_not_mirror_is_refused_with_the_actuator():
    problem = _problem("pronk")
    model, layout, plan = problem.model, problem.compiled.robot, problem.plan
    ranges = layout.ctrl_range.copy()
    ranges[4, 1] -= 0.1
    with pytest.raises(ConfigError, match=r"^mirror: actuator 'FL_thigh' has the range \[-1.4708, 3.3907\], which "
                       r"does not mirror its twin 'FR_thigh''s \[-1.4708, 3.2907\]"):
        mirror_of(model, replace(layout, ctrl_range=ranges), plan)
    model.jnt_pos[model.actuator_trnid[0, 0]] += [0.0, 0.01, 0.0]  # FL's hip 1 cm off the mirror of FR's
    with pytest.raises(ConfigError, match=r"^mirror: actuator 'FL_hip' has no mirror twin: no actuated joint at its "
                       r"anchor mirrored in the base's x-z plane"):
        mirror_of(model, layout, plan)


def test_a_saved_config_without_mirror_reruns_unmirrored_on_the_mirrored_pronk_default():
    default = get_task("pronk").default_config()
    saved = default.model_dump(mode="json")
    assert default.mirror and default.updated(saved).mirror
    del saved["mirror"]  # a result's config.yaml from before the field
    assert not default.updated(saved).mirror
    assert default.updated({"knots": 30}).mirror  # a config naming some fields changes today's defaults


def test_mirror_changes_a_batch_jobs_id_only_when_set():
    config = get_task("bound").default_config()
    assert job_id(config.updated({"mirror": False}), None) == job_id(config, None)
    assert job_id(config.updated({"mirror": True}), None) != job_id(config, None)


def test_the_mirror_example_config_is_the_tasks_default_mirrored(solve_example):
    mirrored = solve_example("mirror.yaml", "bound")
    default = get_task("bound").default_config()
    assert mirrored.config.mirror and not default.mirror
    run = {"mirror": True, "plan_file": True, "threads": True, "optimizer": {"samples", "iterations"}}  # N 4, K 1
    assert mirrored.config.model_dump(exclude=run) == default.model_dump(exclude=run)
    knots = mirrored.traj["knots_normalized"]
    assert (knots[:, 3:6] == knots[:, 0:3] * [-1, 1, 1]).all()
