"""Rendering, video, report and browser replay of a tiny result directory."""

from __future__ import annotations

import base64
import json
import re
import shutil
import subprocess
import sys
import threading
import urllib.error
import urllib.request
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import zoco
from zoco.cli import app
from zoco.outputs.results import load_result
from zoco.pictures import gl, report, video, viewer
from zoco.pictures import replay as replays

HORIZON = 80  # 0.8 s at dt = 0.01


def _gl_or_skip() -> None:
    try:
        gl.choose_gl_backend()
    except gl.RenderingUnavailable as err:
        pytest.skip(f"no offscreen OpenGL here: {err}")


def _png(path: Path) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(path).convert("RGB"))


def _has_video_extra() -> bool:
    try:
        import imageio.v2  # noqa: F401
        import imageio_ffmpeg  # noqa: F401
    except ImportError:
        return False
    return True


@pytest.fixture(scope="module")
def solved(tmp_path_factory) -> Path:
    """A tiny trot result directory (no pictures rendered yet)."""
    out = tmp_path_factory.mktemp("result") / "trot"
    zoco.solve("trot", samples=16, iterations=2, threads=1, horizon=HORIZON, knots=8, out=out, progress=False)
    return out


@pytest.fixture(scope="module")
def rendered(solved, tmp_path_factory) -> tuple[Path, dict]:
    """A copy of `solved` with everything rendered (video only with the video extra)."""
    _gl_or_skip()
    out = tmp_path_factory.mktemp("rendered") / "trot"
    shutil.copytree(solved, out)
    return out, video.render_result(out, video.RenderOptions(width=320, height=240, fps=25, snapshots=4))


def test_frame_and_snapshot_times():
    t = replays.frame_times(2.0, 30.0)
    assert len(t) == 61 and t[0] == 0.0 and t[-1] == pytest.approx(2.0)
    assert len(replays.frame_times(0.8, 25.0)) == 21
    s = video.snapshot_times(2.0, 6)
    assert s[0] == 0.0 and s[-1] == 2.0 and len(s) == 6


def test_motion_interpolates_states_and_contacts(solved):
    result = load_result(solved)
    motion = replays.Motion(result)
    q, dt = result.traj["qpos"], result.dt
    assert result.duration == pytest.approx(HORIZON * dt)
    st = motion.state(10 * dt)
    np.testing.assert_allclose(st.qpos, q[10], atol=1e-9)
    np.testing.assert_array_equal(st.realized, result.traj["realized_patch"][10])
    np.testing.assert_array_equal(st.planned, result.traj["planned_patch"][10])
    mid = motion.state(10.5 * dt)
    np.testing.assert_allclose(mid.qpos[7:], 0.5 * (q[10, 7:] + q[11, 7:]), atol=1e-9)
    assert np.linalg.norm(mid.qpos[3:7]) == pytest.approx(1.0)
    end = motion.state(result.duration + 1.0)  # clamped to the last state
    np.testing.assert_allclose(end.qpos, q[-1], atol=1e-9)
    assert motion.lookat(0.0)[2] == pytest.approx(q[0, 2] - 0.08, abs=0.03)


def test_frames_show_robot_and_contact_highlight(solved):
    _gl_or_skip()
    result = load_result(solved)
    realized = result.traj["realized_patch"]
    k = int(np.flatnonzero((realized >= 0).any(1))[0])  # a step with a foot in contact
    with replays.Replay(result, 320, 240) as replay:
        frame = replay.frame(k * result.dt)
    assert frame.shape == (240, 320, 3) and frame.dtype == np.uint8
    assert frame.std() > 15
    scn = replay.renderer.scene
    colours = [tuple(np.round(scn.geoms[i].rgba, 3)) for i in range(scn.ngeom)]
    st = replays.Motion(result).state(k * result.dt)

    def count(rgba):
        return colours.count(tuple(np.round(np.float32(rgba), 3)))

    assert count(replays.CONTACT_RGBA) == (st.realized >= 0).sum() > 0
    assert count(replays.AIR_RGBA) == (st.realized < 0).sum()
    planned = st.planned >= 0
    assert count(replays.PLAN_MET_RGBA) == (planned & (st.realized == st.planned)).sum()
    assert count(replays.PLAN_MISSED_RGBA) == (planned & (st.realized != st.planned)).sum()
    background = (np.abs(frame.astype(int) - gl.BACKGROUND).sum(-1) == 0).mean()
    assert background < 0.5, "the floor should fill most of the frame"


def test_pngs_not_blank(rendered):
    out, summary = rendered
    assert {"convergence.png", "snapshots.png"} <= set(summary["files"])
    for name in ("convergence.png", "snapshots.png"):
        image = _png(out / name)
        assert image.std() > 20, name
    snaps = _png(out / "snapshots.png")
    assert snaps.shape[1] > 2.5 * snaps.shape[0], "snapshots are a horizontal strip"


