"""Plug-ins: a task, an optimizer and a robot defined outside the package, each one class plus its
registration, solved from the command line; nothing else in zoco names them."""

import json

import mujoco
import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

import zoco
from zoco.cli import app
from zoco.optimizers import registry as optimizer_registry
from zoco.robots import registry as robot_registry
from zoco.robots.go2 import Go2
from zoco.rollout import registry as backend_registry
from zoco.rollout.cpu import CpuRollout
from zoco.scenes import Patch, Scene
from zoco.tasks import registry as task_registry

runner = CliRunner()
SMALL = ["-n", "8", "-k", "2", "--threads", "1", "--quiet"]


# ---- a task: standing on a raised platform ----------------------------------------------------------
class Stand(zoco.Task):
    """All four feet on a platform for the whole horizon, the base at rest (the worked example of
    docs/extending.md)."""

    name = "stand"
    description = "stand still on a 10 cm platform"

    def scene(self, params):
        height = params.get("height", 0.1)
        return Scene("platform", (Patch("platform", "box", (0, 0, height / 2), (1, 1, height / 2)),),
                     start_patch="platform")

    def default_config(self):
        return zoco.SolveConfig(task=self.name, v_des=(0.0, 0.0, 0.0), gait=zoco.GaitConfig(
            period=1.0, duty=1.0, offsets=(0, 0, 0, 0)))

    def metrics(self, trajectory, compiled):
        return {"final_base_height_above_platform_m": float(trajectory["qpos"][-1, 2]
                                                            - compiled.scene.patch("platform").top_height())}


@pytest.fixture
def stand(monkeypatch):
    monkeypatch.setattr(task_registry.TASKS, "entries", dict(task_registry.TASKS.entries))
    return zoco.register_task(Stand())


def test_a_task_from_outside_the_package_solves_from_the_command_line(stand, tmp_path):
    listed = runner.invoke(app, ["tasks"])
    assert "stand    stand still on a 10 cm platform" in listed.output
    result = runner.invoke(app, ["solve", "stand", *SMALL, "-o", str(tmp_path)])
    assert result.exit_code == 0, result.output
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["task"] == "stand" and set(metrics["patch_contacts"]) == {"platform"}
    assert 0.2 < metrics["final_base_height_above_platform_m"] < 0.35  # standing on it, not on a floor below
    plan = zoco.ContactPlan.load(tmp_path / "plan.yaml")
    assert plan.patch_names == ("platform",) and plan.contact.all()


def test_registering_checks_the_type_and_the_name(stand):
    with pytest.raises(ValueError, match="task 'stand' is already registered"):
        zoco.register_task(Stand())
    with pytest.raises(TypeError,
                       match="register_task takes a zoco.tasks.Task instance, got <class .test_plugins.Stand.>"):
        zoco.register_task(Stand)


# ---- an optimizer: random search around the best sample so far ---------------------------------------
class RandomSearchConfig(zoco.OptimizerConfig):
    name: str = "random"
    shrink: float = 0.9


class RandomSearch(zoco.Optimizer):
    """Gaussian samples around the best sample so far, the spread shrinking every iteration."""

    name = "random"
    config_class = RandomSearchConfig
    description = "random search around the best sample"

    def init(self, mean):
        return {"center": mean, "std": self.settings.init_std, "best": np.inf}

    def sample(self, state, rng, out):
        out[:] = state["center"] + state["std"] * rng.standard_normal(out.shape)
        return np.clip(out, -1.0, 1.0, out=out)

    def update(self, state, samples, costs):
        i = int(np.argmin(costs))
        better = costs[i] < state["best"]
        return {"center": samples[i].copy() if better else state["center"], "std": state["std"] * self.settings.shrink,
                "best": min(costs[i], state["best"])}

    def record(self, state):
        return {"search_std": state["std"]}


@pytest.fixture
def random_search(monkeypatch):
    monkeypatch.setattr(optimizer_registry.OPTIMIZERS, "entries", dict(optimizer_registry.OPTIMIZERS.entries))
    return zoco.register_optimizer(RandomSearch)


