"""Robots from MJCF files: robot files, the Go2 through its own MJCF, Barkour v0 and the humanoid that
mujoco-mjx ships, biped gaits, and bad robot files with the field and element named."""

import importlib.util
import json
from pathlib import Path

import mujoco
import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

import zoco
from zoco.cli import app
from zoco.robots.go2 import Go2
from zoco.robots.go2_constants import FEET, HOME_JOINTS
from zoco.scenes import build, flat_scene
from zoco.settings import ModelConfig

runner = CliRunner()
EXAMPLES = Path(__file__).parents[1] / "examples" / "robots"
SMALL = {"optimizer": {"samples": 32, "iterations": 4, "include_mean": False}, "seed": 5, "threads": 1}
needs_mjx_models = pytest.mark.skipif(importlib.util.find_spec("mujoco.mjx") is None,
                                      reason="the robot files use mujoco-mjx's models (the [mjx] extra)")


def _robot_file(folder: Path, **fields) -> Path:
    path = folder / f"{fields.get('name', 'robot')}.yaml"
    path.write_text(yaml.safe_dump(fields))
    return path


@pytest.fixture(scope="module")
def go2_mjcf(tmp_path_factory):
    """The built-in Go2 written as MJCF by MjSpec.to_xml, and a robot file for it."""
    folder = tmp_path_factory.mktemp("go2")
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    Go2().add_to(spec, ModelConfig())
    (folder / "go2.xml").write_text(spec.to_xml())
    return _robot_file(folder, name="go2_mjcf", mjcf="go2.xml", end_effectors={f: f for f in FEET},
                       home=HOME_JOINTS.tolist(), collision="feet_base")


def test_the_go2_from_its_own_mjcf_gives_the_built_in_go2s_trot(go2_mjcf):
    config = zoco.get_task("trot").default_config().updated(SMALL)
    built_in = zoco.solve(config=config, progress=False)
    from_file = zoco.solve(config=config.updated({"robot": str(go2_mjcf)}), progress=False)
    a, b = built_in.problem.model, from_file.problem.model
    assert (a.ngeom, a.npair, a.nbody, a.nu, a.nsensor) == (b.ngeom, b.npair, b.nbody, b.nu, b.nsensor)
    np.testing.assert_array_equal(built_in.problem.stance.state, from_file.problem.stance.state)
    # The MJCF text rounds the servo ranges (lo + 0.1 rad) in their last bit: the same trot to round-off.
    np.testing.assert_allclose(b.actuator_ctrlrange, a.actuator_ctrlrange, rtol=0, atol=1e-15)
    assert from_file.best.contact_errors == built_in.best.contact_errors
    assert from_file.best.cost == pytest.approx(built_in.best.cost, rel=1e-12)
    np.testing.assert_allclose(from_file.trajectory()["qpos"], built_in.trajectory()["qpos"], atol=1e-9)


def test_a_robot_file_run_reruns_from_its_saved_config(go2_mjcf, tmp_path):
    result = runner.invoke(app, ["solve", "pronk", "--robot", str(go2_mjcf), "-n", "8", "-k", "2", "--quiet",
                                 "--threads", "1", "-o", str(tmp_path / "run")])
    assert result.exit_code == 0, result.output
    saved = yaml.safe_load((tmp_path / "run" / "config.yaml").read_text())
    assert saved["robot"] == str(go2_mjcf) and saved["model"]["collision"] is None
    again = runner.invoke(app, ["solve", "pronk", "-c", str(tmp_path / "run" / "config.yaml"), "--quiet",
                                "-o", str(tmp_path / "again")])
    assert again.exit_code == 0, again.output
    np.testing.assert_array_equal(np.load(tmp_path / "run" / "trajectory.npz")["qpos"],
                                  np.load(tmp_path / "again" / "trajectory.npz")["qpos"])


