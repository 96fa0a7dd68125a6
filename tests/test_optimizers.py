"""The built-in optimizers beside the paper's CEM: exact updates on small known problems, convergence on
a quadratic, and every optimizer through the solve, its refinement, a warm start and a batch."""

import math

import numpy as np
import pytest
from colorednoise import powerlaw_psd_gaussian
from typer.testing import CliRunner

import zoco
from zoco.cli import app
from zoco.optimizers.cem import CEM, CEMConfig
from zoco.optimizers.gaussian import Gaussian, draw, elite_count
from zoco.optimizers.mcem import MomentumCEM, MomentumCEMConfig, elite_weights
from zoco.optimizers.mppi import MPPI, MPPIConfig, adaptive_temperature, effective_share, path_integral_weights
from zoco.outputs.dataset_reader import Dataset
from zoco.outputs.results import load_result

runner = CliRunner()
SAMPLES = np.array([[0.4], [-0.9], [0.8], [0.1]])
COSTS = np.array([1.0, 5.0, 2.0, np.inf])


def _converges(optimizer, state, iterations=80, n=200):
    rng = np.random.default_rng(1)
    target = np.array([0.3, -0.5, 0.1, 0.7])
    z = np.empty((n, 4))
    for _ in range(iterations):
        optimizer.sample(state, rng, out=z)
        state = optimizer.update(state, z, ((z - target) ** 2).sum(-1))
    return state, target


# ---- CEM's elite memory -------------------------------------------------------------------------

def test_kept_elites_compete_again_with_their_known_costs():
    cem = CEM(CEMConfig(samples=4, elite_fraction=0.5, beta_mean=1.0, beta_cov=1.0, min_std=0.0, keep_elites=0.5))
    first = cem.update(Gaussian(np.zeros(1), np.ones(1)), SAMPLES, COSTS)
    assert first.kept.tolist() == [[0.4]] and first.kept_costs.tolist() == [1.0]  # the better half of the elites
    # every new sample is worse than the kept one: the elite set is the kept sample and the best new one
    second = cem.update(first, np.array([[0.0], [0.2], [-0.5], [0.9]]), np.array([3.0, 1.5, 9.0, 8.0]))
    assert second.mean[0] == pytest.approx((0.4 + 0.2) / 2) and second.var[0] == pytest.approx(0.01)
    assert second.kept.tolist() == [[0.4]]


def test_without_kept_elites_cem_keeps_nothing():
    cem = CEM(CEMConfig(samples=4, elite_fraction=0.5))
    assert cem.update(Gaussian(np.zeros(1), np.ones(1)), SAMPLES, COSTS).kept is None


# ---- the floor on the elite count ---------------------------------------------------------------

@pytest.mark.parametrize("samples, min_elites, count", [(128, 26, 26), (256, 26, 26), (512, 26, 26), (1024, 26, 52),
                                                       (100, 1, 5), (100, 2, 5), (100, 26, 20), (8, 26, 2), (2, 26, 1)])
def test_min_elites_raises_the_elite_count_as_far_as_a_fifth_of_the_samples(samples, min_elites, count):
    assert elite_count(samples, 0.05, min_elites) == count


def test_min_elites_takes_the_lowest_costs_into_the_elite_set():
    samples = np.array([[0.4], [-0.9], [0.8], [0.1], [0.0], [0.6], [0.3], [0.5], [0.2], [0.7]])
    costs = np.array([1.0, 5.0, 2.0, np.inf, 4.0, 9.0, 8.0, 7.0, 6.0, 3.0])
    settings = {"samples": 10, "elite_fraction": 0.1, "beta_mean": 1.0, "beta_cov": 1.0, "min_std": 0.0}
    one = CEM(CEMConfig(**settings)).update(Gaussian(np.zeros(1), np.ones(1)), samples, costs)
    assert one.mean[0] == pytest.approx(0.4) and one.var[0] == pytest.approx(0.0)
    two = CEM(CEMConfig(min_elites=2, **settings)).update(Gaussian(np.zeros(1), np.ones(1)), samples, costs)
    assert two.mean[0] == pytest.approx(0.6) and two.var[0] == pytest.approx(0.04)  # costs 1 and 2
    mcem = MomentumCEM(MomentumCEMConfig(min_elites=3, momentum=0.5, cov_momentum=0.5, **{
        k: v for k, v in settings.items() if not k.startswith("beta")}))
    three = mcem.update(Gaussian(np.zeros(1), np.ones(1)), samples, costs)  # a fifth of 10: 2, not 3
    assert three.mean[0] == pytest.approx(0.6)


