"""The plant: each perturbation changes what it should, a replay without one is the solve's own
rollout bit for bit, draws are seeded, bad perturb files are refused with their messages."""

import json

import mujoco
import numpy as np
import pytest
from typer.testing import CliRunner

import zoco
from zoco import solver
from zoco.batch import parse_spec, run_batch
from zoco.cli import app
from zoco.errors import ConfigError
from zoco.outputs.dataset_reader import Dataset
from zoco.outputs.results import load_result
from zoco.plant import PerturbConfig, Plant, outcome, read_perturb_file, replay, robustness

runner = CliRunner()


@pytest.fixture(scope="module")
def solved(tmp_path_factory):
    out = tmp_path_factory.mktemp("trot")
    config = zoco.get_task("trot").default_config().updated({"optimizer": {"samples": 16, "iterations": 3},
                                                             "threads": 1})
    problem = zoco.build_problem(config)
    return problem, solver.run(problem), out


def standing(problem, perturb=None, steps=100):
    """The base height after `steps` steps holding the stance's servo targets."""
    execution = replay(problem, np.tile(problem.stance.ctrl, (steps, 1)), PerturbConfig.model_validate(perturb or {}))
    return execution.qpos[-1, 2]


def test_a_replay_without_perturbation_is_the_solves_rollout_bit_for_bit(solved):
    problem, result, _ = solved
    execution = replay(problem, result.best.ctrl)
    np.testing.assert_array_equal(execution.qpos[1:], result.best.qpos)
    np.testing.assert_array_equal(execution.qvel[1:], result.best.qvel)
    np.testing.assert_array_equal(execution.touching, result.best.touching)
    assert outcome(problem, execution)["realized_contact_error"] == result.best.contact_errors / (200 * 4)
    assert not execution.diverged


def test_payload_mass_and_weak_servos_lower_the_base_and_less_friction_barely_moves_it(solved):
    problem = solved[0]
    nominal = standing(problem)
    assert nominal == pytest.approx(problem.stance.height, abs=1e-3)
    for perturb in ({"payload": 0.3}, {"mass_scale": 1.3}, {"gain_scale": 0.7}):
        assert standing(problem, perturb) < nominal - 0.015, perturb  # 18-28 mm lower
    # Less friction lets the splayed feet slide a little: the base rises by under a millimetre.
    assert 0 < standing(problem, {"friction": {"floor": 0.6}}) - nominal < 0.001


def test_a_push_changes_the_robots_momentum_by_its_impulse(solved):
    problem = solved[0]
    impulse = np.array([1.5, -4.0, 2.0])
    for payload in (0.0, 0.2):
        plant = Plant(problem, PerturbConfig(payload=payload, pushes=[{"time": 0.05, "impulse": impulse.tolist()}]))
        plant.model.opt.gravity[:] = 0.0  # free floating: only the push changes the momentum
        plant.model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
        # RK4 integrates the servos and the joint damping explicitly (the implicit integrators'
        # damping terms shift the momentum by ~0.1 %; under RK4 it is J to 4e-5).
        plant.model.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
        plant.reset()
        base = problem.compiled.robot.base_body
        mass = plant.model.body_subtreemass[base]
        assert mass == pytest.approx(problem.model.body_subtreemass[base] * (1 + payload))
        velocities = []
        for _ in range(8):
            plant.step(problem.stance.ctrl)
            mujoco.mj_forward(plant.model, plant.data)  # mj_step leaves the derived quantities of the step's start
            mujoco.mj_subtreeVel(plant.model, plant.data)
            velocities.append(plant.data.subtree_linvel[base].copy())
        # The push acts over the 6th step (t in [0.05, 0.06)): the centre of mass's velocity jumps by J / m.
        np.testing.assert_allclose(velocities[5] - velocities[4], impulse / mass, rtol=1e-4)
        np.testing.assert_allclose(velocities[4] - velocities[0], 0.0, atol=5e-5)  # no push: drifts by 1e-5
        np.testing.assert_allclose(velocities[7] - velocities[5], 0.0, atol=5e-5)


