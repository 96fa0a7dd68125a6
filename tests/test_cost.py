import numpy as np
import pytest

from zoco.config import CostConfig
from zoco.cost import (
    TERMS,
    CostBreakdown,
    Reference,
    contact_mismatch,
    desired_motion,
    evaluate,
    orientation_error,
    realized_patch,
)
from zoco.plan import ContactPlan
from zoco.robots.go2_constants import FEET

NU = 12


def _reference(T=2, rest_from=None):
    """v_des (0.5, 0, 0) from p_0 (1, 2, 0.3) over 2 s of T steps."""
    start = np.array([1.0, 2.0, 0.3])
    velocity, path = desired_motion(start, np.array([0.5, 0.0, 0.0]), T, 2.0, rest_from)
    return Reference(height=0.3, joints=np.full(NU, 0.5), ctrl=np.full(NU, 0.4), velocity=velocity, path=path)


def _state(T=2):
    """One sample, T steps: base at z = 0.4, rotated 0.2 rad about z, joints 0.7, known velocities."""
    qpos = np.zeros((1, T, 7 + NU))
    qpos[..., 0:3] = (1.5, 2.0, 0.4)
    qpos[..., 3:7] = (np.cos(0.1), 0.0, 0.0, np.sin(0.1))
    qpos[..., 7:] = 0.7
    qvel = np.zeros((1, T, 6 + NU))
    qvel[..., 0:3] = (1.0, 2.0, 0.0)
    qvel[..., 3:6] = (0.0, 0.0, 3.0)
    qvel[..., 6:] = 1.0
    ctrl = np.full((1, T, NU), 0.6)
    return qpos, qvel, ctrl


def test_each_cost_term_on_a_hand_computed_state():
    qpos, qvel, ctrl = _state()
    plan = ContactPlan(np.array([[0, 0, -1, -1], [0, -1, -1, 0]]), ("floor",), end_effectors=FEET)
    touching = np.zeros((1, 2, 4, 1), bool)
    touching[0, 0, [0, 2], 0] = True   # step 0: FL right, FR missing, RL wrong (swing), RR right
    touching[0, 1, [0, 3], 0] = True   # step 1: all right
    forbidden = np.array([[2, 1]])
    weights = CostConfig(forbidden=0.5, running_scale=2.0)
    c = evaluate(qpos, qvel, ctrl, touching, forbidden, np.array([False]), plan, _reference(), weights)
    got = c.as_dict(0)
    T, run = 2, 2.0
    expected = {
        "height": run * 5 * T * 0.1**2,
        "orientation": run * 10 * T * 0.2**2,
        "joints": run * 5 * T * NU * 0.2**2,
        "lin_vel": run * T * (5 * 0.5**2 + 1 * 2.0**2),
        "ang_vel": run * 1 * T * 9.0,
        "joint_vel": run * 1e-2 * T * NU * 1.0,
        "ctrl": run * 1e-2 * T * NU * 0.2**2,
        # goal = start + v_des * duration = (2, 2, 0.3); p_T = (1.5, 2, 0.4)
        "terminal_position": 200 * (0.5**2 + 0.1**2),
        "terminal_orientation": 20 * 0.2**2,
        "terminal_joints": 10 * NU * 0.2**2,
        "contact": 7.5 * 2,
        "forbidden": 0.5 * 3,
        "position": 0.0,  # not in Table II: off by default
    }
    assert list(got) == list(TERMS)
    for name, value in expected.items():
        assert got[name] == pytest.approx(value, rel=1e-9), name
    assert c.contact_errors[0] == 2
    assert c.total[0] == pytest.approx(sum(expected.values()))


