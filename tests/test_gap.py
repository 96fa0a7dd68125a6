"""The gap task: the shipped plan, configs, metrics and short end-to-end solves (the scene: test_gap_scene.py)."""

import importlib.util
import json
import signal
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from test_gap_scene import WALL_OF
from zoco import solver
from zoco.cli import app
from zoco.config import ConfigError
from zoco.gaits import GAITS
from zoco.plan import ContactPlan
from zoco.problem import build_problem, refinement
from zoco.result import Best, SolveResult
from zoco.robots import get_robot
from zoco.robots.go2_constants import FEET
from zoco.rollout import create_backend
from zoco.scenes import build
from zoco.scenes.gap import DEFAULTS, PATCHES, gap_scene
from zoco.tasks import get_task
from zoco.tasks.gap import crossing_plan, plan_path

runner = CliRunner()
P = DEFAULTS
GO2 = get_robot("go2")
GO2_LAYOUT = build(gap_scene(), GO2).robot


def test_shipped_plan_validates_and_crosses_from_start_to_goal_on_the_walls():
    config = get_task("gap").default_config()
    plan = _plan_of(config)  # validates patches, horizon and dt against the scene
    assert plan.horizon == 200 and plan.dt == 0.01 and plan.patch_names == PATCHES
    names = np.array([*PATCHES, "swing"])[plan.patch]
    assert (names[0] == "start").all() and (names[-1] == "goal").all()
    assert "floor" not in names
    for i, foot in enumerate(FEET):
        used = [n for k, n in enumerate(names[:, i]) if n != "swing" and (k == 0 or names[k - 1, i] != n)]
        assert used[0] == "start" and used[-1] == "goal" and WALL_OF[foot] in used, (foot, used)
        other = "wall_right" if WALL_OF[foot] == "wall_left" else "wall_left"
        assert other not in used
    assert ContactPlan.load(plan_path()).patch_names == ("start", "wall_left", "wall_right", "goal")


def test_shipped_plan_is_the_crossing_plan_design():
    shipped = ContactPlan.load(plan_path())
    designed = crossing_plan(GO2_LAYOUT)
    assert shipped.patch_names == designed.patch_names and np.array_equal(shipped.patch, designed.patch)


def _plan_of(config):
    return get_task("gap").plan_for(config, build(gap_scene(**config.scene_params), GO2))


def test_plan_file_null_gives_the_crossing_plan_of_the_configs_gap_and_horizon():
    config = get_task("gap").default_config().updated({"plan_file": None})
    shipped = ContactPlan.load(plan_path())
    assert np.array_equal(_plan_of(config).patch, shipped.patch)  # the default geometry: the shipped plan
    shorter = config.updated({"scene_params": {"gap_length": 0.5}})
    assert np.array_equal(_plan_of(shorter).patch, crossing_plan(GO2_LAYOUT, {"gap_length": 0.5}).patch)
    assert not np.array_equal(_plan_of(shorter).patch, _plan_of(config).patch)
    longer = _plan_of(config.updated({"horizon": 250}))
    assert longer.horizon == 250 and (np.array(longer.patch_names)[longer.patch[-1]] == "goal").all()
    with pytest.raises(ConfigError, match=r"plan_file null: no crossing plan for this gap \(RL's last stance"):
        _plan_of(config.updated({"scene_params": {"gap_length": 1.0}}))


@pytest.mark.parametrize("changes, named", [({"scene_params": {"gap_length": 0.5}}, "gap_length 0.5"),
                                            ({"scene_params": {"start_offset": 0.3}}, "start_offset 0.3"),
                                            ({"horizon": 250, "knots": 25}, "horizon 250")])
def test_the_shipped_plan_is_refused_for_a_geometry_it_was_not_made_for(changes, named):
    config = get_task("gap").default_config().updated(changes)
    with pytest.raises(ConfigError, match=f"made for gap_length 0.75, start_offset 0.24, horizon 200; this config "
                                          f"has {named}. Set `plan_file: null`"):
        _plan_of(config)


