"""Configs: the optimizer section, zoco 0.1's layout still loading, and progress lines in logs."""

import io
import json

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

import zoco
from zoco.cli import app
from zoco.config import GaitConfig, validate
from zoco.outputs.progress import SolveProgress

runner = CliRunner()

V01_CONFIG = """\
task: trot
horizon: 200
knots: 20
seed: 0
threads: null
backend: auto
v_des: [0.5, 0.0, 0.0]
gait: {period: 0.5, duty: 0.6, offsets: [0.0, 0.5, 0.5, 0.0], stance_start: 0.2, stance_end: 0.0}
plan_file: null
warm_start: null
scene_params: {}
cem: {samples: 1024, iterations: 200, elite_fraction: 0.05, beta_mean: 0.99, beta_cov: 0.3, init_std: 0.15,
      min_std: 0.01, include_mean: true, frozen_knots: 0}
refine: {free_knots: 0, samples: 256, iterations: 100, init_std: 0.15, cost: {}}
cost: {height: 5.0, orientation: 10.0, joints: 5.0, lin_vel: [5.0, 1.0, 1.0], ang_vel: 1.0, position: 0.0,
       rest_on_arrival: false, terminal_position: 200.0, terminal_orientation: 20.0, terminal_joints: 10.0,
       joint_vel: 0.01, ctrl: 0.01, contact: 7.5, forbidden: 0.0, forbidden_patches: [], running_scale: 1.0,
       norm: squared}
model: {collision: feet_base, foot_condim: 3, foot_friction: 0.8, timestep: 0.01, integrator: implicitfast,
        cone: pyramidal, solver_iterations: 20, ls_iterations: 10}
"""
"""The config.yaml that zoco 0.1 saved with the paper trot (N 1024, K 200, seed 0)."""


V02_CONFIG = """\
task: bound
robot: go2
horizon: 200
knots: 20
seed: 0
threads: null
backend: auto
v_des: [0.5, 0.0, 0.0]
gait: {period: 0.5, duty: 0.6, offsets: [0.0, 0.0, 0.5, 0.5], stance_start: 0.2, stance_end: 0.0}
plan_file: null
warm_start: null
scene_params: {}
optimizer: {name: cem, samples: 1024, iterations: 200, init_std: 0.15, frozen_knots: 0, elite_fraction: 0.05,
  min_std: 0.01, include_mean: true, keep_elites: 0.0, beta_mean: 0.99, beta_cov: 0.3}
refine: {free_knots: 0, samples: 256, iterations: 100, init_std: 0.15, cost: {}}
cost: {height: 5.0, orientation: 10.0, joints: 5.0, lin_vel: [5.0, 1.0, 1.0], ang_vel: 1.0, position: 0.0,
       rest_on_arrival: false, terminal_position: 200.0, terminal_orientation: 20.0, terminal_joints: 10.0,
       joint_vel: 0.01, ctrl: 0.01, contact: 7.5, forbidden: 0.0, forbidden_patches: [], running_scale: 1.0,
       norm: squared}
model: {collision: null, foot_condim: 3, foot_friction: 0.8, contact_dampratio: null, timestep: 0.01,
  integrator: implicitfast, cone: pyramidal, solver_iterations: 20, ls_iterations: 10}
"""
"""The config.yaml that zoco saved with a bound between 0.2 and 2026-12-21 (no colored noise, no preset)."""


def test_a_zoco_01_config_is_todays_trot_under_the_paper_preset():
    from zoco.batch.identity import job_id

    old = validate(yaml.safe_load(V01_CONFIG), "config.yaml")
    paper = zoco.get_task("trot").default_config().updated({"preset": "paper"})
    assert old.optimizer == zoco.CEMConfig() and old.robot == "go2"
    assert old.model.collision == "feet_base" and paper.model.collision is None  # the Go2's default set, named
    assert old.updated({"model": {"collision": None}, "preset": "paper"}) == paper
    assert job_id(old, None) == job_id(paper, None)
    assert job_id(old, None) != job_id(zoco.get_task("trot").default_config(), None)


def test_a_zoco_01_result_config_reruns(tmp_path):
    (tmp_path / "config.yaml").write_text(V01_CONFIG)
    result = runner.invoke(app, ["solve", "trot", "-c", str(tmp_path / "config.yaml"), "-n", "8", "-k", "1",
                                 "--quiet", "-o", str(tmp_path / "again")])
    assert result.exit_code == 0, result.output
    saved = yaml.safe_load((tmp_path / "again" / "config.yaml").read_text())
    assert "cem" not in saved and saved["optimizer"]["name"] == "cem" and saved["optimizer"]["samples"] == 8
    # zoco 0.1 had the paper's settings only: its cem: section reads with the paper preset
    assert (saved["preset"], saved["optimizer"]["noise_exponent"], saved["model"]["integrator"]) == (
        "paper", 0.0, "implicitfast")


