import csv
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

import zoco
from zoco import solver
from zoco.cli import app
from zoco.gaits import GAITS
from zoco.outputs.results import load_result, write_result
from zoco.robots.go2_constants import FEET

runner = CliRunner()
OUTPUTS = ("config.yaml", "plan.yaml", "trajectory.npz", "metrics.json", "history.csv", "contacts.png")


@pytest.fixture(scope="module")
def trot_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("trot")
    result = runner.invoke(app, ["solve", "trot", "--samples", "64", "--iterations", "3", "--seed", "7",
                                 "--out", str(out), "--quiet", "--threads", "2"])
    assert result.exit_code == 0, result.output
    return out


def test_zoco_solve_trot_writes_every_output(trot_run):
    for name in OUTPUTS:
        assert (trot_run / name).stat().st_size > 0, name
    metrics = json.loads((trot_run / "metrics.json").read_text())
    assert metrics["backend"] == "cpu (2 threads)"
    for key in ("mean_contact_error", "distance_m", "wall_time_s", "rollouts_per_second", "cost_terms"):
        assert key in metrics
    assert 0 <= metrics["mean_contact_error"] <= 1
    assert metrics["iterations"] == 3 and metrics["samples"] == 64
    traj = np.load(trot_run / "trajectory.npz")
    assert traj["qpos"].shape == (201, 19) and traj["ctrl"].shape == (200, 12)
    assert traj["knots"].shape == (20, 12) and traj["realized_patch"].shape == (200, 4)
    errors = (traj["realized_patch"] != traj["planned_patch"]).sum()
    assert errors == metrics["contact_errors"]
    assert sum(metrics["contact_error_kinds"].values()) == errors
    assert metrics["contact_errors_per_end_effector"] == {
        foot: int((traj["realized_patch"][:, i] != traj["planned_patch"][:, i]).sum()) for i, foot in enumerate(FEET)}
    history = (trot_run / "history.csv").read_text().splitlines()
    assert len(history) == 4 and history[0].startswith("iteration,phase,best_cost")
    config = yaml.safe_load((trot_run / "config.yaml").read_text())
    assert config["seed"] == 7 and config["optimizer"] == {**config["optimizer"], "name": "cem", "samples": 64}
    assert config["gait"]["period"] == 0.5 and config["robot"] == "go2"


def test_saved_config_reproduces_the_run_bit_for_bit_on_one_thread(trot_run, tmp_path):
    result = runner.invoke(app, ["solve", "trot", "--config", str(trot_run / "config.yaml"), "--out", str(tmp_path),
                                 "--quiet", "--threads", "1"])
    assert result.exit_code == 0, result.output
    first, again = np.load(trot_run / "trajectory.npz"), np.load(tmp_path / "trajectory.npz")
    for key in ("qpos", "qvel", "ctrl", "knots", "realized_patch"):
        np.testing.assert_array_equal(first[key], again[key])


def test_sample_blocks_split_the_samples_in_order_among_the_threads():
    blocks = solver.SampleBlocks(7, 3)
    try:
        assert blocks.slices == [slice(0, 2), slice(2, 4), slice(4, 7)]
        assert blocks.map(lambda b: list(range(7))[b]) == [[0, 1], [2, 3], [4, 5, 6]]
    finally:
        blocks.close()
    assert solver.SampleBlocks(2, 4).slices == [slice(0, 1), slice(1, 2)]  # never an empty block


def test_python_api_matches_the_cli(trot_run):
    result = zoco.solve("trot", samples=64, iterations=3, seed=7, progress=False)
    np.testing.assert_array_equal(result.trajectory()["qpos"], np.load(trot_run / "trajectory.npz")["qpos"])


def test_interrupt_keeps_the_best_result_so_far(tmp_path):
    config = zoco.get_task("pronk").default_config().updated({"cem": {"samples": 32, "iterations": 50}})
    problem = zoco.build_problem(config)

    def stop_after_two(record):
        if record["iteration"] == 1:
            raise KeyboardInterrupt

    result = solver.run(problem, on_iteration=stop_after_two)
    assert result.interrupted and result.iterations_done == 2
    metrics = write_result(result, tmp_path)
    assert metrics["interrupted"] and (tmp_path / "trajectory.npz").exists()