def test_the_shipped_plan_stays_with_walls_moved():  # the walls are not part of the plan's design
    moved = get_task("gap").default_config().updated({"scene_params": {**P, "wall_distance": 0.2}})
    assert np.array_equal(_plan_of(moved).patch, ContactPlan.load(plan_path()).patch)


def test_crossing_plan_refuses_a_base_too_slow_to_reach_the_goal():
    with pytest.raises(ValueError, match="cannot reach goal"):
        crossing_plan(GO2_LAYOUT, speed=0.4)
    # a base at v_des from the first step travels v_des T = 1 m: the rear feet still end short of goal
    with pytest.raises(ValueError, match="RL's last stance cannot reach goal: base at 0.76 m"):
        crossing_plan(GO2_LAYOUT, speed=0.5, ramp=0.01)
    with pytest.raises(ValueError, match="cannot reach goal"):
        crossing_plan(GO2_LAYOUT, gait=GAITS["trot"])  # lands a rear foot at 1.7 s, too early
    with pytest.raises(ValueError, match=r"FL's stance at steps \[61, 87\): no foothold within 0.05 m"):
        crossing_plan(GO2_LAYOUT, reach=0.05)  # the base moves more than 2 reach during the stance


def test_default_and_contact_implicit_configs():
    config = get_task("gap").default_config()
    assert config.optimizer.iterations == 1000 and config.optimizer.samples == 1024 and config.v_des == (0.65, 0, 0)
    assert config.cost.norm == "l2" and config.cost.position == 20 and not config.cost.rest_on_arrival
    assert (config.refine.free_knots, config.refine.samples, config.refine.iterations) == (6, 256, 100)
    assert config.refine_cost() == config.cost.model_copy(update={"rest_on_arrival": True})
    assert config.cost.contact == 7.5 and config.cost.forbidden == 0 and config.scene_params == P
    implicit = get_task("gap").contact_implicit_config(config)
    assert implicit.cost.contact == 0 and implicit.cost.forbidden == 7.5
    assert implicit.cost.forbidden_patches == ["floor"]
    unchanged = implicit.updated({"cost": {"contact": 7.5, "forbidden": 0.0, "forbidden_patches": []}})
    assert unchanged == config  # nothing else differs
    with pytest.raises(ConfigError, match="no contact-implicit"):
        get_task("trot").contact_implicit_config(get_task("trot").default_config())


def test_rest_on_arrival_stops_the_reference_when_the_rear_pair_lands_on_goal():
    config = get_task("gap").default_config()
    plain = build_problem(config).reference
    rest = build_problem(config.updated({"cost": {"rest_on_arrival": True}})).reference
    assert ContactPlan.load(plan_path()).arrival() == 173  # the rear pair on goal from 1.73 s; the
    # front pair's later step on goal does not count: it is already on the patch it ends on
    np.testing.assert_array_equal(rest.velocity[173:], 0.0)
    np.testing.assert_allclose(rest.velocity[:173], np.tile([0.65 * 200 / 173, 0.0, 0.0], (173, 1)), rtol=1e-15)
    np.testing.assert_array_equal(rest.path[173:], np.broadcast_to(rest.goal, (27, 3)))
    np.testing.assert_allclose(rest.goal, plain.goal, rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.diff(rest.path[:173, 0]), 0.65 * 200 / 173 * 0.01, rtol=1e-9)
    with pytest.raises(ConfigError, match="cost.rest_on_arrival: every foot .* from step 0"):
        build_problem(get_task("trot").default_config().updated({"cost": {"rest_on_arrival": True}}))


