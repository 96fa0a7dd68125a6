"""Results written whole or not at all, never overwritten silently; the batch lock and checksums;
escaping of user text; bounding the refinement; and a fuzz test of the loaders."""

import contextlib
import json
import os
import shutil

import h5py
import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

import zoco
from zoco.batch import parse_spec, run_batch
from zoco.batch.spec import parse_spec as parse
from zoco.cli import app
from zoco.config import read_config_file, validate
from zoco.errors import ConfigError, PlanError
from zoco.outputs import results
from zoco.pictures.viewer import player_html
from zoco.plan import ContactPlan
from zoco.robots.go2_constants import FEET
from zoco.robots.mjcf import load_robot_file

runner = CliRunner()
SMALL = ["-n", "4", "-k", "1", "--threads", "1", "--quiet"]


@pytest.fixture(scope="module")
def solved(tmp_path_factory):
    out = tmp_path_factory.mktemp("solved") / "run"
    result = runner.invoke(app, ["solve", "trot", *SMALL, "-o", str(out)])
    assert result.exit_code == 0, result.output
    return out


def test_a_result_is_written_whole_with_a_manifest(solved):
    manifest = json.loads((solved / "manifest.json").read_text())
    assert sorted(manifest["files"]) == sorted(results.RESULT_FILES)
    assert manifest["files"]["trajectory.npz"]["bytes"] == (solved / "trajectory.npz").stat().st_size
    assert not [p for p in solved.parent.iterdir() if p.name.startswith(".")]  # no staging folder left


def test_a_failed_write_leaves_no_result_and_the_old_one_intact(solved, tmp_path, monkeypatch):
    result = zoco.solve("pronk", samples=4, iterations=1, threads=1, progress=False)

    def half(result, out):
        (out / "config.yaml").write_text("task: pronk\n")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(results, "_write_files", half)
    with pytest.raises(OSError, match="No space left"):
        results.write_result(result, tmp_path / "new")
    assert not (tmp_path / "new").exists() and list(tmp_path.iterdir()) == []
    old = tmp_path / "old"
    shutil.copytree(solved, old)
    with pytest.raises(OSError):
        results.write_result(result, old, force=True)
    assert (old / "metrics.json").read_text() == (solved / "metrics.json").read_text()  # untouched


def test_force_replaces_a_result_whole_and_without_it_nothing_is_overwritten(solved, tmp_path):
    target = tmp_path / "run"
    shutil.copytree(solved, target)
    (target / "video.mp4").write_bytes(b"an old render")
    refused = runner.invoke(app, ["solve", "pronk", *SMALL, "-o", str(target)])
    assert refused.exit_code == 2 and "already holds a result; --force replaces it whole" in refused.output
    assert yaml.safe_load((target / "config.yaml").read_text())["task"] == "trot"
    forced = runner.invoke(app, ["solve", "pronk", *SMALL, "-o", str(target), "--force"])
    assert forced.exit_code == 0, forced.output
    assert yaml.safe_load((target / "config.yaml").read_text())["task"] == "pronk"
    assert not (target / "video.mp4").exists()  # the old result's renders went with it
    other = tmp_path / "notes"
    other.mkdir()
    (other / "mine.txt").write_text("keep")
    kept = runner.invoke(app, ["solve", "pronk", *SMALL, "-o", str(other), "--force"])
    assert kept.exit_code == 2 and "is a folder with other files in it" in kept.output


def test_a_changed_result_is_refused_by_what_reads_it(solved, tmp_path):
    changed = tmp_path / "changed"
    shutil.copytree(solved, changed)
    with np.load(changed / "trajectory.npz") as npz:
        arrays = dict(npz)
    arrays["qpos"][5, 2] += 1.0  # a valid file, with other numbers
    np.savez_compressed(changed / "trajectory.npz", **arrays)
    for command in (["render", str(changed), "--no-video"], ["report", str(changed), "--no-render"],
                    ["solve", "trot", *SMALL, "--warm-start", str(changed)]):
        result = runner.invoke(app, command)
        assert result.exit_code == 2 and "trajectory.npz does not match manifest.json" in result.output, command
    (changed / "manifest.json").unlink()
    result = runner.invoke(app, ["render", str(changed), "--no-video"])
    assert result.exit_code == 2 and "it has no manifest.json (results of zoco 0.1 have none" in result.output


