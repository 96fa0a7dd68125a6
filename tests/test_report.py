"""The HTML report, the replay viewer and headless-browser checks of a tiny result directory."""

from __future__ import annotations

import base64
import json
import re
import shutil
import subprocess
import threading
import urllib.error
import urllib.request
from pathlib import Path

import pytest
from typer.testing import CliRunner

import zoco
from render_helpers import HORIZON, gl_or_skip, has_video_extra, png
from zoco.cli import app
from zoco.pictures import replay as replays
from zoco.pictures import report, video, viewer


def _references(page: str) -> list[str]:
    return re.findall(r"""(?:src|href)\s*=\s*["']([^"']*)["']""", page)


def test_report_is_self_contained(rendered_trot):
    out, summary = rendered_trot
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


def test_report_without_renders_says_what_is_missing(trot_result, tmp_path):
    out = tmp_path / "r"
    shutil.copytree(trot_result, out)
    page = report.write_report(out, render_missing=False).read_text()
    assert "snapshots.png is missing" in page and "No video.mp4" in page
    assert all(r.startswith("data:") for r in _references(page))


def test_viewer_server_is_local_and_serves_frames(trot_result):
    gl_or_skip()
    frames = viewer.render_frames(trot_result, video.RenderOptions(width=160, height=120, fps=10))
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
    gl_or_skip()
    cfg = tmp_path / "small.yaml"
    cfg.write_text("horizon: 40\nknots: 6\n")
    out = tmp_path / "run"
    runner = CliRunner()
    res = runner.invoke(app, ["solve", "trot", "-n", "16", "-k", "1", "--threads", "1", "-q", "-c", str(cfg),
                              "-o", str(out), "--render"])
    assert res.exit_code == 0, res.output
    assert (out / "snapshots.png").is_file() and (out / "convergence.png").is_file()
    assert (out / "video.mp4").is_file() == has_video_extra()
    res = runner.invoke(app, ["report", str(out), "--no-render"])
    assert res.exit_code == 0, res.output
    assert (out / "report.html").is_file()
    res = runner.invoke(app, ["render", str(tmp_path / "nothing")])
    assert res.exit_code == 2 and "not a result directory" in res.output


def test_native_viewer_needs_display(trot_result, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(RuntimeError, match="needs a display"):
        viewer.native(trot_result)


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
def test_browser_replay_renders_robot(trot_result, tmp_path):
    gl_or_skip()
    frames = viewer.render_frames(trot_result, video.RenderOptions(width=320, height=240, fps=10))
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
    image = png(shot)
    # The canvas (top left, below the heading) shows the robot: dark trunk, orange or dark feet, grey floor.
    canvas = image[70:300, 16:330]
    assert canvas.std() > 20
    assert (canvas.max(-1) < 60).sum() > 200, "the dark robot is drawn"


@pytest.mark.skipif(_chromium() is None, reason="Chromium is not installed (Debian: apt-get install chromium)")
def test_browser_report_opens_from_file(rendered_trot, tmp_path):
    out, _ = rendered_trot
    path = report.write_report(out, render_missing=False)
    shot = tmp_path / "report.png"
    proc = _browse(path.resolve().as_uri(), tmp_path, f"--screenshot={shot}")
    assert _console(proc) == []
    assert png(shot).std() > 20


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