def test_a_result_config_saved_before_presets_reruns_on_the_paper_settings(tmp_path):
    saved_then = yaml.safe_load(V02_CONFIG)
    bound = zoco.get_task("bound").default_config()
    assert bound.updated(saved_then) == bound.updated({"preset": "paper"})  # Table I, as it ran then
    # a config that names some fields only changes today's defaults
    assert (bound.updated({"optimizer": saved_then["optimizer"]}).optimizer.noise_exponent,
            bound.updated({"model": saved_then["model"]}).optimizer.noise_exponent) == (-1.0, -1.0)
    (tmp_path / "config.yaml").write_text(V02_CONFIG)
    result = runner.invoke(app, ["solve", "bound", "-c", str(tmp_path / "config.yaml"), "-n", "8", "-k", "1",
                                 "--quiet", "-o", str(tmp_path / "again")])
    assert result.exit_code == 0, result.output
    again = yaml.safe_load((tmp_path / "again" / "config.yaml").read_text())
    assert (again["preset"], again["optimizer"]["noise_exponent"], again["model"]["integrator"]) == (
        "paper", 0.0, "implicitfast")
    # today's saved config names its preset, null for the defaults, and reruns on them
    today = bound.model_dump(mode="json")
    assert today["preset"] is None and bound.updated(today) == bound


def test_the_quadruped_gaits_and_the_gap_default_to_blue_noise_under_euler_and_the_paper_preset_is_table_i():
    from zoco.batch.spec import _flatten
    from zoco.config import PRESETS, SolveConfig
    from zoco.gaits import GAITS
    from zoco.tasks.base import TUNED
    from zoco.tasks.gaits import PRONK_TUNED, TROT_BOUND_TUNED

    for gait, beta, floor in (("trot", -1.0, 16), ("pronk", -0.5, 26), ("bound", -1.0, 16)):
        tuned = zoco.get_task(gait).default_config()
        assert (tuned.preset, tuned.model.integrator, tuned.optimizer.noise_exponent, tuned.optimizer.min_elites) == (
            None, "euler", beta, floor)
        paper = tuned.updated({"preset": "paper"})
        table_i = SolveConfig(task=gait, gait=GaitConfig.of(GAITS[gait]), v_des=(0.5, 0.0, 0.0))
        assert paper.preset == "paper" and paper.model_copy(update={"preset": None}) == table_i
    pronk = zoco.get_task("pronk").default_config()
    assert (pronk.horizon, pronk.knots, pronk.model.timestep, pronk.optimizer.name, pronk.optimizer.init_std,
            pronk.optimizer.momentum, pronk.optimizer.min_elites) == (400, 25, 0.005, "mcem", 0.2, 0.6, 26)
    # a pronk config.yaml saved on the blue-noise default before 2026-12-24 reruns as it ran
    before = SolveConfig(task="pronk", gait=GaitConfig.of(GAITS["pronk"]), v_des=(0.5, 0.0, 0.0)).updated(TUNED)
    assert pronk.updated(before.model_dump(mode="json")) == before
    for earlier in ({"noise_exponent": -1.0, "min_elites": 1}, {"min_elites": 1}):  # and those on 30 knots, at -1, -0.5
        saved = before.updated({**PRONK_TUNED, "knots": 30, "optimizer": {**PRONK_TUNED["optimizer"], **earlier}})
        assert pronk.updated(saved.model_dump(mode="json")) == saved != pronk
        older = saved.model_dump(mode="json")
        del older["optimizer"]["min_elites"]  # saved before the setting existed: it ran with no floor
        assert pronk.updated(older) == saved
    assert pronk.updated(pronk.model_dump(mode="json")) == pronk  # today's saved config: the floor of 26
    assert pronk.updated({"optimizer": {"name": "mcem", "samples": 128}}).optimizer.min_elites == 26  # a change
    # the preset sets the settings classes' defaults (Table I) at exactly the fields the tasks tune, but
    # the pronk's momentum, which the switch to cem drops
    table_i = dict(_flatten(SolveConfig(task="pronk").model_dump(mode="json")))
    preset = dict(_flatten(PRESETS["paper"]))
    assert preset == {path: table_i[path] for path in preset}
    tuned = {path for changes in (TUNED, TROT_BOUND_TUNED, PRONK_TUNED) for path, _ in _flatten(changes)}
    assert set(preset) == tuned - {"optimizer.momentum"}
    gap = zoco.get_task("gap").default_config()  # the gap's own changes stay under the preset
    assert (gap.preset, gap.model.integrator, gap.optimizer.noise_exponent, gap.optimizer.min_elites) == (
        None, "euler", -1.0, 1)
    paper_gap = gap.updated({"preset": "paper"})
    assert (paper_gap.model.integrator, paper_gap.optimizer.noise_exponent, paper_gap.optimizer.iterations,
            paper_gap.cost.position, paper_gap.refine.free_knots) == ("implicitfast", 0.0, 1000, 20.0, 6)
    for task in ("walk", "hop"):  # their defaults are the paper's already
        default = zoco.get_task(task).default_config()
        assert default.updated({"preset": "paper"}).model_copy(update={"preset": None}) == default