@needs_mjx_models
def test_barkour_stands_on_its_feet_and_trots():
    config = zoco.get_task("trot").default_config().updated({**SMALL, "robot": str(EXAMPLES / "barkour.yaml")})
    result = zoco.solve(config=config, progress=False)
    problem = result.problem
    model, layout = problem.model, problem.compiled.robot
    assert layout.end_effectors == ("FL", "FR", "RL", "RR") and layout.ee_is_body.all()
    assert model.nu == 12 and (model.actuator_gainprm[:, 0] == 35).all()  # its own servos, kept
    assert model.ngeom == 5 and model.nsensor == 4  # drawing meshes and its own sensors left out: floor + 4 feet
    joints = model.actuator_trnid[:, 0]  # servo targets within the joint ranges (its own went to +-2 rad)
    assert (layout.ctrl_range[:, 0] >= model.jnt_range[joints, 0]).all()
    assert (layout.ctrl_range[:, 1] <= model.jnt_range[joints, 1]).all()
    data = problem.stance.data(model)
    mujoco.mj_forward(model, data)
    assert data.ncon == 4 and problem.stance.residual_speed < 0.01  # at rest on its four feet
    assert 0.15 < problem.stance.height < 0.25
    assert result.trajectory()["touching"].shape == (200, 4, 1)


@needs_mjx_models
def test_the_humanoid_stands_as_pd_servos_and_walks_and_hops():
    robot = zoco.get_robot(str(EXAMPLES / "humanoid.yaml"))
    assert robot.end_effectors == ("L", "R") and robot.collision_sets[0] == "feet_base"
    for task in ("walk", "hop"):
        config = zoco.get_task(task).default_config().updated({**SMALL, "robot": str(EXAMPLES / "humanoid.yaml")})
        result = zoco.solve(config=config, progress=False)
        problem = result.problem
        model = problem.model
        assert model.nq == 28 and model.nu == 21
        assert (model.actuator_gainprm[:, 0] == 1000).all() and (model.actuator_gear[:, 0] == 1).all()
        assert sorted(model.actuator_forcerange[:, 1]) == sorted([40, 40, 40] + [40, 40, 120, 80, 20, 20] * 2
                                                                 + [20, 20, 40] * 2)  # the motors' torque limits
        assert problem.stance.height > 1.2 and problem.stance.residual_speed < 0.01  # standing, at rest
        assert result.trajectory()["planned_patch"].shape == (200, 2)
        assert problem.plan.end_effectors == ("L", "R")


def test_a_biped_gait_on_the_go2_is_refused_with_the_gaits_that_fit():
    result = runner.invoke(app, ["solve", "walk", "--quiet"])
    assert result.exit_code == 2
    assert ("task 'walk': its gait has 2 phase offsets, one per foot, but robot 'go2' has 4 end-effectors "
            "['FL', 'FR', 'RL', 'RR']; gait tasks for it: trot, pronk, bound") in result.output


def test_robots_lists_the_built_in_and_says_how_to_add_one():
    result = runner.invoke(app, ["robots"])
    assert result.exit_code == 0
    assert "go2      Unitree Go2 quadruped built in code" in result.output
    assert "add one: a robot file (YAML) for an MJCF model: --robot FILE (docs/robots.md; examples/robots/)" \
        in result.output


def _error(path: Path) -> str:
    with pytest.raises(zoco.ConfigError) as err:
        zoco.get_robot(str(path))
    return str(err.value)