def test_min_elites_below_one_is_refused():
    with pytest.raises(zoco.ConfigError, match=r"config: optimizer.min_elites: Input should be greater than or "
                                                r"equal to 1"):
        zoco.get_task("trot").default_config().updated({"optimizer": {"min_elites": 0}})


# ---- momentum CEM -------------------------------------------------------------------------------

def test_momentum_half_steps_onto_the_elites_and_more_extrapolates():
    settings = {"samples": 4, "elite_fraction": 0.5, "min_std": 0.0}
    onto = MomentumCEM(MomentumCEMConfig(momentum=0.5, cov_momentum=0.5, **settings))
    new = onto.update(Gaussian(np.array([0.0]), np.array([1.0])), SAMPLES, COSTS)
    assert new.mean[0] == pytest.approx(0.6) and new.var[0] == pytest.approx(0.04)  # elites 0.4 and 0.8
    past = MomentumCEM(MomentumCEMConfig(momentum=2 / 3, cov_momentum=0.2, **settings))
    new = past.update(Gaussian(np.array([0.4]), np.array([1.0])), SAMPLES, COSTS)
    assert new.mean[0] == pytest.approx(0.4 + 2 * (0.6 - 0.4))  # kappa = gamma / (1 - gamma) = 2
    assert new.var[0] == pytest.approx(1.0 + 0.25 * (0.04 - 1.0))
    far = past.update(Gaussian(np.array([0.9]), np.array([1.0])), np.array([[0.95], [0.99], [0.0], [0.0]]),
                      np.array([1.0, 2.0, 3.0, 4.0]))
    assert far.mean[0] == 1.0  # 0.9 + 2 * (0.97 - 0.9) leaves the box: clipped onto it


def test_temperature_weights_the_elites_by_their_scaled_costs():
    assert elite_weights(np.array([1.0, 2.0, 3.0]), None).tolist() == pytest.approx([1 / 3] * 3)
    w = np.exp(-np.array([0.0, 0.5, 1.0]) / 0.5)
    np.testing.assert_allclose(elite_weights(np.array([1.0, 2.0, 3.0]), 0.5), w / w.sum())
    np.testing.assert_allclose(elite_weights(np.array([2.0, 2.0]), 0.1), [0.5, 0.5])  # no spread: equal weights
    mcem = MomentumCEM(MomentumCEMConfig(samples=4, elite_fraction=0.5, temperature=1.0, cov_momentum=0.5,
                                         min_std=0.0))
    new = mcem.update(Gaussian(np.array([0.0]), np.array([1.0])), SAMPLES, COSTS)
    w0, w2 = 1 / (1 + math.exp(-1)), math.exp(-1) / (1 + math.exp(-1))  # elite costs 1 and 2 scale to 0 and 1
    mean = w0 * 0.4 + w2 * 0.8
    assert new.mean[0] == pytest.approx(mean)
    assert new.var[0] == pytest.approx(w0 * (0.4 - mean) ** 2 + w2 * (0.8 - mean) ** 2)


