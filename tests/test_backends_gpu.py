"""The MJX and MuJoCo Warp rollout backends against the CPU backend, run on JAX's and Warp's CPU devices.

Compared under the model's default physics (implicitfast, pyramidal cone, 20 solver and 10
line-search iterations, tolerance 1e-8), from the settled stance, over T = 20 steps, N = 8:
MJX in x64 (its default on a CPU) must match C MuJoCo to 1e-9 in qpos; MuJoCo Warp computes in
float32 and must match to 1e-5. The controls saturate the +-24 N m servos, which is where MJX needed
zoco's implicitfast fix and where MuJoCo Warp was reported to drift (mujoco_warp issue 529).

Cost on a loaded 2-core machine: one MJX compilation (~20-40 s with the XLA flag below) shared by
every MJX test and the end-to-end solve, plus one (~15-25 s) in the N = 256 deadlock check's own
process; MuJoCo Warp's first kernel compilation ~50 s at -O0, then ~2 s from Warp's kernel cache.
"""

import dataclasses
import os
import subprocess
import sys

# Unoptimized XLA CPU code compiles about twice as fast; these tests roll out 8 x 21 steps.
os.environ.setdefault("XLA_FLAGS", "--xla_backend_optimization_level=0")

import mujoco
import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

import zoco
from zoco import solver
from zoco import stance as stances
from zoco.cli import app
from zoco.robots import go2_constants as go2
from zoco.rollout import create_backend, registry
from zoco.rollout.contacts import unpack_found
from zoco.scenes import build, flat_scene

N, T = 8, 20
SMALL = {"horizon": T, "knots": 4, "optimizer": {"samples": N, "iterations": 2}}


@pytest.fixture(scope="module", params=["paper", None], ids=["implicitfast", "euler"])
def problem(request):
    """The trot under the paper preset (implicitfast: zoco's own MJX step) and its defaults (Euler: MJX's)."""
    return zoco.build_problem(zoco.get_task("trot").default_config().updated({**SMALL, "preset": request.param}))


@pytest.fixture(scope="module")
def ctrl(problem):
    """Row 0 holds the stance, row 1 lifts the front-left foot, rows 2.. add noise that saturates the servos."""
    stance = problem.stance
    ctrl = np.broadcast_to(stance.ctrl, (N, T, len(stance.ctrl))).copy()
    ctrl[1, :, 1], ctrl[1, :, 2] = 1.6, -2.5
    ctrl[2:] += 0.3 * np.random.default_rng(0).standard_normal(ctrl[2:].shape)
    return ctrl


@pytest.fixture(scope="module")
def cpu(problem, ctrl):
    with create_backend("cpu", problem.compiled, problem.stance, T, threads=1) as backend:
        return backend.rollout(ctrl)


def _servo_torque(result, ctrl):
    """`(N, T - 1, nu)` torque the servos ask for (before the +-24 N m clamp) at states x_1..x_{T-1}."""
    return go2.KP * (ctrl[:, 1:] - result.qpos[:, :-1, 7:]) - go2.KD * result.qvel[:, :-1, 6:]


def test_controls_saturate_the_servos(cpu, ctrl):
    assert (np.abs(_servo_torque(cpu, ctrl)) > go2.TORQUE_LIMIT).any()


def _assert_contacts(result, cpu):
    np.testing.assert_array_equal(result.touching, cpu.touching)
    np.testing.assert_array_equal(result.robot_contacts, cpu.robot_contacts)
    assert result.touching[0].all()  # standing: every foot on the floor at every step
    lifted = result.touching[1, 5:, :, 0]
    assert not lifted[:, 0].any() and lifted[:, 1:3].all()  # FL in the air, FR and RL supporting


# --- MJX ---------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def mjx_backend(problem):
    pytest.importorskip("jax")
    pytest.importorskip("mujoco.mjx")
    with create_backend("mjx", problem.compiled, problem.stance, T) as backend:
        assert backend.x64 and backend.describe().startswith("mjx (cpu")
        backend.compile(N)
        yield backend


@pytest.fixture(scope="module")
def mjx_result(mjx_backend, ctrl):
    result = mjx_backend.rollout(ctrl)
    assert result.qpos.shape == (N, T, 19) and result.touching.shape == (N, T, 4, 1)
    return result


def _contact_scene():
    """The flat scene with whole-robot floor sensors, and a state with the trunk pushed into the floor."""
    compiled = build(dataclasses.replace(flat_scene(), robot_contact_patches=("floor",)), zoco.get_robot("go2"))
    data = stances.settle(compiled).data(compiled.model)
    data.qpos[2] -= 0.23
    mujoco.mj_forward(compiled.model, data)
    adr = np.concatenate([compiled.ee_sensor_adr.ravel(), compiled.robot_sensor_adr.ravel()])
    expected = data.sensordata[adr]
    assert expected[compiled.ee_sensor_adr.size:].sum() == 5  # four calves (their feet) and the trunk
    return compiled, data, expected