def test_a_refinement_with_its_own_cost_is_a_warm_started_solve_under_that_cost():
    """refine.cost swaps the weights and the references they track for the second phase only:
    the result equals the search and then a solve warm-started from it under the changed cost, bit
    for bit, and its best cost is scored under that cost from its first iteration."""
    config = get_task("gap").default_config().updated({
        "optimizer": {"samples": 8, "iterations": 2}, "threads": 1, "seed": 3,
        "refine": {"free_knots": 4, "samples": 8, "iterations": 2, "cost": {"rest_on_arrival": True}}})
    problem = build_problem(config)
    both = solver.run(problem)
    search = solver.run(build_problem(config.updated({"refine": {"free_knots": 0}})))
    warm = config.updated({"refine": {"free_knots": 0}, "cost": {"rest_on_arrival": True},
                           "optimizer": {"iterations": 2, "frozen_knots": 16, "init_std": config.refine.init_std}})
    recipe = solver.run(replace(build_problem(warm), initial_mean=search.best.knots))
    np.testing.assert_array_equal(both.best.knots, recipe.best.knots)
    np.testing.assert_array_equal(both.best.qpos, recipe.best.qpos)
    assert both.best.cost == recipe.best.cost and both.phases[0]["best_cost"] == search.best.cost
    assert [row["best_cost"] for row in both.history[2:]] == [row["best_cost"] for row in recipe.history]
    assert not np.array_equal(problem.reference.path, refinement(problem, search.best.knots).reference.path)
    with pytest.raises(ConfigError, match="refine.cost: contact: Input should be a valid number"):
        config.updated({"refine": {"cost": {"contact": "high"}}})
    with pytest.raises(ConfigError, match="cost.rest_on_arrival: every foot .* from step 0"):
        build_problem(get_task("trot").default_config().updated(
            {"refine": {"free_knots": 2, "cost": {"rest_on_arrival": True}}}))


def test_an_interrupt_before_a_refinement_with_its_own_cost_scores_keeps_the_search():
    config = get_task("gap").default_config().updated({
        "optimizer": {"samples": 8, "iterations": 2}, "threads": 1, "refine": {"samples": 8, "iterations": 2}})
    problem = build_problem(config)
    backend = create_backend("cpu", problem.compiled, problem.stance, config.horizon, 1)
    rollout, calls = backend.rollout, []

    def ctrl_c_in_the_refinements_first_rollout(ctrl):
        calls.append(len(ctrl))
        if len(calls) == 3:
            raise KeyboardInterrupt
        return rollout(ctrl)

    backend.rollout = ctrl_c_in_the_refinements_first_rollout
    result = solver.run(problem, backend)
    backend.close()
    search = solver.run(build_problem(config.updated({"refine": {"free_knots": 0}})))
    assert result.interrupted and result.best.cost == search.best.cost
    np.testing.assert_array_equal(result.best.knots, search.best.knots)
    assert result.phases[1] == {"samples": 8, "iterations": 0, "best_cost": None, "contact_errors": None}


def test_scene_params_are_checked():
    assert gap_scene(gap_length=0.5).patch("goal").pos[0] == pytest.approx(0.5 + P["platform_length"] / 2)
    with pytest.raises(ConfigError, match="unknown scene_params"):
        gap_scene(gap=0.5)
    with pytest.raises(ConfigError, match="wall_angle"):
        gap_scene(wall_angle=0)
    with pytest.raises(ConfigError, match="centre line"):
        gap_scene(wall_distance=0.03)


