"""Rendering and video of a tiny result directory (the `trot_result` and `rendered_trot` fixtures)."""

from __future__ import annotations

import shutil
import sys

import numpy as np
import pytest

from render_helpers import HORIZON, gl_or_skip, has_video_extra, png
from zoco.outputs.results import load_result
from zoco.pictures import gl, video
from zoco.pictures import replay as replays


def test_frame_and_snapshot_times():
    t = replays.frame_times(2.0, 30.0)
    assert len(t) == 61 and t[0] == 0.0 and t[-1] == pytest.approx(2.0)
    assert len(replays.frame_times(0.8, 25.0)) == 21
    s = video.snapshot_times(2.0, 6)
    assert s[0] == 0.0 and s[-1] == 2.0 and len(s) == 6


def test_motion_interpolates_states_and_contacts(trot_result):
    result = load_result(trot_result)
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


def test_frames_show_robot_and_contact_highlight(trot_result):
    gl_or_skip()
    result = load_result(trot_result)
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


def test_pngs_not_blank(rendered_trot):
    out, summary = rendered_trot
    assert {"convergence.png", "snapshots.png"} <= set(summary["files"])
    for name in ("convergence.png", "snapshots.png"):
        image = png(out / name)
        assert image.std() > 20, name
    snaps = png(out / "snapshots.png")
    assert snaps.shape[1] > 2.5 * snaps.shape[0], "snapshots are a horizontal strip"


@pytest.mark.skipif(not has_video_extra(), reason="the video extra (imageio, imageio-ffmpeg) is not installed")
def test_video_frames_size_and_content(rendered_trot):
    import imageio.v2 as imageio

    out, summary = rendered_trot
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


def test_without_video_extra_pngs_still_written(trot_result, tmp_path, monkeypatch):
    gl_or_skip()
    out = tmp_path / "r"
    shutil.copytree(trot_result, out)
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