def test_momentum_cem_converges_on_a_quadratic():
    mcem = MomentumCEM(MomentumCEMConfig(samples=200, elite_fraction=0.1, momentum=0.6, cov_momentum=0.4,
                                         temperature=0.5, min_std=0.0, keep_elites=0.2))
    state, target = _converges(mcem, Gaussian(np.zeros(4), np.full(4, 0.25)))
    np.testing.assert_allclose(state.mean, target, atol=1e-3)


# ---- MPPI -------------------------------------------------------------------------------------

def test_mppi_averages_with_exponential_weights_and_anneals_its_noise():
    mppi = MPPI(MPPIConfig(samples=4, temperature=1.0, std_decay=0.5, min_std=0.2))
    new = mppi.update(Gaussian(np.array([0.0]), np.array([1.0])), SAMPLES, COSTS)
    w = np.exp(-np.array([0.0, 4.0, 1.0]))
    assert new.mean[0] == pytest.approx((w @ [0.4, -0.9, 0.8]) / w.sum())
    assert new.var[0] == pytest.approx(0.25)
    floored = mppi.update(Gaussian(np.array([0.0]), np.array([0.09])), SAMPLES, COSTS)
    assert floored.var[0] == pytest.approx(0.04)  # 0.3 * 0.5 = 0.15 is below min_std 0.2
    assert mppi.update(new, SAMPLES, np.full(4, np.inf)) is new


def test_effective_sample_share_and_the_adaptive_temperature():
    assert effective_share(np.full(4, 0.25)) == pytest.approx(1.0)
    assert effective_share(np.array([1.0, 0.0, 0.0, 0.0])) == pytest.approx(0.25)
    costs = np.random.default_rng(0).uniform(0, 10, 500)
    temperature = adaptive_temperature(costs, 0.1)
    assert effective_share(path_integral_weights(costs, temperature)) == pytest.approx(0.1, rel=1e-6)
    assert adaptive_temperature(1000 * costs, 0.1) == pytest.approx(1000 * temperature, rel=1e-6)  # scale-free
    assert adaptive_temperature(np.full(3, 2.0), 0.5) == 1.0


def test_adaptive_mppi_does_not_depend_on_the_scale_of_the_cost():
    mppi = MPPI(MPPIConfig(samples=4, adaptive_ess=0.5))
    state = Gaussian(np.array([0.0]), np.array([1.0]))
    np.testing.assert_allclose(mppi.update(state, SAMPLES, COSTS).mean, mppi.update(state, SAMPLES, 1e4 * COSTS).mean)


def test_mppi_converges_on_a_quadratic():
    mppi = MPPI(MPPIConfig(samples=200, adaptive_ess=0.05, std_decay=0.93, min_std=0.0))
    state, target = _converges(mppi, Gaussian(np.zeros(4), np.full(4, 0.25)))
    np.testing.assert_allclose(state.mean, target, atol=1e-3)


# ---- CMA-ES from cma ----------------------------------------------------------------------------

def test_cmaes_is_reproducible_keeps_frozen_knots_and_converges():
    pytest.importorskip("cma")
    from zoco.optimizers.cmaes import CMAES, CMAESConfig

    def run(seed):
        cmaes = CMAES(CMAESConfig(samples=16, init_std=0.3, frozen_knots=1))
        state = cmaes.init(np.array([[0.2, -0.4], [0.0, 0.0], [0.0, 0.0]]))
        rng, target, z = np.random.default_rng(seed), np.array([[0.2, -0.4], [0.5, -0.3], [0.1, 0.6]]), None
        global_state = np.random.get_state()[1].copy()
        for _ in range(150):
            z = cmaes.sample(state, rng, out=np.empty((16, 3, 2)))
            costs = ((z - target) ** 2).sum(axis=(1, 2))
            costs[3] = np.inf  # a diverged rollout
            state = cmaes.update(state, z, costs)
        assert np.array_equal(np.random.get_state()[1], global_state)  # numpy's global generator untouched
        return z, cmaes.record(state)["sigma"]

    cmaes = CMAES(CMAESConfig(samples=6))
    start = np.array([[0.3, -1.0], [0.5, 0.99]])
    first = cmaes.sample(cmaes.init(start), np.random.default_rng(0), out=np.empty((6, 2, 2)))
    np.testing.assert_array_equal(first[0], start)  # the starting mean, exactly, even on the bounds
    z, sigma = run(0)
    assert (z[:, 0] == [0.2, -0.4]).all() and np.abs(z).max() <= 1.0
    np.testing.assert_allclose(z[0], [[0.2, -0.4], [0.5, -0.3], [0.1, 0.6]], atol=1e-3)
    assert sigma < 1e-2
    again, _ = run(0)
    np.testing.assert_array_equal(z, again)
    assert not np.array_equal(run(1)[0], z)