def test_metrics_goal_reached_and_floor_contacts():
    problem = build_problem(get_task("gap").default_config().updated({"optimizer": {"samples": 2}}))
    T, nu = problem.config.horizon, problem.model.nu
    qpos = np.tile(problem.stance.state[1:1 + problem.model.nq], (T, 1))
    qpos[-1, 0] = P["gap_length"] + 0.3  # base over goal
    touching = np.zeros((T, 4, 5), bool)
    touching[-10:, :, PATCHES.index("goal")] = True  # all four on goal for the last 0.1 s
    touching[-15:-10, 0, PATCHES.index("goal")] = True  # FL before that too: outside the window
    touching[-4, 2] = False  # RL misses one step of it
    robot_contacts = np.zeros((T, 1), int)
    robot_contacts[10:13, 0] = 2  # two bodies on the floor for three steps
    best = Best(0.0, np.zeros((problem.config.knots, nu)), np.zeros((T, nu)), qpos,
                np.zeros((T, problem.model.nv)), touching, robot_contacts)
    result = SolveResult(problem, best, [], 1.0, 1.0, 1, False)
    m = get_task("gap").metrics(result.trajectory(), problem.compiled)
    assert m == {"goal_reached": True, "base_over_goal": True, "feet_on_goal_at_end": True,
                 "goal_contact_end": [1.0, 1.0, 0.9, 1.0], "floor_contacts": 6}
    touching[-1, 3] = False  # RR lifted at the end
    m = get_task("gap").metrics(result.trajectory(), problem.compiled)
    assert not m["goal_reached"] and m["goal_contact_end"] == [1.0, 1.0, 0.9, 0.9]


@pytest.mark.parametrize("implicit", [False, True])
def test_zoco_solve_gap_runs_end_to_end(tmp_path, implicit):
    """The search and then the default refinement (with its own cost), at small N and K."""
    small = tmp_path / "small.yaml"
    small.write_text("refine: {samples: 8, iterations: 2}\n")
    args = ["solve", "gap", "-c", str(small), "-n", "16", "-k", "2", "--threads", "1", "--quiet", "--out",
            str(tmp_path / "out")]
    result = runner.invoke(app, args + (["--contact-implicit"] if implicit else []))
    assert result.exit_code == 0, result.output
    header = " ".join(result.output.split())  # the console wraps long lines
    assert ("N=16 K=2 elites=1, then refining the last 6 knots, N=8 K=2, init std 0.15, rest_on_arrival True "
            "seed=0") in header
    tmp_path = tmp_path / "out"
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert [(p["samples"], p["iterations"]) for p in metrics["phases"]] == [(16, 2), (8, 2)]
    for key in ("goal_reached", "floor_contacts", "mean_contact_error", "patch_contacts"):
        assert key in metrics
    assert set(metrics["patch_contacts"]) == set(PATCHES)
    assert metrics["iterations"] == 4 and 0 <= metrics["mean_contact_error"] <= 1
    config = yaml.safe_load((tmp_path / "config.yaml").read_text())
    assert config["cost"]["rest_on_arrival"] is False and config["refine"]["cost"] == {"rest_on_arrival": True}
    assert config["cost"]["contact"] == (0.0 if implicit else 7.5)
    assert config["cost"]["forbidden"] == (7.5 if implicit else 0.0)
    assert config["plan_file"] == "plan.yaml"  # the shipped plan's copy beside it, not the installed package's file
    assert (tmp_path / "contacts.png").stat().st_size > 0
    # The contact error is measured against the plan in both modes; only its weight differs.
    if implicit:
        assert metrics["cost_terms"]["contact"] == 0.0


def test_contact_implicit_is_refused_for_a_task_without_one(tmp_path):
    result = runner.invoke(app, ["solve", "trot", "--contact-implicit", "-n", "4", "-k", "1", "--out", str(tmp_path)])
    assert result.exit_code == 2 and "no contact-implicit" in result.output


def test_paper_gap_benchmark_refuses_a_bad_plan_file_before_solving(tmp_path):
    script = Path(__file__).parents[1] / "benchmarks" / "paper_gap.py"
    bad = tmp_path / "plan.yaml"
    bad.write_text("horizon: 200\nfeet: 3\n")
    for plan, message in [(tmp_path / "missing.yaml", "cannot read plan file"),
                          (bad, "'feet' must map each end-effector of ['FL', 'FR', 'RL', 'RR'] to a list of segments")]:
        run = subprocess.run([sys.executable, str(script), "--plan", str(plan), "--out", str(tmp_path / "out")],
                             capture_output=True, text=True, timeout=120)
        assert run.returncode == 2 and message in run.stderr and "Traceback" not in run.stderr, run.stderr
        assert not (tmp_path / "out").exists()


