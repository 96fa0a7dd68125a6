import mujoco
import numpy as np
import pytest

from zoco.robots.go2_constants import FEET, FOOT_RADIUS, HOME_JOINTS
from zoco.rollout import create_backend
from zoco.settings import ModelConfig


def _hold(stance, steps, n=1):
    return np.broadcast_to(stance.ctrl, (n, steps, len(stance.ctrl))).copy()


def test_settled_stance_is_at_rest_with_feet_on_the_floor(flat):
    compiled, stance = flat
    assert stance.residual_speed < 0.02
    assert 0.25 < stance.height < 0.3
    np.testing.assert_allclose(stance.joints, HOME_JOINTS, atol=0.05)
    data = stance.data(compiled.model)
    mujoco.mj_forward(compiled.model, data)
    touching = {(data.contact[i].geom1, data.contact[i].geom2) for i in range(data.ncon)}
    floor = compiled.patch_geoms[0]
    assert all((floor, foot) in touching or (foot, floor) in touching for foot in compiled.robot.ee_ids)
    assert data.ncon == 4  # only the feet touch: no calf or trunk contact


def test_resting_feet_are_detected_on_floor_and_a_lifted_foot_on_none(flat):
    compiled, stance = flat
    steps = 40
    ctrl = _hold(stance, steps, n=2)
    # Sample 1 folds the front-left leg: thigh forward and calf tucked lift the foot off the floor.
    ctrl[1, :, 1] = 1.6
    ctrl[1, :, 2] = -2.5
    with create_backend("cpu", compiled, stance, steps, threads=1) as backend:
        result = backend.rollout(ctrl)
    assert result.touching.shape == (2, steps, 4, 1)
    assert not result.diverged.any()
    assert result.touching[0, :, :, 0].all()
    lifted = result.touching[1, 5:30, :, 0]
    assert not lifted[:, 0].any()
    data = mujoco.MjData(compiled.model)
    # Cross-check the sensors against the foot's height from forward kinematics.
    data.qpos[:] = result.qpos[1, 20]
    mujoco.mj_kinematics(compiled.model, data)
    assert compiled.robot.ee_positions(data)[0, 2] - FOOT_RADIUS > 0.01
    assert lifted[:, 1:3].all()  # FR and RL keep supporting the robot


def test_rollout_rows_are_the_states_after_each_control(flat):
    compiled, stance = flat
    ctrl = _hold(stance, 5)
    with create_backend("cpu", compiled, stance, 5, threads=1) as backend:
        result = backend.rollout(ctrl)
    model = compiled.model
    data = stance.data(model)
    for t in range(5):
        data.ctrl[:] = ctrl[0, t]
        mujoco.mj_step(model, data)
        np.testing.assert_array_equal(result.qpos[0, t], data.qpos)


def test_an_unstable_rollout_is_flagged_not_raised(flat):
    compiled, stance = flat
    model = compiled.model
    timestep = model.opt.timestep
    ctrl = _hold(stance, 30, n=2)
    ctrl[1] = np.where(np.arange(30)[:, None] % 2, 3.0, -2.5)  # bang-bang targets
    try:
        model.opt.timestep = 0.2  # far beyond what the servos tolerate
        with create_backend("cpu", compiled, stance, 30, threads=1) as backend:
            result = backend.rollout(ctrl)
    finally:
        model.opt.timestep = timestep
    assert result.diverged[1]


def test_drawing_shapes_change_no_physics(flat, go2):
    from zoco import stance as stances
    from zoco.scenes import build, flat_scene

    compiled, stance = flat
    drawn = build(flat_scene(), go2, visual=True)
    assert drawn.model.ngeom > compiled.model.ngeom
    drawn_stance = stances.settle(drawn)
    np.testing.assert_array_equal(drawn_stance.state, stance.state)
    ctrl = _hold(stance, 20)
    ctrl[0, :, 2] -= 0.4
    # Island discovery, disabled in zoco's models, would not change the solution either.
    drawn.model.opt.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_ISLAND)
    with create_backend("cpu", compiled, stance, 20, threads=1) as lean, \
            create_backend("cpu", drawn, drawn_stance, 20, threads=1) as full:
        np.testing.assert_array_equal(lean.rollout(ctrl).qpos, full.rollout(ctrl).qpos)


