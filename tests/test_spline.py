import numpy as np
import pytest

from zoco.spline import KnotControls, interpolate, interpolation_matrix, knot_steps


def test_spline_passes_through_its_knots():
    steps = knot_steps(20, 200)
    assert steps[0] == 0 and steps[-1] == 199
    np.testing.assert_allclose(interpolation_matrix(20, 200, steps), np.eye(20), atol=1e-12)


def test_spline_reproduces_a_cubic_exactly():
    poly = np.polynomial.Polynomial([0.3, -0.02, 4e-4, -1.5e-6])
    knots = poly(knot_steps(20, 200))
    controls = interpolation_matrix(20, 200) @ knots
    np.testing.assert_allclose(controls, poly(np.arange(200)), atol=1e-9)


def test_spline_is_c2_at_interior_knots():
    rng = np.random.default_rng(3)
    knots = rng.normal(size=20)
    h = 1e-3
    for k in knot_steps(20, 200)[1:-1]:
        left = interpolation_matrix(20, 200, np.array([k - 2 * h, k - h, k])) @ knots
        right = interpolation_matrix(20, 200, np.array([k, k + h, k + 2 * h])) @ knots
        d1_left, d1_right = (left[2] - left[1]) / h, (right[1] - right[0]) / h
        d2_left = (left[2] - 2 * left[1] + left[0]) / h**2
        d2_right = (right[2] - 2 * right[1] + right[0]) / h**2
        assert d1_left == pytest.approx(d1_right, abs=1e-2)
        assert d2_left == pytest.approx(d2_right, abs=2e-2 * max(1.0, abs(d2_left)))


def test_interpolate_batches_samples_and_actuators():
    rng = np.random.default_rng(0)
    knots = rng.normal(size=(5, 20, 12))
    matrix = interpolation_matrix(20, 200)
    out = interpolate(matrix, knots)
    assert out.shape == (5, 200, 12)
    np.testing.assert_allclose(out[3, :, 7], matrix @ knots[3, :, 7])


def test_knot_controls_map_the_normalized_box_onto_the_ctrl_range():
    ctrl_range = np.array([[-1.0, 1.0], [0.0, 4.0]])
    controls = KnotControls(ctrl_range, 4, 10)
    low = controls.to_ctrl(np.full((1, 4, 2), -1.0))
    high = controls.to_ctrl(np.full((1, 4, 2), 1.0))
    np.testing.assert_allclose(low[0], np.broadcast_to(ctrl_range[:, 0], (10, 2)), atol=1e-12)
    np.testing.assert_allclose(high[0], np.broadcast_to(ctrl_range[:, 1], (10, 2)), atol=1e-12)
    np.testing.assert_allclose(controls.normalize(np.array([0.5, 3.0])), [0.5, 0.5])
    # Alternating extreme knots make the cubic overshoot; controls are still clipped into range.
    zigzag = np.array([-1.0, 1.0, -1.0, 1.0])[None, :, None].repeat(2, axis=2)
    ctrl = controls.to_ctrl(zigzag)
    assert (ctrl >= ctrl_range[:, 0] - 1e-12).all() and (ctrl <= ctrl_range[:, 1] + 1e-12).all()


def test_invalid_knot_counts_are_rejected():
    with pytest.raises(ValueError, match="at least 2"):
        interpolation_matrix(1, 10)
    with pytest.raises(ValueError, match="at most one knot per step"):
        interpolation_matrix(11, 10)


def test_fit_recovers_the_knots_of_a_spline_and_clips_to_the_range():
    ctrl_range = np.array([[-1.0, 1.0], [0.0, 2.0]])
    controls = KnotControls(ctrl_range, 5, 40)
    knots = np.random.default_rng(0).uniform(-0.5, 0.5, (5, 2))
    np.testing.assert_allclose(controls.fit(controls.to_ctrl(knots[None])[0]), knots, atol=1e-12)
    assert controls.fit(np.full((40, 2), 5.0)).max() == 1.0  # beyond the range: the knots' bound