def test_the_batch_lock_holds_through_a_link_and_damaged_trajectories_rerun(tmp_path):
    base = {"horizon": 10, "knots": 4, "optimizer": {"samples": 4, "iterations": 1}}
    spec = parse_spec({"task": "trot", "base": base, "grid": {"seed": [0, 1]}})
    data = tmp_path / "ds.h5"
    run_batch(spec, data, workers=1, threads=1)
    (tmp_path / "alias.h5").symlink_to(data)
    from zoco.batch.run import _lock, parts_dir

    parts = parts_dir(data.resolve())  # as a batch writing through the real path holds it
    parts.mkdir()
    lock = _lock(parts, data)
    try:
        with pytest.raises(RuntimeError, match="another zoco batch is writing"):
            run_batch(spec, tmp_path / "alias.h5", workers=1, threads=1)
    finally:
        os.close(lock)
        parts.rmdir()
    with h5py.File(data, "r+") as f:  # damage one stored array in place: same shape, other bytes
        job = sorted(f["trajectories"])[0]
        dataset = f["trajectories"][job]["qpos"]
        offset = dataset.id.get_offset() if dataset.chunks is None else dataset.id.get_chunk_info(0).byte_offset
    with data.open("r+b") as raw:
        raw.seek(offset + 8)
        raw.write(b"\xff" * 8)
    report = run_batch(spec, data, workers=1, threads=1)
    assert report.done == 1 and report.skipped == 1
    assert any("failed their checksums and rerun" in note and job in note for note in report.notes)


def test_user_text_is_printed_literally_and_json_in_pages_cannot_close_a_script(tmp_path):
    out = tmp_path / "runs" / "[trial]"
    result = runner.invoke(app, ["solve", "trot", *SMALL, "-o", str(out)])
    assert result.exit_code == 0 and f"results in {out}" in result.output
    page = player_html({"width": 4, "height": 4, "note": "</script><!--<script>&"}, ["a.jpg"])
    data = page[page.index('type="application/json">') + 24:page.index("</script>", page.index("application/json"))]
    assert "<" not in data and ">" not in data and "&" not in data
    assert json.loads(data)["meta"]["note"] == "</script><!--<script>&"


def test_the_refinement_is_announced_and_bounded_from_the_command_line(tmp_path):
    full = runner.invoke(app, ["solve", "gap", "-n", "4", "-k", "1", "--refine-samples", "4", "--refine-iterations",
                               "2", "--quiet", "-o", str(tmp_path / "a")])
    assert full.exit_code == 0, full.output
    assert "then refining the last 6 knots, N=4 K=2" in full.output.splitlines()[0]
    assert json.loads((tmp_path / "a" / "metrics.json").read_text())["iterations"] == 3
    none = runner.invoke(app, ["solve", "gap", "-n", "4", "-k", "1", "--no-refine", "--quiet", "-o",
                               str(tmp_path / "b")])
    assert none.exit_code == 0 and "refining" not in none.output
    assert json.loads((tmp_path / "b" / "metrics.json").read_text())["iterations"] == 1


def test_an_internal_error_is_one_line_and_debug_shows_the_traceback(monkeypatch):
    from zoco.cli import solve

    monkeypatch.setattr(solve, "_problem", lambda *a: {}["missing"])
    plain = runner.invoke(app, ["solve", "trot", "--quiet"])
    assert plain.exit_code == 2
    assert plain.output == "error: internal error, KeyError: 'missing' (rerun with --debug for the traceback, and " \
                           "please report it)\n"
    debug = runner.invoke(app, ["--debug", "solve", "trot", "--quiet"])
    assert isinstance(debug.exception, KeyError)