def test_paper_gap_benchmark_stopped_by_sigterm_keeps_the_stopped_run_in_its_table(tmp_path):
    script = Path(__file__).parents[1] / "benchmarks" / "paper_gap.py"
    run = subprocess.Popen([sys.executable, str(script), "-n", "8", "-k", "1000000", "--seeds", "0", "1", "--threads",
                            "1", "--out", str(tmp_path)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    first = run.stdout.readline()  # the first progress line: 50 iterations done
    assert "explicit seed 0: k 50/1000100" in first, first  # K and the default refinement's 100
    run.send_signal(signal.SIGTERM)
    err = run.communicate(timeout=120)[1]
    assert run.returncode == 0, err
    rows = json.loads((tmp_path / "summary.json").read_text())
    assert [(r["mode"], r["seed"], r["interrupted"]) for r in rows] == [("explicit", 0, True)]
    assert rows[0]["iterations"] > 1 and (tmp_path / "explicit-seed0" / "metrics.json").is_file()
    assert f"| explicit | 0 (stopped at k = {rows[0]['iterations']}) |" in (tmp_path / "summary.md").read_text()


def _paper_gap():
    script = Path(__file__).parents[1] / "benchmarks" / "paper_gap.py"
    spec = importlib.util.spec_from_file_location("paper_gap", script)
    paper_gap = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(paper_gap)
    return paper_gap


def test_paper_gap_rest_on_arrival_reaches_the_saved_config_of_either_mode(tmp_path):
    for mode, contact in (("explicit", 7.5), ("implicit", 0.0)):
        row = _paper_gap().run_one(mode, 0, 4, 1, 1, tmp_path, rest_on_arrival=True, refine={"free_knots": 0})
        saved = yaml.safe_load((tmp_path / f"{mode}-seed0" / "config.yaml").read_text())["cost"]
        assert row["iterations"] == 1 and saved["rest_on_arrival"] is True and saved["contact"] == contact


def test_paper_gap_refine_changes_the_tasks_second_phase(tmp_path):
    row = _paper_gap().run_one("explicit", 0, 4, 1, 1, tmp_path / "a", refine={"free_knots": 3, "samples": 4,
                                                                              "iterations": 2})
    saved = yaml.safe_load((tmp_path / "a" / "explicit-seed0" / "config.yaml").read_text())["refine"]
    assert row["iterations"] == 3 and saved["free_knots"] == 3 and saved["samples"] == 4
    assert saved["cost"] == {"rest_on_arrival": True}  # the task's, kept
    row = _paper_gap().run_one("explicit", 0, 4, 1, 1, tmp_path / "b", refine={"free_knots": 0})
    assert row["iterations"] == 1


def test_paper_gap_summary_leaves_a_stopped_run_out_of_its_mode_summary():
    paper_gap = _paper_gap()
    row = {"mode": "explicit", "goal_contact_end": [1.0] * 4, "floor_contacts": 0, "forward_distance_m": 1.25,
           "wall_time_s": 100.0}
    rows = [{**row, "seed": 0, "goal_reached": True, "mean_contact_error": 0.1, "interrupted": False,
             "iterations": 1000},
            {**row, "seed": 1, "goal_reached": False, "mean_contact_error": 0.5, "interrupted": True,
             "iterations": 40}]
    lines = paper_gap.table(rows).splitlines()
    assert lines[3].startswith("| explicit | 1 (stopped at k = 40) | no |")
    assert lines[4].startswith("| **explicit** | all 1 finished | 1/1 | | 0.0 (mean) | 0.100 +- 0.000 |")
    assert len(lines) == 5  # no implicit runs, no implicit summary