def test_friction_scales_the_patches_pairs_and_gains_scale_the_servos(solved):
    problem = solved[0]
    plant = Plant(problem, PerturbConfig(friction={"floor": 0.6}, gain_scale=0.5))
    np.testing.assert_allclose(plant.model.pair_friction[:, :2], 0.6 * problem.model.pair_friction[:, :2])
    np.testing.assert_array_equal(plant.model.pair_friction[:, 2:], problem.model.pair_friction[:, 2:])
    np.testing.assert_allclose(plant.model.actuator_gainprm[:, 0], 15.0)
    np.testing.assert_allclose(plant.model.actuator_biasprm[:, 1:3], [[-15.0, -0.5]] * problem.model.nu)


def test_a_delay_is_the_controls_shifted_behind_the_stances_targets(solved):
    problem, result, _ = solved
    delayed = replay(problem, result.best.ctrl, PerturbConfig(delay=3))
    shifted = np.vstack([np.tile(problem.stance.ctrl, (3, 1)), result.best.ctrl[:-3]])
    np.testing.assert_array_equal(delayed.qpos, replay(problem, shifted).qpos)


def test_draws_are_seeded_inside_their_ranges_and_a_plant_needs_one(solved):
    problem, result, _ = solved
    family = PerturbConfig(payload=(0.0, 0.3), friction={"floor": (0.5, 1.0)},
                           pushes=[{"time": (0.5, 1.5), "impulse": [0.0, (-5.0, 5.0), 0.0]}])
    assert not family.fixed
    draws = [family.draw(np.random.default_rng(4)) for _ in range(2)]
    assert draws[0] == draws[1] and draws[0].fixed
    assert 0.0 <= draws[0].payload <= 0.3 and 0.5 <= draws[0].friction["floor"] <= 1.0
    assert 0.5 <= draws[0].pushes[0].time <= 1.5 and -5.0 <= draws[0].pushes[0].impulse[1] <= 5.0
    with pytest.raises(ValueError, match="a plant needs one fixed perturbation"):
        Plant(problem, family)
    records = robustness(problem, result.best.ctrl, family, draws=3, seed=1)
    assert records == robustness(problem, result.best.ctrl, family, draws=3, seed=1)
    assert len({r["perturb"]["payload"] for r in records}) == 3


def test_observations_carry_the_noise_and_a_unit_quaternion(solved):
    problem = solved[0]
    plant = Plant(problem, PerturbConfig(qpos_noise=0.01, qvel_noise=0.1))
    qpos, qvel = plant.observe(np.random.default_rng(0))
    assert np.linalg.norm(qpos[3:7]) == pytest.approx(1.0)
    assert 0.001 < np.abs(qpos[7:] - plant.data.qpos[7:]).mean() < 0.02
    assert 0.01 < np.abs(qvel - plant.data.qvel).mean() < 0.2
    exact = Plant(problem).observe(np.random.default_rng(0))
    np.testing.assert_array_equal(exact[1], plant.data.qvel)


@pytest.mark.parametrize("text, message", [
    ("payload: [0.3, 0.1]\n", "payload: a range [low, high] needs low <= high, got [0.3, 0.1]"),
    ("gain_scale: 0\n", "gain_scale: must be > 0, got 0"),
    ("payload: -0.1\n", "payload: must be >= 0, got -0.1"),
    ("delay: -1\n", "delay: Input should be greater than or equal to 0"),
    ("pushes: [{time: 1}]\n", "pushes.0.impulse: Field required"),
    ("payloads: 0.2\n", "payloads: Extra inputs are not permitted"),
    ("friction: {floor: .nan}\n", "friction.floor: must be finite, got nan"),
    ("payload: [1, 2, 3]\n", "payload: expected a number or a range [low, high], got [1, 2, 3]"),
])
def test_a_bad_perturb_file_is_refused_naming_the_field(tmp_path, text, message):
    path = tmp_path / "p.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError) as err:
        read_perturb_file(str(path))
    assert message in str(err.value)


def test_names_a_plant_does_not_have_are_refused(solved):
    problem = solved[0]
    with pytest.raises(ConfigError, match=r"perturb.friction: 'wall' is not a patch of scene 'flat': \['floor'\]"):
        Plant(problem, PerturbConfig(friction={"wall": 0.5}))
    with pytest.raises(ConfigError, match="perturb.pushes: 'world' is not a body of robot 'go2'"):
        Plant(problem, PerturbConfig(pushes=[{"time": 0, "impulse": [0, 0, 1], "body": "world"}]))