def test_bad_robot_files_name_the_field_and_the_element(go2_mjcf, tmp_path):
    folder = go2_mjcf.parent
    good = yaml.safe_load(go2_mjcf.read_text())

    def variant(name, **changes):
        return _robot_file(folder, **{**good, "name": name, **changes})

    path = variant("paw", end_effectors={"FL": "paw"})
    assert _error(path) == f"robot file {path}: end_effectors.FL: 'paw' is neither a geom nor a body of the model"
    path = variant("nobody", end_effectors={"FL": {"body": "FL"}})
    assert _error(path) == f"robot file {path}: end_effectors.FL: the model has no body named 'FL'"
    path = variant("nokey", home="stand")
    assert _error(path) == f"robot file {path}: home: the model has no keyframe 'stand'; keyframes: []"
    path = variant("short", home=[0.0, 0.9])
    assert _error(path) == f"robot file {path}: home: 2 joint angles, the model has 12 joint coordinates after the base"
    path = variant("typo", end_effector={"FL": "FL"})
    assert "end_effector: Extra inputs are not permitted" in _error(path)
    (folder / "broken.xml").write_text("<mujoco><worldbody><body><geom size='x'/></body></worldbody></mujoco>")
    path = variant("broken", mjcf="broken.xml")
    assert _error(path).startswith(f"robot file {path}: mjcf: {folder / 'broken.xml'} cannot be read: ")
    (folder / "fixed.xml").write_text("<mujoco><worldbody><body name='b'><geom name='g' size='0.1'/></body>"
                                      "</worldbody></mujoco>")
    path = variant("fixed", mjcf="fixed.xml", end_effectors={"foot": "g"}, home=[])
    assert _error(path) == (f"robot file {path}: mjcf: the model needs exactly one free joint, on a body of the world "
                            "(the base); it has 0")
    path = variant("pkg", mjcf="package:no_such_package/robot.xml")
    assert "mjcf: package 'no_such_package' is not installed" in _error(path)
    missing = folder / "absent.yaml"
    assert _error(missing) == f"cannot read robot file {missing}: No such file or directory"


def test_a_motor_needs_servo_gains(tmp_path):
    (tmp_path / "motor.xml").write_text(
        "<mujoco><compiler angle='radian'/><worldbody><body name='base' pos='0 0 0.3'><freejoint/>"
        "<geom name='trunk' size='0.1' mass='1'/><body name='leg'><joint name='hip' axis='0 1 0' range='-1 1'/>"
        "<geom name='foot' size='0.02' pos='0 0 -0.2'/></body></body></worldbody>"
        "<actuator><motor joint='hip' gear='5' ctrlrange='-1 1'/></actuator></mujoco>")
    path = _robot_file(tmp_path, name="motor", mjcf="motor.xml", end_effectors={"foot": "foot"})
    assert "servo: actuator number 0 is a motor; give servo: {kp, kd} to drive it as a PD servo" in _error(path)
    path = _robot_file(tmp_path, name="motor", mjcf="motor.xml", end_effectors={"foot": "foot"},
                       servo={"kp": 10, "kd": 1})
    model = build(flat_scene(), zoco.get_robot(str(path))).model
    np.testing.assert_array_equal(model.actuator_ctrlrange, [[-1, 1]])  # the joint's range
    np.testing.assert_array_equal(model.actuator_forcerange, [[-5, 5]])  # gear x control limit
    assert model.actuator_gainprm[0, 0] == 10 and model.actuator_biasprm[0, 2] == -1
    assert json.dumps(list(zoco.get_robot(str(path)).collision_sets)) == '["feet_base", "all"]'


def test_a_batch_spec_names_robot_files_relative_to_its_folder(go2_mjcf, tmp_path):
    from zoco.batch import load_spec

    (tmp_path / "robots").mkdir()
    robot = yaml.safe_load(go2_mjcf.read_text())
    _robot_file(tmp_path / "robots", **{**robot, "mjcf": str(go2_mjcf.parent / robot["mjcf"])})
    spec = tmp_path / "spec.yaml"
    spec.write_text(yaml.safe_dump({"task": "trot", "base": {"horizon": 20, "knots": 4},
                                    "grid": {"robot": ["go2", "robots/go2_mjcf.yaml"]}}))
    jobs = load_spec(spec).jobs
    assert [job.config.robot for job in jobs] == ["go2", str(tmp_path / "robots" / "go2_mjcf.yaml")]
    assert jobs[0].job_id != jobs[1].job_id