@pytest.mark.parametrize("setting, parents", [({}, 8), ({"elite_fraction": 0.25}, 4), ({"elite_fraction": 0.05}, 1),
                                              ({"elite_fraction": 1.0}, 16), ({"parents": 5}, 5),
                                              ({"parents": 40}, 16)])
def test_cmaes_parents_or_elite_fraction_is_the_number_of_parents(setting, parents):
    pytest.importorskip("cma")
    from zoco.optimizers.cmaes import CMAES, CMAESConfig

    cmaes = CMAES(CMAESConfig(samples=16, **setting))
    state = cmaes.init(np.zeros((3, 2)))
    cmaes.sample(state, np.random.default_rng(0), out=np.empty((16, 3, 2)))
    weights = state.strategy.sp.weights
    assert weights.mu == parents  # cma's default: half the population
    assert (np.asarray(weights[:parents]) > 0).all() and (np.asarray(weights[parents:]) <= 0).all()


def test_cmaes_parents_and_elite_fraction_together_are_refused():
    config = zoco.get_task("trot").default_config()
    with pytest.raises(zoco.ConfigError, match=r"config: optimizer: parents \(26\) and elite_fraction "
                                               r"\(0.2\) both set: give one, a count or a share of the samples"):
        config.updated({"optimizer": {"name": "cmaes", "parents": 26, "elite_fraction": 0.2}})
    assert config.updated({"optimizer": {"name": "cmaes", "parents": 26}}).optimizer.parent_count(1024) == 26


def test_cmaes_without_cma_is_a_clear_error(monkeypatch):
    import builtins

    from zoco.errors import ConfigError
    from zoco.optimizers.cmaes import CMAES, CMAESConfig

    real = builtins.__import__
    monkeypatch.setattr(builtins, "__import__", lambda name, *a, **k: (_ for _ in ()).throw(ImportError(name))
                        if name == "cma" else real(name, *a, **k))
    with pytest.raises(ConfigError, match=r"optimizer cmaes needs the cma package: pip install 'zoco\[cma\]'"):
        CMAES(CMAESConfig())


# ---- colored noise (iCEM) ----------------------------------------------------------------------

def test_white_noise_is_the_generators_normal_draws_bit_for_bit():
    state = Gaussian(np.full((5, 3), 0.1), np.full((5, 3), 0.04))
    z = draw(state, np.random.default_rng(7), np.empty((6, 5, 3)), include_mean=False)
    eps = np.random.default_rng(7).standard_normal((6, 5, 3))
    np.testing.assert_array_equal(z, np.clip(eps * np.sqrt(0.04) + 0.1, -1, 1))


@pytest.mark.parametrize("optimizer", [CEM(CEMConfig(noise_exponent=2.0, include_mean=False)),
                                       MomentumCEM(MomentumCEMConfig(noise_exponent=2.0, include_mean=False)),
                                       MPPI(MPPIConfig(noise_exponent=2.0, include_mean=False))])