@pytest.mark.skipif(not _has_video_extra(), reason="the video extra (imageio, imageio-ffmpeg) is not installed")
def test_video_frames_size_and_content(rendered):
    import imageio.v2 as imageio

    out, summary = rendered
    expected = len(replays.frame_times(HORIZON * 0.01, 25))
    assert summary["video"]["frames"] == expected
    assert summary["video"]["render_ms_per_frame"] > 0
    reader = imageio.get_reader(out / "video.mp4", format="FFMPEG")
    try:
        meta = reader.get_meta_data()
        frames = [np.asarray(f) for f in reader]
    finally:
        reader.close()
    assert meta["size"] == (320, 240)
    assert meta["fps"] == pytest.approx(25)
    assert len(frames) == expected
    assert all(f.shape == (240, 320, 3) for f in frames)
    assert min(f.std() for f in frames) > 15, "no blank frame"
    assert np.abs(frames[0].astype(int) - frames[-1].astype(int)).mean() > 1, "the robot moves"


def test_without_video_extra_pngs_still_written(solved, tmp_path, monkeypatch):
    _gl_or_skip()
    out = tmp_path / "r"
    shutil.copytree(solved, out)
    monkeypatch.setitem(sys.modules, "imageio", None)
    monkeypatch.setitem(sys.modules, "imageio.v2", None)
    summary = video.render_result(out, video.RenderOptions(width=160, height=120, snapshots=2))
    assert "zoco[video]" in summary["video_skipped"]
    assert not (out / "video.mp4").exists()
    assert (out / "snapshots.png").is_file() and (out / "convergence.png").is_file()


def test_gl_backend_choice_and_failure_message(monkeypatch):
    tried = []

    def fail(backend):
        tried.append(backend)
        return "cannot open display"

    monkeypatch.setattr(gl, "_chosen_backend", None)
    monkeypatch.setattr(gl, "_probe_backend", fail)
    monkeypatch.delenv("MUJOCO_GL", raising=False)
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(gl.RenderingUnavailable, match="libosmesa6") as err:
        gl.choose_gl_backend()
    assert tried == ["egl", "osmesa"] and "libegl1" in str(err.value)
    tried.clear()
    monkeypatch.setenv("MUJOCO_GL", "osmesa")
    monkeypatch.setattr(gl, "_probe_backend", lambda b: tried.append(b))
    assert gl.choose_gl_backend() == "osmesa" and tried == ["osmesa"]


def _references(page: str) -> list[str]:
    return re.findall(r"""(?:src|href)\s*=\s*["']([^"']*)["']""", page)


def test_report_is_self_contained(rendered):
    out, summary = rendered
    path = report.write_report(out, render_missing=False)
    page = path.read_text()
    refs = _references(page)
    assert refs, "the report embeds its pictures"
    for ref in refs:
        if ref.startswith("data:"):
            header, body = ref[5:].split(",", 1)
            mime = header.split(";")[0]
            payload = base64.b64decode(body) if header.endswith(";base64") else body.encode()
            if mime == "image/png":
                assert payload.startswith(b"\x89PNG")
            elif mime == "video/mp4":
                assert payload[4:8] == b"ftyp"
        else:
            assert (out / ref).is_file(), f"report.html references missing {ref}"
    pngs = [r for r in refs if r.startswith("data:image/png")]
    assert len(pngs) == 3  # contacts, convergence, snapshots
    assert ("data:video/mp4" in page) == ("video.mp4" in summary["files"])
    metrics = json.loads((out / "metrics.json").read_text())
    assert f"{metrics['mean_contact_error']:.3f}" in page
    missed = metrics["contact_error_kinds"]["missed"]
    assert f"<th>contact errors: missed</th><td>{missed}</td>" in page


def test_report_without_renders_says_what_is_missing(solved, tmp_path):
    out = tmp_path / "r"
    shutil.copytree(solved, out)
    page = report.write_report(out, render_missing=False).read_text()
    assert "snapshots.png is missing" in page and "No video.mp4" in page
    assert all(r.startswith("data:") for r in _references(page))


def test_viewer_server_is_local_and_serves_frames(solved):
    _gl_or_skip()
    frames = viewer.render_frames(solved, video.RenderOptions(width=160, height=120, fps=10))
    n = len(replays.frame_times(HORIZON * 0.01, 10))
    assert len(frames.jpegs) == n and len(frames.meta["planned"]) == n
    server = viewer.ReplayServer(frames, port=0)
    try:
        assert server.server_address[0] == "127.0.0.1"
        threading.Thread(target=server.serve_forever, daemon=True).start()
        page = urllib.request.urlopen(server.url, timeout=10).read().decode()
        assert "<canvas" in page and f"frames/{n - 1}.jpg" in page
        jpeg = urllib.request.urlopen(server.url + "frames/0.jpg", timeout=10).read()
        assert jpeg[:2] == b"\xff\xd8"
        with pytest.raises(urllib.error.HTTPError):
            urllib.request.urlopen(server.url + "config.yaml", timeout=10)
    finally:
        server.shutdown()
        server.server_close()