@pytest.mark.parametrize("argv, message", [(["solve", "trot", "--bogus"], "No such option: --bogus"),
                                           (["solve"], "Missing argument 'task'"),
                                           (["solve", "trot", "-n", "many"], "Invalid value for '--samples'")])
def test_a_usage_error_is_the_command_lines_own_message_not_an_internal_error(argv, message):
    result = runner.invoke(app, argv)
    assert result.exit_code == 2
    assert message in result.output
    assert "internal error" not in result.output

# ---- fuzzing the loaders ------------------------------------------------------------------------------
scalars = st.none() | st.booleans() | st.integers(-10**12, 10**12) | st.floats() | st.text(max_size=8)
values = st.recursive(scalars, lambda inner: st.lists(inner, max_size=4)
                      | st.dictionaries(st.text(max_size=8), inner, max_size=4), max_leaves=12)
fields = st.sampled_from(["horizon", "knots", "seed", "v_des", "gait", "plan_file", "cost", "optimizer", "cem",
                          "model", "refine", "robot", "scene_params", "threads", "backend", "patches", "feet", "dt",
                          "task", "base", "grid", "name", "mjcf", "end_effectors", "home", "servo", "collision"])
documents = st.dictionaries(fields, values, max_size=5) | values
OWN = (ConfigError, PlanError)


def _write(tmp_path, name, document):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(document) if not isinstance(document, str) else document)
    return path


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(document=documents)
def test_loaders_raise_nothing_but_zocos_own_errors(tmp_path, document):
    config = zoco.get_task("trot").default_config()
    loaders = [
        lambda: config.updated(read_config_file(_write(tmp_path, "c.yaml", document))),
        lambda: validate(document, "config"),
        lambda: ContactPlan.load(_write(tmp_path, "p.yaml", document), FEET),
        lambda: parse(document),
        lambda: load_robot_file(_write(tmp_path, f"r{abs(hash(repr(document)))}.yaml", document)),
    ]
    for load in loaders:
        with contextlib.suppress(*OWN):
            load()


PLAN = {"horizon": 10, "dt": 0.01, "patches": ["floor"],
        "feet": {f: [{"start": 0, "stop": 4, "patch": "floor"}, {"start": 4, "stop": 10, "contact": False}]
                 for f in FEET}}
CONFIG = {"horizon": 10, "knots": 4, "optimizer": {"samples": 4, "iterations": 1, "elite_fraction": 0.5},
          "cost": {"height": 5.0, "lin_vel": [5.0, 1.0, 1.0]}, "gait": {"period": 0.5, "duty": 0.6,
                                                                        "offsets": [0, 0.5, 0.5, 0]}}
SPEC = {"task": "trot", "base": {"horizon": 10, "optimizer": {"samples": 4}},
        "grid": {"seed": {"range": [0, 2]}, "gait": ["trot", {"preset": "pronk", "duty": 0.5}]}}


def _paths(document, prefix=()):
    """Every place in a nested document: (path, value) pairs."""
    yield prefix, document
    items = (document.items() if isinstance(document, dict) else enumerate(document) if isinstance(document, list)
             else ())
    for key, value in items:
        yield from _paths(value, (*prefix, key))


def _mutant(document, path, value):
    """A copy of `document` with the value at `path` replaced (or the document itself, for the root)."""
    if not path:
        return value
    copy = json.loads(json.dumps(document))
    node = copy
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    return copy


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(which=st.integers(0, 2), place=st.integers(0, 10**6), value=values)
def test_valid_files_with_one_value_changed_give_zocos_own_errors_only(tmp_path, which, place, value):
    document = (PLAN, CONFIG, SPEC)[which]
    places = list(_paths(document))
    mutant = _mutant(document, places[place % len(places)][0], value)
    config = zoco.get_task("trot").default_config()
    load = (lambda: ContactPlan.load(_write(tmp_path, "p.yaml", mutant), FEET),
            lambda: config.updated(read_config_file(_write(tmp_path, "c.yaml", mutant))),
            lambda: parse(mutant))[which]
    with contextlib.suppress(*OWN):
        load()