def test_l2_norm_terms_on_the_hand_computed_state():
    qpos, qvel, ctrl = _state()
    plan = ContactPlan(np.array([[0, 0, -1, -1], [0, -1, -1, 0]]), ("floor",), end_effectors=FEET)
    touching = np.zeros((1, 2, 4, 1), bool)
    weights = CostConfig(norm="l2", running_scale=2.0)
    got = evaluate(qpos, qvel, ctrl, touching, np.zeros((1, 2)), np.array([False]), plan, _reference(),
                   weights).as_dict(0)
    T, run, r12 = 2, 2.0, np.sqrt(NU)
    expected = {
        "height": run * 5 * T * 0.1,
        "orientation": run * 10 * T * 0.2,
        "joints": run * 5 * T * 0.2 * r12,
        "lin_vel": run * T * np.hypot(5 * 0.5, 1 * 2.0),  # |diag(5, 1, 1) (v - v_des)|
        "ang_vel": run * 1 * T * 3.0,
        "joint_vel": run * 1e-2 * T * r12,
        "ctrl": run * 1e-2 * T * 0.2 * r12,
        "terminal_position": 200 * np.hypot(0.5, 0.1),
        "terminal_orientation": 20 * 0.2,
        "terminal_joints": 10 * 0.2 * r12,
    }
    for name, value in expected.items():
        assert got[name] == pytest.approx(value, rel=1e-9), name


def test_running_position_term_tracks_the_straight_path_to_the_goal():
    """Reference path p_0 + v_des t dt: (1.5, 2, 0.3) at t = 1 and (2, 2, 0.3) at t = 2 against the
    base held at (1.5, 2, 0.4)."""
    qpos, qvel, ctrl = _state()
    plan = ContactPlan(np.zeros((2, 4), int), ("floor",), end_effectors=FEET)
    touching = np.ones((1, 2, 4, 1), bool)
    for norm, expected in (("squared", 0.1**2 + 0.5**2 + 0.1**2), ("l2", 0.1 + np.hypot(0.5, 0.1))):
        weights = CostConfig(position=3.0, running_scale=2.0, norm=norm)
        got = evaluate(qpos, qvel, ctrl, touching, np.zeros((1, 2)), np.array([False]), plan, _reference(),
                       weights).as_dict(0)
        assert got["position"] == pytest.approx(2.0 * 3.0 * expected, rel=1e-12), norm


def test_desired_motion_rests_from_the_given_step_and_keeps_the_goal():
    start, v_des = np.array([1.0, 2.0, 0.3]), np.array([0.5, 0.0, 0.0])
    velocity, path = desired_motion(start, v_des, 4, 2.0)  # dt 0.5
    np.testing.assert_array_equal(velocity, np.tile(v_des, (4, 1)))
    np.testing.assert_array_equal(path[:, 0], [1.25, 1.5, 1.75, 2.0])
    velocity, path = desired_motion(start, v_des, 4, 2.0, rest_from=2)  # 0.5 * 4 / 2 in rows 0, 1
    np.testing.assert_array_equal(velocity[:, 0], [1.0, 1.0, 0.0, 0.0])
    np.testing.assert_array_equal(path, [[1.5, 2.0, 0.3], [2.0, 2.0, 0.3], [2.0, 2.0, 0.3], [2.0, 2.0, 0.3]])
    assert not velocity[:, 1:].any()
    for bad in (0, 5):
        with pytest.raises(ValueError, match="rest_from must be a step in 1..4"):
            desired_motion(start, v_des, 4, 2.0, rest_from=bad)


def test_velocity_position_and_terminal_terms_under_a_reference_that_rests():
    """Rest from row 1 of 2 (dt 1 s): desired velocity (1, 0, 0) then 0, path x 2 then 2, the goal
    (2, 2, 0.3) as without rest; the state moves at (1, 2, 0) held at (1.5, 2, 0.4)."""
    qpos, qvel, ctrl = _state()
    plan = ContactPlan(np.zeros((2, 4), int), ("floor",), end_effectors=FEET)
    touching = np.ones((1, 2, 4, 1), bool)
    weights = CostConfig(position=3.0, running_scale=2.0)
    got = evaluate(qpos, qvel, ctrl, touching, np.zeros((1, 2)), np.array([False]), plan,
                   _reference(rest_from=1), weights).as_dict(0)
    assert got["lin_vel"] == pytest.approx(2.0 * ((5 * 0**2 + 2.0**2) + (5 * 1.0**2 + 2.0**2)), rel=1e-12)
    assert got["position"] == pytest.approx(2.0 * 3.0 * 2 * (0.5**2 + 0.1**2), rel=1e-12)
    assert got["terminal_position"] == pytest.approx(200 * (0.5**2 + 0.1**2), rel=1e-12)


