import math
import shutil
from pathlib import Path

import mujoco
import numpy as np
import pytest

import zoco
from render_helpers import HORIZON, gl_or_skip
from zoco import stance
from zoco.pictures import video
from zoco.robots import get_robot
from zoco.robots.go2_constants import FOOT_RADIUS, HOME_JOINTS
from zoco.scenes import build, flat_scene
from zoco.scenes.gap import DEFAULTS, gap_scene


@pytest.fixture(scope="session")
def go2():
    return get_robot("go2")


@pytest.fixture(scope="session")
def flat(go2):
    """The flat scene compiled with default options, and its settled stance."""
    compiled = build(flat_scene(), go2)
    return compiled, stance.settle(compiled)


@pytest.fixture(scope="session")
def gap_compiled(go2):
    """The gap scene with its default parameters, compiled."""
    return build(gap_scene(), go2)


@pytest.fixture(scope="session")
def front_feet_at_start_edge(gap_compiled):
    """`place(angle, compiled=gap_compiled)`: MjData of a gap scene with the robot in the pit facing
    `start` (yawed 180 degrees), both front foot spheres 1 mm into the start box around its top
    edge, `angle` (deg) from straight above the edge (90: against the pit-facing side, 10 cm below
    the top, under the walls); the rear feet in the air over the pit."""

    def forward(model, qpos):
        data = mujoco.MjData(model)
        data.qpos[:] = qpos
        mujoco.mj_forward(model, data)
        return data

    def place(angle, compiled=gap_compiled):
        model = compiled.model
        qpos = model.qpos0.copy()
        qpos[3:7] = (0, 0, 0, 1)
        qpos[7:] = HOME_JOINTS
        a = math.radians(angle)
        centre = np.array([math.sin(a), 0.0, math.cos(a)]) * (FOOT_RADIUS - 1e-3)
        centre[2] += DEFAULTS["start_height"] - (0.1 if angle == 90 else 0.0)
        front = compiled.robot.ee_positions(forward(model, qpos))[0]
        qpos[[0, 2]] += (centre - front)[[0, 2]]
        return forward(model, qpos)

    return place


EXAMPLE_CONFIGS = Path(__file__).parents[1] / "examples" / "configs"


@pytest.fixture
def solve_example(tmp_path):
    """`zoco solve TASK -c examples/configs/NAME` (None: on the task's defaults) at N 4, K 1 on one
    thread; the result read back."""
    from typer.testing import CliRunner

    from zoco.cli import app
    from zoco.outputs.results import load_result

    def solve(name: str | None, task: str):
        out = tmp_path / (Path(name).stem if name else task)  # one directory per run: a test may solve several
        config = ["-c", str(EXAMPLE_CONFIGS / name)] if name else []
        result = CliRunner().invoke(app, ["solve", task, *config, "-n", "4", "-k", "1", "--threads", "1",
                                          "-o", str(out), "-q"])
        assert result.exit_code == 0, result.output
        return load_result(out)

    return solve


@pytest.fixture(scope="session")
def trot_result(tmp_path_factory) -> Path:
    """A tiny trot result directory (no pictures rendered yet)."""
    out = tmp_path_factory.mktemp("result") / "trot"
    zoco.solve("trot", samples=16, iterations=2, threads=1, horizon=HORIZON, knots=8, out=out, progress=False)
    return out


@pytest.fixture(scope="session")
def rendered_trot(trot_result, tmp_path_factory) -> tuple[Path, dict]:
    """A copy of `trot_result` with everything rendered (video only with the video extra)."""
    gl_or_skip()
    out = tmp_path_factory.mktemp("rendered") / "trot"
    shutil.copytree(trot_result, out)
    return out, video.render_result(out, video.RenderOptions(width=320, height=240, fps=25, snapshots=4))