def test_a_preset_goes_before_the_other_changes_and_an_unknown_one_is_refused():
    trot = zoco.get_task("trot").default_config()
    assert trot.updated({"preset": "paper", "model": {"integrator": "rk4"}}).model.integrator == "rk4"
    cmaes = trot.updated({"preset": "paper", "optimizer": {"name": "cmaes"}})  # CMA-ES has no colored noise
    assert cmaes.model.integrator == "implicitfast" and "noise_exponent" not in type(cmaes.optimizer).model_fields
    with pytest.raises(zoco.ConfigError, match=r"^config: preset: unknown preset 'papr'; choose paper$"):
        trot.updated({"preset": "papr"})
    result = runner.invoke(app, ["solve", "trot", "--preset", "table1", "-n", "8", "-k", "1", "--quiet"])
    assert result.exit_code == 2 and "config: preset: unknown preset 'table1'; choose paper" in result.output


def test_the_paper_preset_is_saved_and_its_run_reruns_from_the_saved_config(tmp_path):
    first = runner.invoke(app, ["solve", "pronk", "--preset", "paper", "-n", "8", "-k", "2", "--seed", "3",
                                "--threads", "1", "--quiet", "-o", str(tmp_path / "a")])
    assert first.exit_code == 0, first.output
    saved = yaml.safe_load((tmp_path / "a" / "config.yaml").read_text())
    assert (saved["preset"], saved["model"]["integrator"], saved["optimizer"]["noise_exponent"]) == (
        "paper", "implicitfast", 0.0)
    again = runner.invoke(app, ["solve", "pronk", "-c", str(tmp_path / "a" / "config.yaml"), "--quiet",
                                "-o", str(tmp_path / "b")])
    assert again.exit_code == 0, again.output
    a, b = (np.load(tmp_path / d / "trajectory.npz") for d in ("a", "b"))
    np.testing.assert_array_equal(a["qpos"], b["qpos"])
    tuned = runner.invoke(app, ["solve", "pronk", "-n", "8", "-k", "2", "--seed", "3", "--threads", "1", "--quiet",
                                "-o", str(tmp_path / "c")])
    assert tuned.exit_code == 0, tuned.output
    assert (a["qpos"].shape, np.load(tmp_path / "c" / "trajectory.npz")["qpos"].shape) == ((201, 19), (401, 19))
    # the header says which optimizer, physics, noise and symmetry ran
    paper, pronk = "dt=0.01 integrator=implicitfast noise_exponent=0.0", "dt=0.005 integrator=euler noise_exponent=-0.5"
    for run, said in ((first, paper), (again, paper), (tuned, f"{pronk} mirrored")):
        assert f"robot=go2 {said} backend=" in run.output.splitlines()[0]
    assert [run.output.split()[1:5] for run in (first, again, tuned)] == [
        ["cem", "N=8", "K=2", "elites=1"]] * 2 + [["mcem", "N=8", "K=2", "elites=2"]]  # the pronk's floor: 2 of 8


def test_the_paper_preset_goes_before_an_optimizer_named_with_it_on_the_command_line_in_a_file_or_a_spec(
        tmp_path):
    from zoco.batch.spec import parse_spec

    pronk = zoco.get_task("pronk").default_config()
    mppi = pronk.updated({"preset": "paper", "optimizer": {"name": "mppi"}})
    assert (mppi.optimizer.name, mppi.optimizer.init_std, mppi.horizon, mppi.knots, mppi.model.timestep) == (
        "mppi", 0.15, 200, 20, 0.01)
    assert pronk.updated({"optimizer": {"name": "mppi"}}).updated({"preset": "paper"}).optimizer.name == "cem"
    (tmp_path / "paper.yaml").write_text("preset: paper\noptimizer: {temperature: 2.0}\n")
    for args in (["--preset", "paper"], ["-c", str(tmp_path / "paper.yaml")]):
        out = tmp_path / args[0].strip("-")
        result = runner.invoke(app, ["solve", "pronk", "--optimizer", "mppi", *args, "-n", "8", "-k", "1",
                                     "--threads", "1", "--quiet", "-o", str(out)])
        assert result.exit_code == 0, result.output
        saved = yaml.safe_load((out / "config.yaml").read_text())
        assert (saved["optimizer"]["name"], saved["optimizer"]["init_std"], saved["horizon"]) == ("mppi", 0.15, 200)
    assert saved["optimizer"]["temperature"] == 2.0
    (tmp_path / "bad.yaml").write_text("preset: paper\noptimizer: 5\n")  # --optimizer does not paper over it
    bad = runner.invoke(app, ["solve", "pronk", "--optimizer", "mppi", "-c", str(tmp_path / "bad.yaml"), "-n", "8",
                              "-k", "1", "--quiet", "-o", str(tmp_path / "bad")])
    assert bad.exit_code == 2 and "config: optimizer: Input should be a valid dictionary" in bad.output
    assert not (tmp_path / "bad").exists()
    job = parse_spec({"task": "pronk", "base": {"preset": "paper"}, "grid": {"optimizer.name": ["mppi"]}}).jobs[0]
    assert job.config == mppi