def test_explicit_contact_pairs_change_no_contacts(flat, go2, monkeypatch):
    """zoco collides robot geoms with patches through explicit pairs; MuJoCo's own contype /
    conaffinity filtering (with the pairs left out) gives the same contacts: bit-identical
    trajectories on the flat floor, the same up to round-off on the gap's boxes."""
    from zoco import stance as stances
    from zoco.scenes import compile as scene_compile
    from zoco.scenes import flat_scene
    from zoco.scenes.gap import PATCHES, gap_scene

    compiled, stance = flat
    assert compiled.model.npair == 5  # four feet and the trunk, on the floor
    assert not compiled.model.geom_contype.any() and not compiled.model.geom_conaffinity.any()
    paired_gap = scene_compile.build(gap_scene(), go2)
    assert paired_gap.model.npair == 5 * len(PATCHES)
    monkeypatch.setattr(scene_compile, "_collide_by_pairs", lambda spec, dampratio: None)
    filtered, filtered_gap = scene_compile.build(flat_scene(), go2), scene_compile.build(gap_scene(), go2)
    assert filtered.model.npair == 0 and filtered.model.geom_contype.any()
    rng = np.random.default_rng(0)
    for paired, unpaired, atol in ((compiled, filtered, 0.0), (paired_gap, filtered_gap, 1e-9)):
        paired_stance = stance if paired is compiled else stances.settle(paired)
        unpaired_stance = stances.settle(unpaired)
        np.testing.assert_array_equal(paired_stance.state, unpaired_stance.state)
        ctrl = _hold(paired_stance, 60, n=8) + 0.3 * rng.standard_normal((8, 60, paired.model.nu))
        with create_backend("cpu", paired, paired_stance, 60, threads=1) as a, \
                create_backend("cpu", unpaired, unpaired_stance, 60, threads=1) as b:
            with_pairs, without = a.rollout(ctrl), b.rollout(ctrl)
        np.testing.assert_allclose(with_pairs.qpos, without.qpos, rtol=0, atol=atol)
        np.testing.assert_array_equal(with_pairs.touching, without.touching)
        np.testing.assert_array_equal(with_pairs.robot_contacts, without.robot_contacts)
        assert with_pairs.touching.any() and not with_pairs.touching.all()


_MIRRORED_LEGS = [FEET.index(leg[0] + {"L": "R", "R": "L"}[leg[1]]) for leg in FEET]
"""For each leg in `FEET` order, the index of its left-right twin."""


def _mirror_joints(x):
    """`(..., 12)` joint values of the left-right mirrored robot: legs swapped, hip abduction negated."""
    return x.reshape(*x.shape[:-1], 4, 3)[..., _MIRRORED_LEGS, :].reshape(x.shape) * np.tile([-1.0, 1.0, 1.0], 4)


def _mirror_qpos(qpos):
    """`(..., 19)` states of the mirrored robot: y negated, the rotation reflected, joints mirrored."""
    return np.concatenate([qpos[..., :3] * [1, -1, 1], qpos[..., 3:7] * [1, -1, 1, -1],
                           _mirror_joints(qpos[..., 7:])], axis=-1)


def test_mirrored_controls_give_the_mirrored_motion(flat, gap_compiled):
    """The model and the scenes are left-right symmetric: the mirror image of the controls (random
    steps around the stance) moves the robot in the mirror image of its motion, with mirrored
    contacts (on the gap, `wall_left` for `wall_right`). The settled stance is symmetric to ~1e-6
    and the motions agree to ~2e-5; a 1 mm shift of one thigh's centre of mass makes them differ by
    2.5e-4."""
    from zoco import stance as stances

    rng = np.random.default_rng(3)
    for compiled, stance in (flat, (gap_compiled, stances.settle(gap_compiled))):
        np.testing.assert_allclose(_mirror_joints(stance.ctrl), stance.ctrl, atol=1e-5)
        ctrl = _hold(stance, 120) + 0.1 * np.repeat(rng.standard_normal((1, 12, 12)), 10, axis=1)
        with create_backend("cpu", compiled, stance, 120, threads=1) as backend:
            result = backend.rollout(np.concatenate([ctrl, _mirror_joints(ctrl)]))
        qpos, mirrored = result.qpos
        assert np.ptp(qpos[:, 1]) > 0.01  # it sways sideways, not only within its plane of symmetry
        np.testing.assert_allclose(_mirror_qpos(mirrored), qpos, rtol=0, atol=1e-4)
        names = list(compiled.patch_names)
        swapped = [names.index({"wall_left": "wall_right", "wall_right": "wall_left"}.get(n, n)) for n in names]
        touching, mirrored_touching = result.touching
        np.testing.assert_array_equal(mirrored_touching[:, _MIRRORED_LEGS][..., swapped], touching)
        assert not touching.all()  # a foot lifts