def test_zoco_replay_prints_every_draw_and_writes_the_records(tmp_path):
    out = tmp_path / "trot"
    solved = runner.invoke(app, ["solve", "trot", "-n", "8", "-k", "2", "--threads", "1", "--quiet", "-o", str(out)])
    assert solved.exit_code == 0, solved.output
    loaded = load_result(out)  # rebuilt with the drawing-only shapes, which change no physics
    np.testing.assert_array_equal(replay(loaded.problem, loaded.traj["ctrl"]).qpos, loaded.traj["qpos"])
    nominal = runner.invoke(app, ["replay", str(out)])
    assert nominal.exit_code == 0, nominal.output
    error = json.loads((out / "metrics.json").read_text())["mean_contact_error"]
    assert f"draw 0: contact error {error:.4f}  fell no " in nominal.output
    (tmp_path / "p.yaml").write_text("payload: [0.1, 0.3]\npushes: [{time: 1.0, impulse: [0, 5, 0]}]\n")
    drawn = runner.invoke(app, ["replay", str(out), "--perturb", str(tmp_path / "p.yaml"), "--draws", "3",
                                "--json", str(tmp_path / "r.json")])
    assert drawn.exit_code == 0, drawn.output
    records = json.loads((tmp_path / "r.json").read_text())
    assert [r["draw"] for r in records] == [0, 1, 2]
    assert f"survived {sum(not r['fell'] for r in records)} of 3 without falling" in drawn.output
    assert 'pushes [{"time":1.0,"impulse":[0.0,5.0,0.0]}]' in drawn.output


# ---- robustness in batches ---------------------------------------------------------------------------
SPEC = {"task": "trot", "base": {"horizon": 50, "knots": 6, "optimizer": {"samples": 8, "iterations": 2}},
        "grid": {"seed": [0, 1]}}


def test_a_batch_with_robustness_stores_each_trajectorys_survival(tmp_path):
    (tmp_path / "family.yaml").write_text("payload: [0, 0.2]\npushes: [{time: 0.25, impulse: [0, [-5, 5], 0]}]\n")
    spec = parse_spec({**SPEC, "robustness": {"draws": 3, "perturb": "family.yaml", "seed": 2}}, tmp_path)
    plain = parse_spec(SPEC)
    assert [j.job_id for j in spec.jobs] != [j.job_id for j in plain.jobs]  # the entries differ
    run_batch(spec, tmp_path / "d.h5", workers=1, threads=1)
    with Dataset(tmp_path / "d.h5") as ds:
        for traj in ds:
            checked = traj.metrics["robustness"]
            problem = zoco.build_problem(zoco.SolveConfig.model_validate(traj.config))
            family = PerturbConfig.model_validate({"payload": [0, 0.2],
                                                   "pushes": [{"time": 0.25, "impulse": [0, [-5, 5], 0]}]})
            again = robustness(problem, traj["ctrl"], family, draws=3, seed=2)
            assert checked["contact_errors"] == [r["realized_contact_error"] for r in again]
            assert traj.survival == 1 - sum(r["fell"] for r in again) / 3
    info = runner.invoke(app, ["dataset", "info", str(tmp_path / "d.h5")])
    survived = sum(t.survival == 1.0 for t in Dataset(tmp_path / "d.h5"))
    assert f"robustness (open loop, 3 drawn plants each): {survived}/2 survive every draw" in info.output


@pytest.mark.parametrize("section, message", [
    ({"draws": 0, "perturb": {}}, "spec robustness: draws: Input should be greater than or equal to 1"),
    ({"draws": 2}, "spec robustness: perturb: Field required"),
    ({"draws": 2, "perturb": {"payload": -1}}, "spec robustness: perturb.payload: must be >= 0, got -1"),
    ({"perturb": "none.yaml"}, "cannot read perturb file"),
    ([1], "spec robustness: expected a mapping with keys draws, perturb, seed"),
])
def test_a_bad_robustness_section_is_refused(tmp_path, section, message):
    with pytest.raises(ConfigError) as err:
        parse_spec({**SPEC, "robustness": section}, tmp_path)
    assert message in str(err.value)
