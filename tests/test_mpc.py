"""Closed loop (`zoco.mpc`): without perturbation every plan's prediction is what the plant does,
one plan over the whole run is `zoco solve`'s trajectory, real time delays the plans by their
planning time, tracking replays a result exactly open loop, and the command writes a result that
its own mpc.yaml reproduces."""

import json
import math

import numpy as np
import pytest
from typer.testing import CliRunner

import zoco
from zoco import mpc, solver
from zoco.cli import app
from zoco.errors import ConfigError
from zoco.mpc_config import mpc_settings
from zoco.outputs.results import load_result
from zoco.pictures.charts import write_convergence

runner = CliRunner()
SMALL = {"optimizer": {"samples": 12, "iterations": 2}, "threads": 1}


def settings(**loop):
    return mpc_settings("trot", {"horizon": 30, "knots": 4, "replan": 10, "duration": 0.6, **loop}, SMALL)


def run(s, spy=None):
    problem = mpc.executed_problem(s)
    return problem, mpc.run(s, problem, mpc.course_for_task(problem, s.horizon), spy)


def test_without_perturbation_each_plan_predicts_the_plants_motion_bit_for_bit(monkeypatch):
    plans = []
    plan = mpc._Planner.plan

    def spy(self, step, plant, rng):
        window = plan(self, step, plant, rng)
        plans.append((step, window.solved.best.qpos))
        return window

    monkeypatch.setattr(mpc._Planner, "plan", spy)
    s = settings()
    problem, result = run(s)
    qpos = result.trajectory()["qpos"]
    assert [step for step, _ in plans] == [0, 10, 20, 30, 40, 50]
    for step, predicted in plans:
        np.testing.assert_array_equal(predicted[:s.replan], qpos[step + 1:step + 1 + s.replan])
    assert result.best.qpos.shape == (60, problem.model.nq)
    assert result.extra["mpc"]["plans"] == 6 and not result.extra["mpc"]["diverged"]