def test_an_interrupt_in_the_search_skips_the_refinement_and_one_in_the_refinement_keeps_both():
    config = zoco.get_task("pronk").default_config().updated({"cem": {"samples": 16, "iterations": 2},
                                                              "refine": {"free_knots": 2, "samples": 8}})
    assert config.total_iterations == 2 + 100
    assert config.updated({"refine": {"free_knots": 0}}).total_iterations == 2
    problem = zoco.build_problem(config)

    def stop_at(iteration):
        def callback(record):
            if record["iteration"] == iteration:
                raise KeyboardInterrupt
        return callback

    in_search = solver.run(problem, on_iteration=stop_at(0))
    assert in_search.interrupted and in_search.iterations_done == 1 and len(in_search.phases) == 1
    in_refinement = solver.run(problem, on_iteration=stop_at(3))
    assert in_refinement.interrupted and in_refinement.iterations_done == 4
    assert [p["iterations"] for p in in_refinement.phases] == [2, 2]
    assert in_refinement.rollouts == 2 * 16 + 2 * 8


def test_sigterm_stops_zoco_solve_and_saves_the_best_result_so_far(tmp_path):
    """`kill PID` (how schedulers stop jobs) ends a solve as Ctrl-C does, not with nothing saved."""
    solve = subprocess.Popen([sys.executable, "-c", "from zoco.cli import app; app()", "solve", "trot", "-n", "8",
                              "-k", "1000000", "--threads", "1", "--quiet", "-o", str(tmp_path / "run")],
                             stderr=subprocess.PIPE, text=True)
    header = solve.stderr.readline()  # printed once the problem is built, just before the first iteration
    assert "N=8 K=1000000" in header, header
    time.sleep(3)  # many iterations of 8 rollouts
    solve.send_signal(signal.SIGTERM)
    rest = solve.communicate(timeout=120)[1]
    assert solve.returncode == 130, header + rest
    assert "best result so far saved" in rest
    metrics = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert metrics["interrupted"] and metrics["iterations"] > 1


def test_bad_inputs_end_in_clear_errors(tmp_path):
    unknown = runner.invoke(app, ["solve", "gallop", "--quiet"])
    assert unknown.exit_code == 2 and "unknown task 'gallop'" in unknown.output
    bad_config = tmp_path / "bad.yaml"
    bad_config.write_text("cem:\n  samples: -4\n  elite_frac: 0.1\n")
    res = runner.invoke(app, ["solve", "trot", "--config", str(bad_config), "--quiet"])
    assert res.exit_code == 2
    assert "cem.samples" in res.output and "cem.elite_frac" in res.output
    bad_plan = tmp_path / "plan.yaml"
    bad_plan.write_text("horizon: 200\nfeet: {FL: []}\n")
    res = runner.invoke(app, ["solve", "trot", "--plan", str(bad_plan), "--quiet"])
    assert res.exit_code == 2 and "missing ['FR', 'RL', 'RR']" in res.output


def test_tasks_lists_the_gaits():
    result = runner.invoke(app, ["tasks"])
    assert result.exit_code == 0
    for name in ("trot", "pronk", "bound"):
        assert name in result.output


def test_warm_start_begins_at_the_saved_best_trajectory(tmp_path):
    # Two samples at the mean (std ~0): one iteration scores the initial mean alone.
    config = tmp_path / "config.yaml"
    config.write_text("cem: {samples: 2, iterations: 1, init_std: 1.0e-9, min_std: 0.0}\n")

    def final_cost(name, *options):
        result = runner.invoke(app, ["solve", "trot", "--config", str(config), "--out", str(tmp_path / name),
                                     "--quiet", *options])
        assert result.exit_code == 0, result.output
        return json.loads((tmp_path / name / "metrics.json").read_text())["final_cost"]

    problem = zoco.build_problem(zoco.get_task("trot").default_config())
    crouched = np.broadcast_to(problem.controls.normalize(problem.stance.ctrl), (20, 12)) + 0.2
    np.savez(tmp_path / "crouched.npz", knots_normalized=crouched)
    cold = final_cost("cold")
    warm = final_cost("warm", "--warm-start", str(tmp_path / "crouched.npz"))
    assert abs(warm - cold) > 0.1 * cold  # started elsewhere than at the stance
    assert final_cost("again", "--warm-start", str(tmp_path / "warm")) == pytest.approx(warm, rel=1e-6)
    assert yaml.safe_load((tmp_path / "again" / "config.yaml").read_text())["warm_start"] == str(tmp_path / "warm")
    warm_problem = zoco.build_problem(problem.config.updated({"warm_start": str(tmp_path / "crouched.npz")}))
    np.testing.assert_array_equal(warm_problem.initial_mean, crouched)
    (tmp_path / "crouched.npz").unlink()  # a result stays viewable without the file it started from
    assert load_result(tmp_path / "warm").config.warm_start == str(tmp_path / "crouched.npz")