def _steps_off_after_a_drop(go2, model_config):
    """Dropped 5 cm from its settled stance with its servos holding it, the (step, foot) pairs the
    Go2's feet are off the floor after all four first touch it, within 0.6 s; the compiled scene
    and the settled stance beside it."""
    import dataclasses

    from zoco import stance as stances
    from zoco.scenes import flat_scene
    from zoco.scenes.compile import build

    compiled = build(flat_scene(), go2, model_config)
    stance = stances.settle(compiled)
    state = stance.state.copy()
    state[1 + 2] += 0.05  # the base's height in the full physics state (time first)
    steps = round(0.6 / model_config.timestep)
    with create_backend("cpu", compiled, dataclasses.replace(stance, state=state), steps, threads=1) as backend:
        touching = backend.rollout(_hold(stance, steps)).touching[0].any(axis=-1)  # (T, feet)
    landed = touching.all(axis=1).argmax()
    assert 0 < landed < round(0.2 / model_config.timestep)
    return int((~touching[landed:]).sum()), compiled, stance


def test_contact_dampratio_damps_the_feet_rebound_after_a_drop(go2):
    """Dropped 5 cm with its servos holding the stance, the Go2's feet bounce off the floor after
    they land at MuJoCo's default damping ratio and stay down at `model.contact_dampratio` 3."""
    off_after_landing = {}
    for dampratio in (None, 3.0):
        config = ModelConfig(contact_dampratio=dampratio)
        off_after_landing[dampratio], compiled, _ = _steps_off_after_a_drop(go2, config)
        np.testing.assert_array_equal(compiled.model.pair_solref, [[0.02, dampratio or 1.0]] * 5)
    assert off_after_landing == {None: 4, 3.0: 0}


def test_a_finer_timestep_stops_the_rebound_at_the_floors_own_stiffness(go2):
    """The same drop at MuJoCo's contact parameters: the feet leave the floor after landing for 4
    steps of 10 ms, 2 of 5 ms and none of 2.5 ms; standing, they are within their 1 mm margin at each."""
    off_after_landing = {}
    for timestep in (0.01, 0.005, 0.0025):
        off_after_landing[timestep], compiled, stance = _steps_off_after_a_drop(go2, ModelConfig(timestep=timestep))
        data = stance.data(compiled.model)
        mujoco.mj_forward(compiled.model, data)
        assert data.ncon == 4 and np.all(np.abs(data.contact.dist) < 1e-3)
    assert off_after_landing == {0.01: 4, 0.005: 2, 0.0025: 0}


def test_at_5_ms_eulers_explicit_servo_damping_stops_the_rebound_that_implicitfast_leaves(go2):
    """The same drop under MuJoCo's Euler integrator (the servos' Kd explicit, implicit under zoco's
    default implicitfast): the feet leave the floor after landing for 4 steps of 10 ms, as under
    implicitfast, and for none of 5 ms, where implicitfast leaves 2; standing, they are where they are."""
    off_after_landing = {}
    for timestep in (0.01, 0.005):
        off_after_landing[timestep], compiled, stance = _steps_off_after_a_drop(
            go2, ModelConfig(timestep=timestep, integrator="euler"))
        assert compiled.model.opt.integrator == mujoco.mjtIntegrator.mjINT_EULER
        data = stance.data(compiled.model)
        mujoco.mj_forward(compiled.model, data)
        assert data.ncon == 4 and np.all(np.abs(data.contact.dist) < 1e-3)
    assert off_after_landing == {0.01: 4, 0.005: 0}