def test_one_plan_over_the_whole_run_is_the_solves_trajectory():
    s = settings(horizon=40, knots=5, replan=40, duration=0.4)
    _, result = run(s)
    config = zoco.get_task("trot").default_config().updated(  # the planner's preset
        {**SMALL, "preset": "paper", "horizon": 40, "knots": 5, "refine": {"free_knots": 0}})
    solved = solver.run(zoco.build_problem(config))
    np.testing.assert_allclose(result.best.qpos, solved.best.qpos, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(result.best.ctrl, solved.best.ctrl)
    assert result.best.contact_errors == solved.best.contact_errors
    assert result.best.cost == pytest.approx(solved.best.cost, rel=1e-12)


def test_in_real_time_a_plan_takes_over_as_many_steps_late_as_its_planning_took():
    _, result = run(settings(real_time=True, replan=1, duration=0.3, horizon=20))
    steps = [int(row["step"]) for row in result.history]
    dt_ms = 10.0
    for row, step, after in zip(result.history, steps, steps[1:]):
        assert after - step == max(1, math.ceil(row["replan_ms"] / dt_ms - 1e-9))
    assert result.extra["real_time_factor"] > 0 and result.extra["mpc"]["real_time"]


def test_observation_noise_and_pushes_change_the_closed_loop_motion():
    _, nominal = run(settings())
    _, pushed = run(settings(perturb={"pushes": [{"time": 0.3, "impulse": [0, 3, 0]}]}))
    np.testing.assert_array_equal(pushed.best.qpos[:29], nominal.best.qpos[:29])  # the push acts over step 30
    assert np.abs(pushed.best.qvel[30, 1] - nominal.best.qvel[30, 1]) > 0.1
    _, noisy = run(settings(perturb={"qvel_noise": 0.01}))
    assert not np.array_equal(noisy.best.ctrl, nominal.best.ctrl)


def test_settings_are_checked_with_their_messages():
    with pytest.raises(ConfigError, match=r"knots \(8\) must be at most horizon \(6\)"):
        settings(horizon=6, knots=8)
    with pytest.raises(ConfigError, match=r"replan \(40\) must be at most horizon \(30\)"):
        settings(replan=40)
    with pytest.raises(ConfigError, match="plans on the cpu backend"):
        mpc.executed_problem(mpc_settings("trot", {}, {"backend": "mjx"}))
    with pytest.raises(ConfigError, match="task 'gap' runs its own plan of"):
        mpc.executed_problem(mpc_settings("gap", {"duration": 1.0}, SMALL))
    with pytest.raises(ConfigError, match="the mpc file is for task 'pronk', not 'trot'"):
        mpc_settings("trot", {"solve": {"task": "pronk"}}, {})


def test_a_task_with_its_own_plan_holds_the_plans_last_row_past_its_end():
    s = mpc_settings("gap", {"horizon": 20, "knots": 3}, SMALL)
    problem = mpc.executed_problem(s)
    course = mpc.course_for_task(problem, s.horizon)
    t = problem.config.horizon
    assert course.plan.patch.shape[0] == t + 20
    assert (course.plan.patch[t:] == problem.plan.patch[-1]).all()
    np.testing.assert_array_equal(course.reference.path[t:], np.tile(problem.reference.path[-1], (20, 1)))


def test_the_command_writes_a_result_its_mpc_yaml_reproduces(tmp_path):
    base = ["mpc", "trot", "-n", "8", "-k", "1", "--horizon", "20", "--knots", "3", "--replan", "10",
            "--duration", "0.4", "--threads", "1", "-q"]
    done = runner.invoke(app, [*base, "-o", str(tmp_path / "a")])
    assert done.exit_code == 0, done.output
    metrics = json.loads((tmp_path / "a" / "metrics.json").read_text())
    for key in ("realized_contact_error", "fell", "distance_m", "real_time_factor"):
        assert key in metrics
    assert set(metrics["replan_ms"]) == {"median", "p95", "max"} and metrics["mpc"]["plans"] == 4
    loaded = load_result(tmp_path / "a")  # a normal result: render, report and view read it so
    assert loaded.traj["qpos"].shape[0] == 41 and loaded.config.horizon == 40
    write_convergence(loaded.history, tmp_path / "convergence.png")  # one row per plan
    assert [row["step"] for row in loaded.history] == [0, 10, 20, 30]
    again = runner.invoke(app, ["mpc", "-c", str(tmp_path / "a" / "mpc.yaml"), "-q", "-o", str(tmp_path / "b")])
    assert again.exit_code == 0, again.output
    np.testing.assert_array_equal(load_result(tmp_path / "b").traj["qpos"], loaded.traj["qpos"])


def test_tracking_on_the_unperturbed_plant_replays_the_result_exactly_open_loop(tmp_path):
    zoco.solve("trot", config=zoco.get_task("trot").default_config().updated(
        {**SMALL, "horizon": 40, "knots": 5}), out=tmp_path / "r", progress=False)
    done = runner.invoke(app, ["mpc", "--track", str(tmp_path / "r"), "-n", "8", "-k", "1", "--horizon", "20",
                               "--knots", "3", "--threads", "1", "-q", "-o", str(tmp_path / "t")])
    assert done.exit_code == 0, done.output
    table = json.loads((tmp_path / "t" / "metrics.json").read_text())["track"]
    own = json.loads((tmp_path / "r" / "metrics.json").read_text())
    assert table["open_loop"]["final_position_error_m"] == 0.0
    assert table["open_loop"]["contact_error"] == own["mean_contact_error"]
    assert set(table["closed_loop"]) == {"contact_error", "fell", "final_position_error_m"}
    assert "open loop" in done.output
    executed = load_result(tmp_path / "t")
    assert executed.config.horizon == 40 and executed.config.knots == 5 and executed.traj["qpos"].shape[0] == 41


def test_the_help_names_the_defaults_it_runs_with():
    from zoco.mpc_config import PLANNER, MpcConfig

    shown = " ".join(runner.invoke(app, ["mpc", "--help"], terminal_width=200).output.split())
    assert f"N per plan (default {PLANNER['optimizer']['samples']})" in shown
    assert f"steps between plans (default {MpcConfig.model_fields['replan'].default})" in shown
    assert "(default all cores)" in " ".join(runner.invoke(app, ["solve", "--help"], terminal_width=200).output.split())


@pytest.mark.parametrize("optimizer", ["cem", "mcem", "mppi", "cmaes"])
def test_every_optimizer_plans_closed_loop(optimizer):
    if optimizer == "cmaes":
        pytest.importorskip("cma")
    s = mpc_settings("trot", {"horizon": 20, "knots": 3, "replan": 10, "duration": 0.2},
                     {**SMALL, "optimizer": {"name": optimizer, "samples": 8, "iterations": 1}})
    _, result = run(s)
    assert result.extra["mpc"]["plans"] == 2 and result.best.qpos.shape[0] == 20
    assert result.phases[0]["iterations"] == 2


def test_a_tasks_planner_runs_the_paper_preset_and_a_tracked_results_its_own_physics():
    planner = mpc_settings("trot", {}, {}).solve
    assert (planner.preset, planner.model.integrator, planner.optimizer.noise_exponent) == (
        "paper", "implicitfast", 0.0)
    tuned = zoco.get_task("trot").default_config()
    tracked = mpc_settings(None, {}, {}, base=tuned).solve
    assert (tracked.model.integrator, tracked.optimizer.noise_exponent, tracked.optimizer.samples) == (
        "euler", -1.0, 256)