def test_an_optimizer_from_outside_the_package_runs_the_solve_and_its_refinement(random_search, tmp_path):
    config = tmp_path / "refine.yaml"
    config.write_text("optimizer: {shrink: 0.5}\nrefine: {free_knots: 2, samples: 4, iterations: 2}\n")
    result = runner.invoke(app, ["solve", "trot", "--optimizer", "random", "-c", str(config), *SMALL, "-o",
                                 str(tmp_path / "run")])
    assert result.exit_code == 0, result.output
    assert "trot: random N=8 K=2, then refining the last 2 knots" in result.output
    saved = yaml.safe_load((tmp_path / "run" / "config.yaml").read_text())
    assert saved["optimizer"] == {"name": "random", "samples": 8, "iterations": 2, "init_std": 0.15,
                                  "frozen_knots": 0, "shrink": 0.5}  # CEM's own settings dropped, the budget kept
    history = (tmp_path / "run" / "history.csv").read_text().splitlines()
    assert history[0].endswith(",diverged,search_std,elapsed_s") and len(history) == 5
    assert [float(row.split(",")[-2]) for row in history[1:]] == [0.075, 0.0375, 0.075, 0.0375]
    metrics = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert metrics["optimizer"] == "random" and [p["samples"] for p in metrics["phases"]] == [8, 4]
    again = runner.invoke(app, ["solve", "trot", "-c", str(tmp_path / "run" / "config.yaml"), "--quiet", "-o",
                                str(tmp_path / "again")])
    assert again.exit_code == 0, again.output
    for name in ("knots_normalized", "qpos"):
        np.testing.assert_array_equal(np.load(tmp_path / "run" / "trajectory.npz")[name],
                                      np.load(tmp_path / "again" / "trajectory.npz")[name])


def test_the_solver_keeps_frozen_knots_whatever_an_optimizer_draws(random_search):
    config = zoco.get_task("trot").default_config().updated(
        {"optimizer": {"name": "random", "samples": 4, "iterations": 2, "frozen_knots": 18}, "threads": 1})
    result = zoco.solve(config=config, progress=False)
    start = result.problem.start_knots()
    np.testing.assert_array_equal(result.best.knots[:18], start[:18])
    assert (result.best.knots[18:] != start[18:]).all()


def test_optimizer_registration_and_selection_errors(random_search):
    with pytest.raises(ValueError, match="optimizer 'random' is already registered"):
        zoco.register_optimizer(RandomSearch)

    class Misnamed(RandomSearch):
        name = "misnamed"

    with pytest.raises(ValueError, match="Misnamed.config_class must default its name to 'misnamed'"):
        zoco.register_optimizer(Misnamed)
    unknown = runner.invoke(app, ["solve", "trot", "--optimizer", "annealing", "--quiet"])
    assert unknown.exit_code == 2
    assert ("config: optimizer: unknown optimizer 'annealing'; available optimizers: cem, cmaes, mcem, mppi, "
            "random") in unknown.output
    listed = runner.invoke(app, ["optimizers"])
    assert "random   random search around the best sample\n         settings: samples, iterations, init_std, " \
           "frozen_knots, shrink" in listed.output


# ---- a robot: the Go2 with stiffer servos, and one that names only its front feet ----------------------
class StiffGo2(Go2):
    name = "go2_stiff"
    description = "the Go2 with Kp 40"

    def add_to(self, spec, model, visual=False):
        super().add_to(spec, model, visual)
        for actuator in spec.actuators:
            actuator.set_to_position(kp=40.0, kv=1.0)


class FrontFeetGo2(Go2):
    """The Go2 whose contact plans name the front feet only: two end-effectors."""

    name = "go2_front"
    end_effectors = ("FL", "FR")


@pytest.fixture
def robots(monkeypatch):
    monkeypatch.setattr(robot_registry.ROBOTS, "entries", dict(robot_registry.ROBOTS.entries))
    return zoco.register_robot(StiffGo2()), zoco.register_robot(FrontFeetGo2())


def test_a_robot_from_outside_the_package_is_solved_with(robots, tmp_path):
    result = runner.invoke(app, ["solve", "trot", "--robot", "go2_stiff", *SMALL, "-o", str(tmp_path)])
    assert result.exit_code == 0, result.output
    assert yaml.safe_load((tmp_path / "config.yaml").read_text())["robot"] == "go2_stiff"
    problem = zoco.build_problem(zoco.get_task("trot").default_config().updated({"robot": "go2_stiff"}))
    assert (problem.model.actuator_gainprm[:, 0] == 40.0).all()
    assert problem.stance.height > zoco.build_problem(zoco.get_task("trot").default_config()).stance.height