def test_cli_solve_render_and_report(tmp_path):
    _gl_or_skip()
    cfg = tmp_path / "small.yaml"
    cfg.write_text("horizon: 40\nknots: 6\n")
    out = tmp_path / "run"
    runner = CliRunner()
    res = runner.invoke(app, ["solve", "trot", "-n", "16", "-k", "1", "--threads", "1", "-q", "-c", str(cfg),
                              "-o", str(out), "--render"])
    assert res.exit_code == 0, res.output
    assert (out / "snapshots.png").is_file() and (out / "convergence.png").is_file()
    assert (out / "video.mp4").is_file() == _has_video_extra()
    res = runner.invoke(app, ["report", str(out), "--no-render"])
    assert res.exit_code == 0, res.output
    assert (out / "report.html").is_file()
    res = runner.invoke(app, ["render", str(tmp_path / "nothing")])
    assert res.exit_code == 2 and "not a result directory" in res.output


def test_native_viewer_needs_display(solved, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(RuntimeError, match="needs a display"):
        viewer.native(solved)


# --- Headless Chromium ------------------------------------------------------------------------------

def _chromium() -> str | None:
    return next((p for p in (shutil.which(n) for n in ("chromium", "chromium-browser", "google-chrome")) if p), None)


def _browse(url: str, tmp_path: Path, *args: str) -> subprocess.CompletedProcess:
    """Run headless Chromium on `url` with `args` (e.g. --dump-dom); console output goes to stderr."""
    profile = tmp_path / f"profile{len(list(tmp_path.glob('profile*')))}"
    cmd = [_chromium(), "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
           "--disable-component-update", "--disable-sync", "--no-first-run", f"--user-data-dir={profile}",
           "--enable-logging=stderr", "--v=0", "--window-size=900,900", "--hide-scrollbars",
           "--virtual-time-budget=10000", *args, url]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=180)


def _console(proc: subprocess.CompletedProcess) -> list[str]:
    return [line for line in proc.stderr.splitlines() if ":CONSOLE" in line]


@pytest.mark.skipif(_chromium() is None, reason="Chromium is not installed (Debian: apt-get install chromium)")
def test_browser_replay_renders_robot(solved, tmp_path):
    _gl_or_skip()
    frames = viewer.render_frames(solved, video.RenderOptions(width=320, height=240, fps=10))
    server = viewer.ReplayServer(frames, port=0)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    try:
        dom = _browse(server.url, tmp_path, "--dump-dom")
        shot = tmp_path / "view.png"
        screenshot = _browse(server.url, tmp_path, f"--screenshot={shot}")
    finally:
        server.shutdown()
        server.server_close()
    assert 'data-ready="1"' in dom.stdout, dom.stdout[-2000:]
    assert _console(dom) == [] and _console(screenshot) == []
    image = _png(shot)
    # The canvas (top left, below the heading) shows the robot: dark trunk, orange or dark feet, grey floor.
    canvas = image[70:300, 16:330]
    assert canvas.std() > 20
    assert (canvas.max(-1) < 60).sum() > 200, "the dark robot is drawn"


@pytest.mark.skipif(_chromium() is None, reason="Chromium is not installed (Debian: apt-get install chromium)")
def test_browser_report_opens_from_file(rendered, tmp_path):
    out, _ = rendered
    path = report.write_report(out, render_missing=False)
    shot = tmp_path / "report.png"
    proc = _browse(path.resolve().as_uri(), tmp_path, f"--screenshot={shot}")
    assert _console(proc) == []
    assert _png(shot).std() > 20


def test_report_settings_name_the_cost_options_and_the_refinement():
    config = zoco.get_task("gap").default_config().updated({"cost": {"rest_on_arrival": True},
                                                            "refine": {"free_knots": 6, "cost": {"position": 5.0}}})
    table = report._config_table(config, {})
    for label, value in (("cost norm", "l2"), ("base position weight", "20"), ("rest on arrival", "True"),
                         ("refinement",
                          "last 6 knots, N=256 K=100, init std 0.15, rest_on_arrival True, position 5.0")):
        assert f"<tr><th>{label}</th><td>{value}</td></tr>" in table
    plain = report._config_table(zoco.get_task("trot").default_config(), {})
    assert "<tr><th>refinement</th><td>none</td></tr>" in plain