def test_contact_dampratio_softens_the_floor_the_stance_sinks_into_it(go2):
    """MuJoCo keeps a contact's damping (2 / (d_width timeconst)) and divides its stiffness by the
    damping ratio squared: at 1 the settled Go2 stands within its feet's margin above the floor,
    at 3 (a ninth of the stiffness) its feet sink about 5 mm into it, at 5 (a 25th) about 16 mm."""
    from zoco import stance as stances
    from zoco.scenes import flat_scene
    from zoco.scenes.compile import build
    depth_mm = {}
    for dampratio in (None, 3.0, 5.0):
        compiled = build(flat_scene(), go2, ModelConfig(contact_dampratio=dampratio))
        data = stances.settle(compiled).data(compiled.model)
        mujoco.mj_forward(compiled.model, data)
        assert data.ncon == 4  # the four feet, nothing else
        depth_mm[dampratio] = -1000 * data.contact.dist
    assert np.all((depth_mm[None] < 0) & (depth_mm[None] > -1))  # above the floor, within the 1 mm margin
    assert np.all((depth_mm[3.0] > 4.5) & (depth_mm[3.0] < 6))
    assert np.all((depth_mm[5.0] > 14) & (depth_mm[5.0] < 18))


def test_the_damped_contacts_example_config_solves_with_damped_contacts(solve_example):
    """examples/configs/damped_contacts.yaml, as docs/optimizers.md runs it, reaches the saved config."""
    saved = solve_example("damped_contacts.yaml", "pronk").config
    assert saved.model.contact_dampratio == 3.0 and saved.optimizer.init_std == 0.3
    assert (saved.optimizer.name, saved.optimizer.samples) == ("cem", 4)


def test_the_fine_timestep_example_config_simulates_the_gaits_two_seconds_in_5_ms_steps(solve_example):
    """examples/configs/fine_timestep.yaml, as docs/optimizers.md runs it: the model steps 5 ms, 400 times."""
    result = solve_example("fine_timestep.yaml", "bound")
    assert result.problem.model.opt.timestep == 0.005
    assert result.traj["qpos"].shape[0] == 401 and result.traj["ctrl"].shape[0] == 400
    assert result.traj["time"][-1] == pytest.approx(2.0, abs=1e-9)
    assert (result.config.optimizer.name, result.config.optimizer.samples, result.config.knots) == ("cem", 4, 20)


def test_the_pronk_fine_timestep_example_config_runs_momentum_cem_over_30_knots_at_5_ms(solve_example):
    """examples/configs/pronk_fine_timestep.yaml, as docs/optimizers.md runs it at the paper's budget."""
    result = solve_example("pronk_fine_timestep.yaml", "pronk")
    assert result.problem.model.opt.timestep == 0.005
    assert result.traj["qpos"].shape[0] == 401 and result.traj["ctrl"].shape[0] == 400
    assert result.traj["knots"].shape == (30, 12)
    optimizer = result.config.optimizer
    assert (optimizer.name, optimizer.samples, optimizer.init_std, optimizer.momentum) == ("mcem", 4, 0.3, 0.6)


def test_the_pronk_euler_example_config_is_the_pronk_setting_with_blue_noise_under_mujocos_euler_integrator(
        solve_example):
    """examples/configs/pronk_euler.yaml, as docs/optimizers.md runs it at a quarter of the paper's budget."""
    result = solve_example("pronk_euler.yaml", "pronk")
    model = result.problem.model
    assert (model.opt.timestep, model.opt.integrator) == (0.005, mujoco.mjtIntegrator.mjINT_EULER)
    assert result.traj["ctrl"].shape[0] == 400 and result.traj["knots"].shape == (30, 12)
    optimizer = result.config.optimizer
    assert (optimizer.name, optimizer.init_std, optimizer.momentum, optimizer.noise_exponent) == ("mcem", 0.3, 0.6, -1)