def test_cem_changes_apply_to_the_cem_optimizer_and_conflicts_are_refused():
    config = zoco.get_task("trot").default_config()
    assert config.updated({"cem": {"samples": 64}}).optimizer.samples == 64
    assert config.updated({"optimizer": {"elite_fraction": 0.1}}).optimizer.elite_fraction == 0.1
    with pytest.raises(zoco.ConfigError, match=r"config: cem.samples: Input should be greater than or equal to 2; "
                                               r"cem.elite_frac: Extra inputs are not permitted"):
        config.updated({"cem": {"samples": -4, "elite_frac": 0.1}})
    with pytest.raises(zoco.ConfigError, match="optimizer.elite_frac: Extra inputs are not permitted"):
        config.updated({"optimizer": {"elite_frac": 0.1}})
    with pytest.raises(zoco.ConfigError, match="cem: holds settings of the cem optimizer, but optimizer.name is 'x'"):
        validate({"task": "trot", "optimizer": {"name": "x"}, "cem": {}}, "config")
    with pytest.raises(zoco.ConfigError, match="config: optimizer: unknown optimizer 'mpc'; "
                                               "available optimizers: cem, cmaes, mcem, mppi"):
        config.updated({"optimizer": {"name": "mpc"}})


def test_switching_the_optimizer_keeps_the_budget_and_drops_the_previous_settings():
    from zoco.config import switched_optimizer

    cem = zoco.get_task("gap").default_config().optimizer.model_dump()
    switched = switched_optimizer(cem, "other")
    assert switched == {"name": "other", "samples": 1024, "iterations": 1000, "init_std": 0.15, "frozen_knots": 0}
    assert switched_optimizer(cem, "cem") is cem


def test_a_config_saves_and_loads_to_the_same_config(tmp_path):
    config = zoco.get_task("gap").default_config().updated({"optimizer": {"beta_cov": 0.5}, "seed": 4})
    config.save(tmp_path / "c.yaml")
    assert validate(yaml.safe_load((tmp_path / "c.yaml").read_text()), "c.yaml") == config


def _record(iteration, elapsed):
    return {"iteration": iteration, "best_cost": 100.0 - iteration, "mean_contact_error": 0.25, "elapsed_s": elapsed}


def test_progress_in_a_log_is_plain_lines_with_time_left():
    config = zoco.get_task("trot").default_config().updated({"optimizer": {"iterations": 4}})
    log = io.StringIO()
    progress = SolveProgress(config, stream=log, interval_s=0.0)
    for k in range(4):
        progress.update(_record(k, 2.0 * (k + 1)))
    progress.close()
    assert log.getvalue().splitlines() == [
        f"trot: iteration {k + 1}/4  best cost {100.0 - k:.2f}  contact error 0.250  elapsed 0:00:0{2 * (k + 1)}  "
        f"left 0:00:0{2 * (3 - k)}" for k in range(4)]
    quiet = io.StringIO()
    progress = SolveProgress(config, stream=quiet, interval_s=3600.0)
    for k in range(4):
        progress.update(_record(k, 1.0))
    assert [line.split("  ")[0] for line in quiet.getvalue().splitlines()] == ["trot: iteration 1/4",
                                                                              "trot: iteration 4/4"]


def test_zoco_solve_prints_progress_lines_when_stdout_is_not_a_terminal(tmp_path):
    result = runner.invoke(app, ["solve", "pronk", "-n", "8", "-k", "3", "--threads", "1", "-o", str(tmp_path)])
    assert result.exit_code == 0, result.output
    lines = [line for line in result.output.splitlines() if line.startswith("pronk: iteration")]
    assert [line.split("  ")[0] for line in lines] == ["pronk: iteration 1/3", "pronk: iteration 3/3"]
    assert json.loads((tmp_path / "metrics.json").read_text())["iterations"] == 3
    assert np.load(tmp_path / "trajectory.npz")["qpos"].shape == (401, 19)  # the pronk's 400 steps of 5 ms
