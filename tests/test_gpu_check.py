"""benchmarks/gpu_check.py at its smallest on the CPU: every part but the pytest one.

N = 8 and T = 20, the shapes of tests/test_backends_gpu.py's MJX fixture: its one compilation is
shared when both files run in one session (alone, the MJX test compiles once: ~40 s here, loaded).
"""

import importlib.util
import json
import os
import sys
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "gpu_check.py"
TINY = ["--small", "--samples", "8", "--sweep", "8", "--trot-samples", "8", "--threads", "1",
        "--parts", "iteration", "equivalence", "scaling", "trot"]


@pytest.fixture(scope="module")
def gpu_check():
    sys.path.insert(0, str(SCRIPT.parent))  # as when it runs as a script: its report module beside it
    spec = importlib.util.spec_from_file_location("gpu_check", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up while the file executes
    spec.loader.exec_module(module)
    yield module
    del sys.modules[spec.name]
    sys.path.remove(str(SCRIPT.parent))


def _run(gpu_check, monkeypatch, out: Path, *backends: str) -> dict:
    # main() sets these two for the process: set them here so that the test undoes it.
    monkeypatch.setenv("XLA_FLAGS", os.environ.get("XLA_FLAGS", ""))
    monkeypatch.setenv("XLA_PYTHON_CLIENT_PREALLOCATE", os.environ.get("XLA_PYTHON_CLIENT_PREALLOCATE", "false"))
    gpu_check.main([str(out), *TINY, "--backends", *backends])
    data = json.loads((out / "gpu_check.json").read_text())
    assert set(data) >= {"small", "sizes", "machine", "backends", "parts", "wall_s"}
    assert data["small"] and data["sizes"]["samples"] == 8 and data["sizes"]["horizon"] == 20
    assert set(data["parts"]) == {"iteration", "equivalence", "scaling", "trot"}
    for row in data["parts"]["iteration"]["rows"]:
        assert row["samples"] == 8 and row["iterations"] == 2
        assert 0 < row["stepping_ms"] <= row["ms"] and row["rollouts_s"] > 0 and row["compile_s"] >= 0
    return data


def test_without_a_gpu_backend_the_gpu_parts_are_reported_not_crashed(gpu_check, monkeypatch, tmp_path):
    data = _run(gpu_check, monkeypatch, tmp_path, "cpu", "nosuch")
    assert data["backends"] == {"cpu": "installed", "nosuch": data["backends"]["nosuch"]}
    assert data["backends"]["nosuch"].startswith("skipped: unknown rollout backend")
    parts = data["parts"]
    assert [row["backend"] for row in parts["iteration"]["rows"]] == ["cpu"]
    assert parts["equivalence"]["rows"] == [] and parts["scaling"]["rows"] == []
    assert parts["trot"]["status"] == "skipped: no GPU backend installed"
    table = (tmp_path / "gpu_check.md").read_text()
    assert "## iteration: ok" in table and "| cpu (1 threads) | 8 |" in table and "nosuch: skipped" in table


def test_mjx_check_writes_sane_json_and_markdown(gpu_check, monkeypatch, tmp_path):
    pytest.importorskip("jax")
    pytest.importorskip("mujoco.mjx")
    parts = _run(gpu_check, monkeypatch, tmp_path, "cpu", "mjx")["parts"]
    assert all(part["status"] == "ok" for part in parts.values()), parts
    (equivalent,) = parts["equivalence"]["rows"]
    assert equivalent["backend"] == "mjx" and equivalent["within"] and equivalent["contacts_equal"]
    assert equivalent["max_dqpos"] < 1e-9 and equivalent["tolerances"] == [1e-9, 1e-7]
    mjx = next(row for row in parts["iteration"]["rows"] if row["backend"] == "mjx")
    assert mjx["device"].startswith("mjx (cpu") and mjx["peak_device_mib"] is None  # no allocator stats on a CPU
    assert [row["samples"] for row in parts["scaling"]["rows"]] == [8]
    assert "fewer than two sizes" in parts["scaling"]["growth"]["mjx"]
    trot = parts["trot"]
    assert trot["backend"] == "mjx" and trot["iterations_done"] == 2 and not trot["comparable"]
    assert 0 <= trot["mean_contact_error"] <= 1
    # MJX in x64 reproduces the CPU backend, so its best trajectory replays with the same contacts.
    assert trot["cpu_replay_mean_contact_error"] == trot["mean_contact_error"]
    assert trot["cpu_reference"]["mean_contact_error"] == 0.00125
    assert "## trot: ok" in (tmp_path / "gpu_check.md").read_text()


def test_growth_names_where_the_time_turns_linear(gpu_check):
    rows = [{"samples": n, "ms": ms} for n, ms in ((256, 10.0), (1024, 12.0), (4096, 40.0), (16384, 160.0))]
    assert gpu_check.growth("mjx", rows).startswith("mjx: sub-linear up to N=4096")
    assert "still sub-linear" in gpu_check.growth("mjx", rows[:3])