def test_saved_config_names_the_plan_beside_it_and_the_warm_start_by_absolute_path(tmp_path, monkeypatch):
    """The saved config re-runs from any directory: --warm-start is resolved, the plan is the copy beside it."""
    monkeypatch.chdir(tmp_path)
    Path("config.yaml").write_text("cem: {samples: 2, iterations: 1}\n")
    GAITS["trot"].plan(200, 0.01, FEET).save("plan.yaml")
    for name, options in (("first", []), ("second", ["--warm-start", "first", "--plan", "plan.yaml"])):
        result = runner.invoke(app, ["solve", "trot", "-c", "config.yaml", "-o", name, "--quiet", *options])
        assert result.exit_code == 0, result.output
    saved = yaml.safe_load(Path("second/config.yaml").read_text())
    assert saved["warm_start"] == str(tmp_path.resolve() / "first")
    assert saved["plan_file"] == "plan.yaml"
    assert Path("second/plan.yaml").read_text() == Path("plan.yaml").read_text()
    assert yaml.safe_load(Path("first/config.yaml").read_text())["plan_file"] is None  # the gait preset's plan


def test_a_moved_result_reruns_bit_for_bit_without_the_plan_file_it_came_from(tmp_path, monkeypatch):
    plan = tmp_path / "my_plan.yaml"
    GAITS["pronk"].plan(200, 0.01, FEET).save(plan)
    args = ["-n", "8", "-k", "2", "--seed", "3", "--threads", "1", "--quiet"]
    first = runner.invoke(app, ["solve", "trot", "--plan", str(plan), "-o", str(tmp_path / "run"), *args])
    assert first.exit_code == 0, first.output
    plan.unlink()
    (tmp_path / "run").rename(tmp_path / "moved")
    monkeypatch.chdir(tmp_path / "moved")  # a relative --config: its plan.yaml is found beside it, not in the cwd
    again = runner.invoke(app, ["solve", "trot", "-c", "config.yaml", "-o", str(tmp_path / "again"), *args])
    assert again.exit_code == 0, again.output
    before, after = np.load(tmp_path / "moved" / "trajectory.npz"), np.load(tmp_path / "again" / "trajectory.npz")
    for key in ("qpos", "ctrl", "planned_patch", "realized_patch"):
        np.testing.assert_array_equal(before[key], after[key])
    pronk, trot = (GAITS[g].plan(200, 0.01, FEET).patch for g in ("pronk", "trot"))
    np.testing.assert_array_equal(after["planned_patch"], pronk)  # the plan it was given, not the task's gait
    assert (pronk != trot).any()


def test_relative_paths_in_a_config_file_are_relative_to_its_folder(tmp_path, monkeypatch):
    (tmp_path / "configs").mkdir()
    GAITS["pronk"].plan(200, 0.01, FEET).save(tmp_path / "configs" / "pronk_plan.yaml")
    (tmp_path / "configs" / "c.yaml").write_text("plan_file: pronk_plan.yaml\ncem: {samples: 2, iterations: 1}\n")
    monkeypatch.chdir(tmp_path)
    result = runner.invoke(app, ["solve", "trot", "-c", "configs/c.yaml", "-o", "out", "--quiet"])
    assert result.exit_code == 0, result.output
    assert Path("out/plan.yaml").read_text() == Path("configs/pronk_plan.yaml").read_text()
    missing = tmp_path / "configs" / "d.yaml"
    missing.write_text("plan_file: nowhere.yaml\n")
    refused = runner.invoke(app, ["solve", "trot", "-c", str(missing), "-o", "out2", "--quiet"])
    assert refused.exit_code == 2 and str(tmp_path / "configs" / "nowhere.yaml") in refused.output


