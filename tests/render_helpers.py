"""Helpers of the rendering and report tests (`test_render.py`, `test_report.py`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from zoco.pictures import gl

HORIZON = 80  # 0.8 s at dt = 0.01


def gl_or_skip() -> None:
    try:
        gl.choose_gl_backend()
    except gl.RenderingUnavailable as err:
        pytest.skip(f"no offscreen OpenGL here: {err}")


def png(path: Path) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(path).convert("RGB"))


def has_video_extra() -> bool:
    try:
        import imageio.v2  # noqa: F401
        import imageio_ffmpeg  # noqa: F401
    except ImportError:
        return False
    return True