def test_plans_costs_and_results_follow_a_robot_with_two_end_effectors(robots, tmp_path):
    plan = zoco.Gait(period=0.5, duty=0.6, offsets=(0.0, 0.5), stance_start=0.2).plan(200, 0.01, ("FL", "FR"))
    plan.save(tmp_path / "front.yaml")
    args = ["solve", "trot", "--robot", "go2_front", "--plan", str(tmp_path / "front.yaml"), *SMALL]
    result = runner.invoke(app, [*args, "-o", str(tmp_path / "run")])
    assert result.exit_code == 0, result.output
    traj = np.load(tmp_path / "run" / "trajectory.npz")
    assert traj["planned_patch"].shape == (200, 2) and traj["touching"].shape == (200, 2, 1)
    metrics = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert metrics["contact_errors"] == (traj["realized_patch"] != traj["planned_patch"]).sum()
    assert metrics["mean_contact_error"] == metrics["contact_errors"] / 400
    four_feet = runner.invoke(app, ["solve", "trot", "--robot", "go2_front", *SMALL])  # the trot preset: 4 offsets
    assert four_feet.exit_code == 2
    assert ("task 'trot': its gait has 4 phase offsets, one per foot, but robot 'go2_front' has 2 end-effectors "
            "['FL', 'FR']; gait tasks for it: walk, hop") in four_feet.output


def test_robot_errors_name_the_robot_and_the_element(robots, tmp_path):
    class NoFoot(Go2):
        name = "nofoot"
        end_effectors = ("FL", "paw")

    with pytest.raises(zoco.ConfigError, match="robot 'nofoot': end-effector 'paw': the model has no geom named 'paw'"):
        zoco.build_problem(zoco.get_task("trot").default_config().updated({"robot": zoco.register_robot(NoFoot()).name}
                                                                          ))
    unknown = runner.invoke(app, ["solve", "trot", "--robot", "spot", "--quiet"])
    assert unknown.exit_code == 2
    assert "unknown robot 'spot'; available robots: go2, go2_front, go2_stiff" in unknown.output
    (tmp_path / "legs.yaml").write_text("model: {collision: legs}\n")
    collision = runner.invoke(app, ["solve", "trot", "--quiet", "-c", str(tmp_path / "legs.yaml")])
    assert collision.exit_code == 2
    assert "model.collision: robot 'go2' has no collision set 'legs'; choose feet_base, feet_base_calves, full" in \
        collision.output
    listed = runner.invoke(app, ["robots"])
    assert "go2_stiff the Go2 with Kp 40 (end-effectors FL FR RL RR;" in listed.output


def test_a_robot_reads_its_layout_from_the_model():
    layout = zoco.build_problem(zoco.get_task("trot").default_config()).compiled.robot
    model = zoco.build_problem(zoco.get_task("trot").default_config()).model
    assert layout.end_effectors == ("FL", "FR", "RL", "RR") and not layout.ee_is_body.any()
    assert [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) for g in layout.ee_ids] == ["FL", "FR", "RL", "RR"]
    assert mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, layout.base_body) == "base"
    np.testing.assert_array_equal(layout.actuated_qpos, np.arange(7, 19))
    np.testing.assert_array_equal(layout.leg_roots[:, :2], [[0.1934, 0.0465], [0.1934, -0.0465], [-0.1934, 0.0465],
                                                            [-0.1934, -0.0465]])
    np.testing.assert_allclose(layout.ctrl_range[:3], [[-0.9472, 0.9472], [-1.4708, 3.3907], [-2.6227, -0.93776]])


# ---- a rollout backend: the CPU backend on one thread ------------------------------------------------
class SerialCpu(CpuRollout):
    name = "serial"

    def __init__(self, compiled, stance, horizon, threads=None):
        super().__init__(compiled, stance, horizon, 1)


def test_a_backend_from_outside_the_package_runs_the_rollouts(monkeypatch, tmp_path):
    monkeypatch.setattr(backend_registry.BACKENDS, "entries", dict(backend_registry.BACKENDS.entries))
    zoco.register_backend("serial", SerialCpu)
    result = runner.invoke(app, ["solve", "trot", "--backend", "serial", *SMALL, "-o", str(tmp_path / "serial")])
    assert result.exit_code == 0, result.output
    assert json.loads((tmp_path / "serial" / "metrics.json").read_text())["backend"] == "serial (1 threads)"
    cpu = runner.invoke(app, ["solve", "trot", "--backend", "cpu", *SMALL, "-o", str(tmp_path / "cpu")])
    assert cpu.exit_code == 0, cpu.output
    np.testing.assert_array_equal(np.load(tmp_path / "serial" / "trajectory.npz")["qpos"],
                                  np.load(tmp_path / "cpu" / "trajectory.npz")["qpos"])
    with pytest.raises(ValueError, match="'auto' is zoco's choice among the backends"):
        zoco.register_backend("auto", SerialCpu)
    unknown = runner.invoke(app, ["solve", "trot", "--backend", "gpu", "--quiet"])
    assert unknown.exit_code == 2 and "unknown backend 'gpu'; choose cpu, mjx, serial, warp or auto" in unknown.output