def _assert_reads_like_the_cpu_sensors(compiled, data, found):
    """A backend's `found (S,)` for `data` gives the touching and robot contacts the CPU sensors give."""
    touching, robot_contacts = unpack_found(compiled, np.asarray(found)[None, None])
    expected_touching, expected_robot = compiled.read_contacts(data.sensordata)
    np.testing.assert_array_equal(touching[0, 0], expected_touching)
    np.testing.assert_array_equal(robot_contacts[0, 0], expected_robot)


def test_mjx_contact_matching_counts_bodies_like_the_cpu_sensors():
    pytest.importorskip("jax")
    mjx = pytest.importorskip("mujoco.mjx")
    from zoco.rollout.mjx import _ContactSensors

    compiled, data, expected = _contact_scene()
    found = _ContactSensors.of(compiled).found(mjx.put_data(compiled.model, data))
    np.testing.assert_array_equal(np.asarray(found), expected)


@pytest.mark.parametrize("angle", [30, 60])
def test_mjx_contact_matching_checks_the_face_like_the_cpu_sensors(gap_compiled, front_feet_at_start_edge, angle):
    pytest.importorskip("jax")
    mjx = pytest.importorskip("mujoco.mjx")
    from zoco.rollout.mjx import _ContactSensors

    data = front_feet_at_start_edge(angle)
    found = _ContactSensors.of(gap_compiled).found(mjx.put_data(gap_compiled.model, data))
    _assert_reads_like_the_cpu_sensors(gap_compiled, data, found)
    assert np.asarray(found).sum() == (2 if angle == 30 else 0)


_BATCH_OF_256 = """
import numpy as np
import zoco
from zoco.rollout import create_backend
problem = zoco.build_problem(zoco.get_task("trot").default_config().updated({"horizon": 10, "knots": 4}))
ctrl = np.broadcast_to(problem.stance.ctrl, (256, 10, len(problem.stance.ctrl)))
with create_backend("mjx", problem.compiled, problem.stance, 10) as backend:
    assert backend.rollout(ctrl).touching.all()
"""


@pytest.mark.filterwarnings("ignore:os.fork:RuntimeWarning")  # fork + exec of a fresh interpreter
def test_mjx_batch_of_256_does_not_deadlock():
    """XLA's concurrency-optimized CPU scheduler parked every thread of this rollout for good at
    N >= 256 (T = 10 is enough); the backend turns it off. Own process: XLA reads its flags once."""
    pytest.importorskip("mujoco.mjx")
    env = {**os.environ, "XLA_FLAGS": "--xla_backend_optimization_level=0"}
    subprocess.run([sys.executable, "-c", _BATCH_OF_256], env=env, check=True, timeout=300)


# --- MuJoCo Warp -------------------------------------------------------------------------------

def _warp():
    """Skip without the [warp] extra; else Warp, compiling at -O0 (~50 s cold here instead of ~90 s)."""
    pytest.importorskip("mujoco_warp")
    import warp as wp

    wp.config.optimization_level = 0
    return wp


@pytest.fixture(scope="module")
def warp_backend(problem):
    _warp()
    with create_backend("warp", problem.compiled, problem.stance, T, device="cpu") as backend:
        yield backend


@pytest.fixture(scope="module")
def warp_result(warp_backend, ctrl):
    return warp_backend.rollout(ctrl)


def _warp_found(compiled, data):
    """`(S,)` the Warp backend's contact counts for `data`, on Warp's CPU device."""
    wp = _warp()
    import mujoco_warp as mjw

    from zoco.rollout import warp as backend

    with wp.ScopedDevice("cpu"):
        d = mjw.put_data(compiled.model, data)
        sensors = backend.sensor_arrays(compiled)
        found = wp.zeros((1, 1, sensors["obj_id"].shape[0]), dtype=int)
        wp.launch(backend._count_contacts, dim=d.contact.dist.shape[0], inputs=backend.count_inputs(0, d, sensors),
                  outputs=[found])
    return found.numpy()[0, 0]


def test_warp_contact_matching_counts_bodies_like_the_cpu_sensors():
    compiled, data, expected = _contact_scene()
    np.testing.assert_array_equal(_warp_found(compiled, data), expected)