def test_colored_noise_moves_neighbouring_knots_together_and_actuators_independently(optimizer):
    state = Gaussian(np.zeros((20, 2)), np.full((20, 2), 0.01))  # std 0.1: nothing reaches the box
    z = optimizer.sample(state, np.random.default_rng(0), np.empty((4000, 20, 2)))
    # colorednoise's 1/f^2 series along each actuator's 20 knots (its last axis is time, zoco's axis 1)
    series = powerlaw_psd_gaussian(2.0, (4000, 2, 20), random_state=np.random.default_rng(0))
    np.testing.assert_array_equal(z, np.moveaxis(series, -1, 1) * 0.1)
    power = np.mean(z * z)
    assert np.mean(z[:, 1:] * z[:, :-1]) / power > 0.8  # white: 0.003 on the same draws' count
    assert abs(np.mean(z[..., 0] * z[..., 1]) / power) < 0.01


def test_blue_noise_moves_neighbouring_knots_apart():
    state = Gaussian(np.zeros((20, 2)), np.full((20, 2), 0.01))
    z = CEM(CEMConfig(noise_exponent=-1.0, include_mean=False)).sample(state, np.random.default_rng(0),
                                                                       np.empty((4000, 20, 2)))
    assert np.mean(z[:, 1:] * z[:, :-1]) / np.mean(z * z) < -0.35  # 1/f^-1: -0.40 over 20 knots


@pytest.mark.parametrize("stds, frozen, beta", [([0.15] * 4, 0, -1.0), ([0.075] * 4, 0, -0.5), ([0.3] * 4, 0, -1.0),
                                                 ([0.0, 0.0, 0.15, 0.075], 2, -0.75)])
def test_annealed_color_scales_the_exponent_by_the_searched_knots_spread(stds, frozen, beta):
    """beta -1 times the mean std of the unfrozen knots over init_std 0.15, at most 1 (0.3: capped;
    frozen knots do not count: with them the last case would be -0.375)."""
    state = Gaussian(np.zeros((4, 2)), np.repeat(np.square(stds)[:, None], 2, axis=1))
    optimizer = CEM(CEMConfig(noise_exponent=-1.0, anneal_color=True, frozen_knots=frozen, include_mean=False))
    assert optimizer.noise_exponent(state) == pytest.approx(beta, abs=1e-15)
    assert optimizer.record(state)["noise_exponent"] == pytest.approx(beta, abs=1e-15)
    z = optimizer.sample(state, np.random.default_rng(3), np.empty((5, 4, 2)))
    expected = draw(state, np.random.default_rng(3), np.empty((5, 4, 2)), False, optimizer.noise_exponent(state))
    np.testing.assert_array_equal(z, expected)


def test_without_annealing_the_exponent_is_the_setting_and_the_history_row_unchanged():
    state = Gaussian(np.zeros((4, 2)), np.full((4, 2), 0.05**2))
    optimizer = CEM(CEMConfig(noise_exponent=-1.0))
    assert optimizer.noise_exponent(state) == -1.0 and list(optimizer.record(state)) == ["mean_std"]
    assert CEM(CEMConfig(anneal_color=True)).noise_exponent(state) == 0.0  # white stays white


def test_colored_noise_is_only_for_the_gaussian_optimizers_within_its_range():
    with pytest.raises(ValueError, match="noise_exponent\n  Input should be less than or equal to 8"):
        CEMConfig(noise_exponent=9.0)
    pytest.importorskip("cma")
    from zoco.optimizers.cmaes import CMAESConfig

    with pytest.raises(ValueError, match="noise_exponent\n  Extra inputs are not permitted"):
        CMAESConfig(noise_exponent=2.0)


def test_the_blue_noise_example_config_solves_with_blue_noise(solve_example):
    """examples/configs/blue_noise.yaml, as docs/optimizers.md runs it, reaches the saved config."""
    saved = solve_example("blue_noise.yaml", "trot").config.optimizer
    assert (saved.name, saved.samples, saved.noise_exponent) == ("cem", 4, -1.0)


