"""Cubic-spline controls: s knots per actuator interpolated to T steps by one linear map.

Knot k sits at step k (T - 1) / (s - 1), so the first and last knots are the controls of the
first and last steps. The interpolant is scipy's cubic spline with not-a-knot end conditions
(C2 everywhere, exact on cubics). Because the spline is linear in its knots, the whole
interpolation is a precomputed `(T, s)` matrix applied to every sample at once.
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import CubicSpline


def knot_steps(n_knots: int, horizon: int) -> np.ndarray:
    """Step index (float) of each knot, `(s,)`."""
    return np.linspace(0.0, horizon - 1, n_knots)


def interpolation_matrix(n_knots: int, horizon: int, steps: np.ndarray | None = None) -> np.ndarray:
    """`(T, s)` matrix B with controls = B @ knots for one actuator, evaluated at every step
    (or at the given fractional `steps`, `(M,)` -> `(M, s)`)."""
    if n_knots < 2:
        raise ValueError(f"need at least 2 knots, got {n_knots}")
    if n_knots > horizon:
        raise ValueError(f"need at most one knot per step: {n_knots} knots for {horizon} steps")
    bc = "not-a-knot" if n_knots >= 4 else "natural"
    spline = CubicSpline(knot_steps(n_knots, horizon), np.eye(n_knots), bc_type=bc, axis=0)
    return spline(np.arange(horizon) if steps is None else steps)


def interpolate(matrix: np.ndarray, knots: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """Controls from knots.

    Args:
        matrix: `(T, s)` from `interpolation_matrix`.
        knots: `(N, s, nu)`.
        out: optional `(N, T, nu)` output buffer.

    Returns:
        `(N, T, nu)` controls.
    """
    return np.matmul(matrix, knots, out=out)


class KnotControls:
    """Normalized knots -> servo targets.

    A normalized knot z in [-1, 1] maps affinely onto the actuator's permitted range [lo, hi]:
    u = lo + (z + 1) (hi - lo) / 2. Knots are interpolated in the normalized space first, and the
    interpolated controls are clipped to [-1, 1] (a cubic spline may overshoot its knots), so every
    control stays inside the permitted interval.

    Args:
        ctrl_range: `(nu, 2)` [lo, hi] per actuator.
        n_knots: s.
        horizon: T.
    """

    def __init__(self, ctrl_range: np.ndarray, n_knots: int, horizon: int):
        self.low = ctrl_range[:, 0].copy()
        self.half_span = 0.5 * (ctrl_range[:, 1] - ctrl_range[:, 0])
        self.matrix = interpolation_matrix(n_knots, horizon)
        self.n_knots = n_knots
        self.horizon = horizon
        self._pinv: np.ndarray | None = None  # (s, T), for `fit`

    def normalize(self, ctrl: np.ndarray) -> np.ndarray:
        """`(..., nu)` servo targets -> normalized values."""
        return (ctrl - self.low) / self.half_span - 1.0

    def fit(self, ctrl: np.ndarray) -> np.ndarray:
        """`(T, nu)` servo targets -> the normalized knots `(s, nu)` whose spline reproduces them best
        (least squares), clipped to [-1, 1]."""
        if self._pinv is None:
            self._pinv = np.linalg.pinv(self.matrix)
        return np.clip(self._pinv @ self.normalize(ctrl), -1.0, 1.0)

    def to_ctrl(self, knots: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """`(N, s, nu)` normalized knots -> `(N, T, nu)` servo targets (written to `out` if given)."""
        out = interpolate(self.matrix, knots, out=out)
        np.clip(out, -1.0, 1.0, out=out)
        out += 1.0
        out *= self.half_span
        out += self.low
        return out