def test_frozen_knots_refine_only_the_end_of_a_warm_started_result(trot_run, tmp_path):
    config = tmp_path / "tail.yaml"
    config.write_text("cem: {frozen_knots: 17, init_std: 0.05}\n")
    result = runner.invoke(app, ["solve", "trot", "--warm-start", str(trot_run), "-c", str(config), "-n", "16",
                                 "-k", "3",
                                 "--threads", "1", "--quiet", "-o", str(tmp_path / "tail")])
    assert result.exit_code == 0, result.output
    start = np.load(trot_run / "trajectory.npz")
    tail = np.load(tmp_path / "tail" / "trajectory.npz")
    np.testing.assert_array_equal(tail["knots_normalized"][:17], start["knots_normalized"][:17])
    assert (tail["knots_normalized"][17:] != start["knots_normalized"][17:]).any()
    # The spline is global: the controls change everywhere, but less with every knot further back.
    knot_change, ctrl_change = tail["knots"] - start["knots"], tail["ctrl"] - start["ctrl"]
    np.testing.assert_allclose(ctrl_change[-1], knot_change[-1], atol=1e-12)  # the last knot is the last step's
    assert np.abs(ctrl_change[:100]).max() < 1e-2 * np.abs(knot_change).max()
    config.write_text("cem: {frozen_knots: 20}\n")
    refused = runner.invoke(app, ["solve", "trot", "-c", str(config), "--quiet"])
    assert refused.exit_code == 2 and "cem.frozen_knots (20) must be below knots (20)" in refused.output


def test_refine_is_the_search_then_a_warm_started_solve_of_its_last_knots(trot_run, tmp_path):
    """One solve with `refine` equals trot_run (N 64, K 3, seed 7) and then a solve warm-started
    from it over its last 3 knots at the same seed, bit for bit."""
    config = tmp_path / "refine.yaml"
    config.write_text("refine: {free_knots: 3, samples: 16, iterations: 3, init_std: 0.05}\n")
    both = runner.invoke(app, ["solve", "trot", "-c", str(config), "-n", "64", "-k", "3", "--seed", "7",
                               "--threads", "1", "--quiet", "-o", str(tmp_path / "both")])
    assert both.exit_code == 0, both.output
    assert "N=64 K=3 elites=13, then refining the last 3 knots, N=16 K=3, init std 0.05 seed=7" in both.output
    config.write_text("optimizer: {frozen_knots: 17, init_std: 0.05}\n")
    tail = runner.invoke(app, ["solve", "trot", "--warm-start", str(trot_run), "-c", str(config), "-n", "16", "-k",
                               "3", "--seed", "7", "--threads", "1", "--quiet", "-o", str(tmp_path / "tail")])
    assert tail.exit_code == 0, tail.output
    refined, recipe = np.load(tmp_path / "both" / "trajectory.npz"), np.load(tmp_path / "tail" / "trajectory.npz")
    for key in ("knots_normalized", "qpos", "ctrl", "realized_patch"):
        np.testing.assert_array_equal(refined[key], recipe[key])
    metrics, searched = (json.loads((d / "metrics.json").read_text()) for d in (tmp_path / "both", trot_run))
    assert metrics["final_cost"] == json.loads((tmp_path / "tail" / "metrics.json").read_text())["final_cost"]
    assert metrics["iterations"] == 6 and metrics["samples"] == 64
    assert [(p["samples"], p["iterations"]) for p in metrics["phases"]] == [(64, 3), (16, 3)]
    assert metrics["phases"][0]["best_cost"] == searched["final_cost"] >= metrics["final_cost"]
    history = list(csv.DictReader((tmp_path / "both" / "history.csv").open()))
    assert [(int(r["iteration"]), int(r["phase"])) for r in history] == [(0, 0), (1, 0), (2, 0), (3, 1), (4, 1), (5, 1)]
    saved = yaml.safe_load((tmp_path / "both" / "config.yaml").read_text())
    assert saved["refine"] == {"free_knots": 3, "samples": 16, "iterations": 3, "init_std": 0.05, "cost": {}}
    config.write_text("refine: {free_knots: 21}\n")
    refused = runner.invoke(app, ["solve", "trot", "-c", str(config), "--quiet"])
    assert refused.exit_code == 2 and "refine.free_knots (21) must be at most knots (20)" in refused.output


def test_warm_start_errors_name_the_option(trot_run, tmp_path):
    config = tmp_path / "config.yaml"
    config.write_text("knots: 10\n")
    fewer_knots = runner.invoke(app, ["solve", "trot", "--warm-start", str(trot_run), "--quiet", "--config",
                                      str(config)])
    assert fewer_knots.exit_code == 2
    assert "warm_start" in fewer_knots.output and "(20, 12)" in fewer_knots.output and "(10, 12)" in fewer_knots.output
    missing = runner.invoke(app, ["solve", "trot", "--warm-start", str(tmp_path / "nothing"), "--quiet"])
    assert missing.exit_code == 2 and "warm_start: cannot read" in missing.output
