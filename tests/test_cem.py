import numpy as np
import pytest

from zoco.optimizers.cem import CEM, CEMConfig, Gaussian


def _cem(**settings):
    return CEM(CEMConfig(**settings))


def test_update_rule_mixes_elite_statistics_with_momentum():
    cem = _cem(samples=4, elite_fraction=0.5, beta_mean=0.75, beta_cov=0.5, min_std=0.0)
    dist = Gaussian(np.array([0.0]), np.array([1.0]))
    samples = np.array([[0.4], [-0.9], [0.8], [0.1]])
    costs = np.array([1.0, 5.0, 2.0, np.inf])
    new = cem.update(dist, samples, costs)
    # Elites: samples 0 and 2 (mean 0.6, variance 0.04).
    assert new.mean[0] == pytest.approx(0.75 * 0.6 + 0.25 * 0.0)
    assert new.var[0] == pytest.approx(0.5 * 0.04 + 0.5 * 1.0)
    assert cem.record(new) == {"mean_std": pytest.approx(np.sqrt(0.5 * 0.04 + 0.5))}


def test_min_std_floors_the_variance_and_all_infinite_costs_change_nothing():
    cem = _cem(samples=2, elite_fraction=0.5, beta_mean=1.0, beta_cov=1.0, min_std=0.1)
    dist = Gaussian(np.zeros(2), np.ones(2))
    new = cem.update(dist, np.array([[0.2, 0.3], [0.5, 0.5]]), np.array([0.0, 1.0]))
    np.testing.assert_allclose(new.var, [0.01, 0.01])
    same = cem.update(dist, np.ones((2, 2)), np.array([np.inf, np.nan]))
    assert same is dist


def test_frozen_knots_keep_their_mean_exactly_and_no_spread():
    cem = _cem(samples=3, elite_fraction=1.0, beta_mean=0.99, beta_cov=0.3, init_std=1.0, min_std=0.1, frozen_knots=1)
    dist = cem.init(np.array([[0.1, -0.7], [0.0, 0.0]]))
    assert dist.var.tolist() == [[0.0, 0.0], [1.0, 1.0]]
    samples = np.array([[[0.1, -0.7], [0.3, 0.6]], [[0.1, -0.7], [0.6, 0.9]], [[0.1, -0.7], [0.9, 0.3]]])
    new = cem.update(dist, samples, np.array([1.0, 2.0, 3.0]))
    assert new.mean[0].tolist() == [0.1, -0.7] and new.var[0].tolist() == [0.0, 0.0]
    np.testing.assert_allclose(new.mean[1], [0.99 * 0.6, 0.99 * 0.6])
    np.testing.assert_allclose(new.var[1], [0.3 * 0.06 + 0.7, 0.3 * 0.06 + 0.7])


def test_samples_are_clipped_and_include_the_mean():
    rng = np.random.default_rng(0)
    dist = Gaussian(np.full((3, 2), 0.9), np.full((3, 2), 1.0))
    z = _cem(include_mean=True).sample(dist, rng, out=np.empty((500, 3, 2)))
    assert z.shape == (500, 3, 2)
    assert z.min() >= -1 and z.max() <= 1
    np.testing.assert_array_equal(z[0], dist.mean)
    assert (z == 1.0).mean() > 0.3  # about half the draws exceed the box


def test_cem_converges_on_a_quadratic():
    rng = np.random.default_rng(1)
    target = np.array([0.3, -0.5, 0.1, 0.7])
    cem = _cem(samples=200, elite_fraction=0.1, beta_mean=0.9, beta_cov=0.5, min_std=0.0)
    dist = Gaussian(np.zeros(4), np.full(4, 0.25))
    z = np.empty((200, 4))
    for _ in range(60):
        cem.sample(dist, rng, out=z)
        dist = cem.update(dist, z, ((z - target) ** 2).sum(-1))
    np.testing.assert_allclose(dist.mean, target, atol=1e-3)
    assert np.sqrt(dist.var).max() < 1e-3


def test_a_cem_of_other_settings_is_refused():
    from zoco.optimizers.base import OptimizerConfig

    with pytest.raises(TypeError, match="CEM takes CEMConfig, got OptimizerConfig"):
        CEM(OptimizerConfig(name="cem"))