def test_a_solve_with_annealed_color_records_the_exponent_it_drew_with(tmp_path):
    """Each history row's exponent is -1 times that row's spread over init_std (no frozen knots here),
    and it reaches history.csv."""
    config = zoco.get_task("trot").default_config().updated(
        {"horizon": 40, "knots": 6, "threads": 1,
         "optimizer": {"samples": 8, "iterations": 3, "noise_exponent": -1.0, "anneal_color": True}})
    result = zoco.solve(config=config, progress=False, out=tmp_path / "a")
    betas = [row["noise_exponent"] for row in result.history]
    assert betas == pytest.approx([-min(1.0, row["mean_std"] / 0.15) for row in result.history], abs=1e-15)
    assert -1.0 < betas[0] < 0 and betas[-1] > betas[0]  # toward white as the spread shrinks
    assert "noise_exponent" in (tmp_path / "a" / "history.csv").read_text().splitlines()[0].split(",")


# ---- every optimizer through zoco --------------------------------------------------------------

OPTIMIZERS = ["cem", "mcem", "mppi", "cmaes"]


@pytest.mark.parametrize("name", OPTIMIZERS)
def test_every_optimizer_solves_refines_warm_starts_and_reruns_bit_for_bit(name, tmp_path):
    if name == "cmaes":
        pytest.importorskip("cma")
    small = ["-n", "8", "-k", "2", "--threads", "1", "--quiet", "--refine-samples", "4", "--refine-iterations", "2"]
    config = tmp_path / "c.yaml"
    config.write_text("horizon: 40\nknots: 6\nrefine: {free_knots: 2}\n")
    first = runner.invoke(app, ["solve", "trot", "--optimizer", name, "-c", str(config), *small,
                                "-o", str(tmp_path / "a")])
    assert first.exit_code == 0, first.output
    elites = {"cem": " elites=2", "mcem": " elites=1"}.get(name, "")  # the trot's floor of 16: a fifth of 8
    assert f"trot: {name} N=8 K=2{elites}, then refining the last 2 knots, N=4 K=2" in first.output
    metrics = load_result(tmp_path / "a").metrics
    assert metrics["optimizer"] == name and [p["samples"] for p in metrics["phases"]] == [8, 4]
    again = runner.invoke(app, ["solve", "trot", "-c", str(tmp_path / "a" / "config.yaml"), "--quiet",
                                "-o", str(tmp_path / "b")])
    assert again.exit_code == 0, again.output
    a, b = (np.load(tmp_path / d / "trajectory.npz") for d in "ab")
    np.testing.assert_array_equal(a["knots_normalized"], b["knots_normalized"])
    warm = runner.invoke(app, ["solve", "trot", "--optimizer", name, "-c", str(config), *small,
                               "--warm-start", str(tmp_path / "a"), "-o", str(tmp_path / "w")])
    assert warm.exit_code == 0, warm.output
    assert load_result(tmp_path / "w").metrics["final_cost"] <= metrics["final_cost"]  # its mean is a's best


def test_a_batch_over_the_optimizers_stores_each_one(tmp_path):
    pytest.importorskip("cma")
    spec = tmp_path / "spec.yaml"
    spec.write_text("task: trot\nbase: {horizon: 30, knots: 4, optimizer: {samples: 6, iterations: 1}}\n"
                    f"grid: {{optimizer.name: {OPTIMIZERS}}}\n")
    result = runner.invoke(app, ["batch", str(spec), "-o", str(tmp_path / "d.h5"), "--workers", "1", "--quiet"])
    assert result.exit_code == 0, result.output
    with Dataset(tmp_path / "d.h5") as dataset:
        assert sorted(job["optimizer"] for job in dataset.jobs()) == sorted(OPTIMIZERS)
        assert sorted(t.config["optimizer"]["name"] for t in dataset) == sorted(OPTIMIZERS)