@pytest.mark.parametrize("angle", [30, 60])
def test_warp_contact_matching_checks_the_face_like_the_cpu_sensors(gap_compiled, front_feet_at_start_edge, angle):
    data = front_feet_at_start_edge(angle)
    found = _warp_found(gap_compiled, data)
    _assert_reads_like_the_cpu_sensors(gap_compiled, data, found)
    assert found.sum() == (2 if angle == 30 else 0)


# --- both against the CPU backend, with saturated position servos ---------------------------------

@pytest.mark.parametrize("backend, cost_rtol", [("mjx", 1e-9), ("warp", 1e-4)])
@pytest.mark.parametrize("optimizer", ["cem", "mcem", "mppi", "cmaes"])
def test_every_optimizer_solves_on_the_backend_as_on_the_cpu(optimizer, backend, cost_rtol, request, problem):
    if optimizer == "cmaes":
        pytest.importorskip("cma")
    gpu_backend = request.getfixturevalue(f"{backend}_backend")
    config = problem.config.updated({"optimizer": {"name": optimizer, "samples": N, "iterations": 2}, "threads": 1})
    on_gpu, on_cpu = (solver.run(zoco.build_problem(config), b) for b in (gpu_backend, None))
    assert on_gpu.best.cost == pytest.approx(on_cpu.best.cost, rel=cost_rtol)
    if backend == "mjx":  # float64 like the CPU: the same samples win; Warp's float32 may pick another near tie
        np.testing.assert_array_equal(on_gpu.best.knots, on_cpu.best.knots)


@pytest.mark.parametrize("backend, qpos_atol, qvel_atol", [("mjx", 1e-9, 1e-7), ("warp", 1e-5, 1e-3)])
def test_states_match_cpu(backend, qpos_atol, qvel_atol, request, cpu):
    result = request.getfixturevalue(f"{backend}_result")
    assert not result.diverged.any()
    np.testing.assert_allclose(result.qpos, cpu.qpos, rtol=0, atol=qpos_atol)
    np.testing.assert_allclose(result.qvel, cpu.qvel, rtol=0, atol=qvel_atol)


@pytest.mark.parametrize("backend", ["mjx", "warp"])
def test_contacts_match_cpu_standing_and_with_a_lifted_foot(backend, request, cpu):
    _assert_contacts(request.getfixturevalue(f"{backend}_result"), cpu)


# --- the command line and 'auto' ---------------------------------------------------------------

@pytest.mark.parametrize("name, module", [("mjx", "mujoco.mjx"), ("warp", "mujoco_warp")])
def test_zoco_solve_runs_end_to_end_on_the_backend(name, module, tmp_path):
    if name == "warp":
        _warp()
    pytest.importorskip(module)
    config = tmp_path / "small.yaml"
    config.write_text(yaml.safe_dump(SMALL))
    out = tmp_path / "run"
    result = CliRunner().invoke(app, ["solve", "trot", "--backend", name, "-c", str(config), "-o", str(out), "-q"])
    assert result.exit_code == 0, result.output
    assert f"backend={name}" in result.output
    trajectory = np.load(out / "trajectory.npz")
    assert trajectory["qpos"].shape == (T + 1, 19) and np.isfinite(trajectory["qpos"]).all()


class _Probe:
    def __init__(self, gpu):
        self.gpu_available = self.cuda_available = lambda: gpu


@pytest.mark.parametrize("gpus, chosen", [({}, "cpu"), ({"warp"}, "warp"), ({"mjx", "warp"}, "mjx")])
def test_auto_prefers_a_gpu_backend_that_sees_a_gpu(monkeypatch, gpus, chosen):
    monkeypatch.setattr(registry, "_cuda_driver_present", lambda: True)
    monkeypatch.setattr(registry, "_backend_module", lambda name: _Probe(name in gpus))
    name, why = registry.resolve_backend("auto")
    assert name == chosen and why.startswith("auto:") and chosen in why


def test_auto_without_a_cuda_driver_is_cpu_and_imports_nothing(monkeypatch):
    monkeypatch.setattr(registry, "_cuda_driver_present", lambda: False)
    monkeypatch.setattr(registry, "_backend_module", lambda name: pytest.fail("imported a GPU backend"))
    assert registry.resolve_backend("auto")[0] == "cpu"


def test_a_missing_extra_is_a_clear_error(monkeypatch):
    def missing(module):
        raise ImportError(f"No module named {module!r}")

    monkeypatch.setattr(registry.importlib, "import_module", missing)
    with pytest.raises(ValueError, match=r"\[mjx\] extra"):
        registry.resolve_backend("mjx")
    with pytest.raises(ValueError, match="unknown rollout backend"):
        registry.resolve_backend("gpu")