def test_the_narrow_pronk_euler_example_config_is_pronk_euler_with_init_std_0_2(solve_example):
    """examples/configs/pronk_euler_narrow.yaml, as docs/optimizers.md runs it at every budget: the
    setting of pronk_euler.yaml (which carries the paper preset) but for a first spread of 0.2; the
    pronk's default earlier on 2026-12-24."""
    narrow = solve_example("pronk_euler_narrow.yaml", "pronk").config
    euler = solve_example("pronk_euler.yaml", "pronk").config
    assert (narrow.optimizer.init_std, euler.optimizer.init_std, euler.preset) == (0.2, 0.3, "paper")
    differ = {"preset": True, "plan_file": True, "optimizer": {"init_std"}}
    assert narrow.model_dump(exclude=differ) == euler.model_dump(exclude=differ)


def test_the_half_blue_pronk_example_config_is_the_narrow_one_with_beta_minus_0_5(solve_example):
    """examples/configs/pronk_half_blue.yaml: pronk_euler_narrow.yaml with the knots' noise at
    -0.5 instead of -1; the pronk's default in a later session of 2026-12-24."""
    half_blue = solve_example("pronk_half_blue.yaml", "pronk").config
    narrow = solve_example("pronk_euler_narrow.yaml", "pronk").config
    assert (half_blue.optimizer.noise_exponent, narrow.optimizer.noise_exponent) == (-0.5, -1.0)
    differ = {"plan_file": True, "optimizer": {"noise_exponent"}}
    assert half_blue.model_dump(exclude=differ) == narrow.model_dump(exclude=differ)


def test_the_25_knot_pronk_example_config_is_the_half_blue_one_with_25_knots_and_26_elites(solve_example):
    """examples/configs/pronk_25_knots.yaml: pronk_half_blue.yaml with 25 knots and at least 26
    elites, the pronk's default before it mirrored."""
    knots_25 = solve_example("pronk_25_knots.yaml", "pronk").config
    half_blue = solve_example("pronk_half_blue.yaml", "pronk").config
    assert (knots_25.knots, knots_25.optimizer.min_elites, knots_25.mirror) == (25, 26, False)
    assert (half_blue.knots, half_blue.optimizer.min_elites, half_blue.mirror) == (30, 1, False)
    differ = {"plan_file": True, "knots": True, "optimizer": {"min_elites"}}
    assert knots_25.model_dump(exclude=differ) == half_blue.model_dump(exclude=differ)


def test_the_mirrored_pronk_example_config_is_the_25_knot_one_mirrored_and_the_default(solve_example):
    """examples/configs/pronk_mirrored.yaml: pronk_25_knots.yaml with mirrored controls, and the
    pronk's defaults (`zoco.tasks.gaits.PRONK_TUNED`) bit for bit."""
    mirrored = solve_example("pronk_mirrored.yaml", "pronk")
    knots_25 = solve_example("pronk_25_knots.yaml", "pronk").config
    assert mirrored.config.mirror and not knots_25.mirror
    differ = {"plan_file": True, "mirror": True}
    assert mirrored.config.model_dump(exclude=differ) == knots_25.model_dump(exclude=differ)
    default = solve_example(None, "pronk")
    assert default.config.model_dump(exclude={"plan_file"}) == mirrored.config.model_dump(exclude={"plan_file"})
    np.testing.assert_array_equal(default.traj["qpos"], mirrored.traj["qpos"])


def test_the_momentum_065_pronk_example_config_is_the_25_knot_one_at_momentum_0_65(solve_example):
    """examples/configs/pronk_momentum_065.yaml: the pronk's default before it mirrored
    (pronk_25_knots.yaml) with momentum 0.65 instead of 0.6, as docs/optimizers.md runs it at 51.2k."""
    steeper = solve_example("pronk_momentum_065.yaml", "pronk").config
    knots_25 = solve_example("pronk_25_knots.yaml", "pronk").config
    assert (steeper.optimizer.momentum, knots_25.optimizer.momentum) == (0.65, 0.6)
    differ = {"plan_file": True, "optimizer": {"momentum"}}
    assert steeper.model_dump(exclude=differ) == knots_25.model_dump(exclude=differ)