def test_diverged_samples_cost_infinity():
    qpos, qvel, ctrl = _state()
    qpos = np.concatenate([qpos, qpos])
    qvel = np.concatenate([qvel, qvel])
    ctrl = np.concatenate([ctrl, ctrl])
    qpos[1, 1, 0] = np.nan
    plan = ContactPlan(np.zeros((2, 4), int), ("floor",), end_effectors=FEET)
    c = evaluate(qpos, qvel, ctrl, np.ones((2, 2, 4, 1), bool), np.zeros((2, 2)), np.array([True, False]), plan,
                 _reference(), CostConfig())
    assert np.isinf(c.total).all()


def test_blocks_of_samples_cost_exactly_what_the_whole_batch_costs():
    """The solver scores blocks of samples on parallel threads and concatenates them."""
    rng = np.random.default_rng(0)
    n, T = 7, 5
    qpos, qvel = rng.standard_normal((n, T, 7 + NU)), rng.standard_normal((n, T, 6 + NU))
    ctrl, touching = rng.standard_normal((n, T, NU)), rng.random((n, T, 4, 1)) < 0.5
    forbidden, diverged = rng.integers(0, 3, (n, T)), np.arange(n) == 4
    plan = ContactPlan(rng.integers(-1, 1, (T, 4)), ("floor",), end_effectors=FEET)

    def cost(b):
        return evaluate(qpos[b], qvel[b], ctrl[b], touching[b], forbidden[b], diverged[b], plan, _reference(T),
                        CostConfig())

    whole = cost(slice(0, n))
    parts = CostBreakdown.concatenate([cost(slice(0, 3)), cost(slice(3, 4)), cost(slice(4, n))])
    for field in ("terms", "total", "contact_errors", "mismatch"):
        np.testing.assert_array_equal(getattr(parts, field), getattr(whole, field))
    assert np.isinf(whole.total[4]) and np.isfinite(whole.total[:4]).all()


def test_contact_mismatch_uses_the_planned_patch():
    plan = ContactPlan(np.array([[1, 0, -1, -1]]), ("floor", "wall"), end_effectors=FEET)
    touching = np.zeros((1, 1, 4, 2), bool)
    touching[0, 0, 0, 0] = True    # FL planned on wall, touches floor: wrong
    touching[0, 0, 1, 0] = True    # FR planned on floor, touches floor: right
    touching[0, 0, 3, 1] = True    # RR planned swing, touches wall: wrong
    np.testing.assert_array_equal(contact_mismatch(touching, plan)[0, 0], [True, False, False, True])
    np.testing.assert_array_equal(realized_patch(touching)[0, 0], [0, 0, -1, 1])


def test_orientation_error_is_the_geodesic_angle():
    half = 0.35
    quats = np.array([[1.0, 0, 0, 0], [np.cos(half), np.sin(half), 0, 0], [-np.cos(half), 0, -np.sin(half), 0]])
    np.testing.assert_allclose(orientation_error(quats), [0.0, 0.7, 0.7], atol=1e-7)


def test_the_velocity_tracking_example_config_adds_the_path_term_and_reprices_joints_and_contacts(solve_example):
    """examples/configs/velocity_tracking.yaml, as docs/optimizers.md runs it: the task's defaults
    with the running path term on, the joints' pull weaker and each contact mismatch dearer."""
    result = solve_example("velocity_tracking.yaml", "trot")
    cost, default = result.config.cost, CostConfig()
    assert (cost.position, cost.joints, cost.contact) == (100.0, 1.0, 30.0)
    assert cost.model_dump(exclude={"position", "joints", "contact"}) == default.model_dump(
        exclude={"position", "joints", "contact"})
    terms = result.metrics["cost_terms"]
    assert terms["position"] > 0
    assert result.metrics["contact_errors"] > 0 and terms["contact"] == 30.0 * result.metrics["contact_errors"]
    assert result.config.optimizer.noise_exponent == -1  # the trot's own defaults underneath, not Table I
