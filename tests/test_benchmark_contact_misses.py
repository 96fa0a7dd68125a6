"""benchmarks/contact_misses.py: a stance lifted by 5 mm for one step is four single misses, each foot
as far past its 1 mm margin as forward kinematics puts it, carrying the robot's weight the step before."""

import importlib.util
from pathlib import Path

import mujoco
import numpy as np
import pytest

import zoco
from zoco.outputs.results import LoadedResult

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "contact_misses.py"


@pytest.fixture(scope="module")
def script():
    spec = importlib.util.spec_from_file_location("contact_misses", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def lifted_stance(lift: float) -> LoadedResult:
    """The settled pronk stance held for the whole horizon, with every foot planned on the floor and the
    state after step 0 raised by `lift` (m) and touching nothing."""
    config = zoco.get_task("pronk").default_config()
    problem = zoco.build_problem(config)
    T, standing = config.horizon, problem.stance.data(problem.model)
    qpos, qvel = np.tile(standing.qpos, (T + 1, 1)), np.tile(standing.qvel, (T + 1, 1))
    qpos[1, 2] += lift
    planned = np.zeros((T, len(problem.compiled.robot.end_effectors)), int)
    realized = planned.copy()
    realized[0] = -1
    ctrl = np.tile(problem.stance.ctrl, (T, 1))
    traj = {"qpos": qpos, "qvel": qvel, "ctrl": ctrl, "planned_patch": planned, "realized_patch": realized}
    return LoadedResult(Path("lifted"), config, problem, traj, {}, [])


def test_a_stance_lifted_for_one_step_is_four_single_misses_past_the_margin_by_the_lift(script):
    result = lifted_stance(0.005)
    records = script.misses(result)
    assert [(r["step"], r["end_effector"], r["single"]) for r in records] == [
        (0, foot, True) for foot in ("FL", "FR", "RL", "RR")]
    model, data = result.model, mujoco.MjData(result.model)
    data.qpos[:] = result.traj["qpos"][1]
    mujoco.mj_kinematics(model, data)
    for record in records:
        foot = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, record["end_effector"])
        height = data.geom_xpos[foot, 2] - model.geom_size[foot, 0]  # the floor is the plane z = 0
        assert record["clearance_mm"] == pytest.approx(1000 * (height - 0.001), abs=1e-6)
        assert 4.0 < record["clearance_mm"] < 5.0  # the standing foot is within its 1 mm margin
    weight = mujoco.mj_getTotalmass(model) * -model.opt.gravity[2]
    assert sum(r["force_before_n"] for r in records) == pytest.approx(weight, rel=0.02)
    assert script.active_distance(model, foot, int(result.problem.compiled.patch_geoms[0])) == 0.001


def test_the_summary_counts_only_loaded_single_misses_within_half_a_millimetre_as_near(script):
    near, far = script.misses(lifted_stance(0.0008)), script.misses(lifted_stance(0.005))
    assert "4 missed, 4 for a single step; 4 single, loaded" in script.summary(Path("a"), near)
    assert "4 missed, 4 for a single step; 0 single, loaded" in script.summary(Path("b"), far)


def test_a_path_that_is_not_a_result_is_a_usage_error_not_a_traceback(script, tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_info:
        script.main([str(tmp_path)])
    assert exit_info.value.code == 2
    assert f"error: {tmp_path} is not a result directory" in capsys.readouterr().err
