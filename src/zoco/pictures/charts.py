"""Charts of a result: planned vs realized contacts (the paper's Figures 1, 3, 4) and convergence.

Plain matplotlib (Agg, no display) on arrays: the result writers and the renderers both use them.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from zoco.files import replacing
from zoco.plan import NO_CONTACT, segments

_GREY_PLANNED = (0.82, 0.82, 0.82, 1.0)
_GREY_REALIZED = (0.25, 0.25, 0.25, 1.0)


def contact_chart(planned: np.ndarray, realized: np.ndarray, end_effectors, patch_names, patch_colors, dt: float,
                  path: Path, title: str = "") -> None:
    """Planned (thick, light) vs realized (thin, dark) contact bars per end-effector, as the paper's
    Figures 1, 3 and 4. With one patch the bars are grey; with several, coloured by patch.

    Args:
        planned, realized: `(T, n_ee)` patch index or -1.
        end_effectors: the row labels, `(n_ee,)`.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch as LegendPatch

    multi = len(patch_names) > 1
    fig, ax = plt.subplots(figsize=(8, 0.6 + 0.55 * len(end_effectors)), dpi=120)
    for row in range(len(end_effectors)):
        y = len(end_effectors) - 1 - row
        for values, height, alpha, grey in ((planned[:, row], 0.7, 0.45, _GREY_PLANNED),
                                            (realized[:, row], 0.22, 1.0, _GREY_REALIZED)):
            for patch, start, stop in segments(values):
                if patch == NO_CONTACT:
                    continue
                color = (*patch_colors[patch][:3], alpha) if multi else grey
                ax.broken_barh([(start * dt, (stop - start) * dt)], (y - height / 2, height), color=color, lw=0)
    ax.set_yticks(range(len(end_effectors)), list(reversed(end_effectors)))
    ax.set_xlim(0, planned.shape[0] * dt)
    ax.set_ylim(-0.6, len(end_effectors) - 0.4)
    ax.set_xlabel("time (s)")
    handles = ([LegendPatch(color=(*c[:3], 0.8), label=n) for n, c in zip(patch_names, patch_colors)] if multi
               else [LegendPatch(color=_GREY_PLANNED, label="planned"),
                     LegendPatch(color=_GREY_REALIZED, label="realized")])
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.28), ncol=len(handles), frameon=False)
    if title:
        ax.set_title(title)
    _save(fig, path)


def _series(per_plan: bool) -> tuple:
    """The convergence chart's lines: (cost column, contact-error column, label, style)."""
    if per_plan:
        return (("best_cost", "mean_contact_error", "each plan's best", "-"),)
    return (("iteration_best_cost", "iteration_mean_contact_error", "iteration best", ":"),
            ("best_cost", "mean_contact_error", "best so far", "-"))


def write_convergence(history: list[dict[str, float]], path: Path, title: str = "") -> None:
    """Cost (best so far and the iteration's best) and mean contact error per iteration; for a
    closed-loop run (`zoco mpc`, one row per plan, each plan its own problem), each plan's best."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    if not history:
        raise ValueError("history.csv is empty: no iterations to plot")
    per_plan = "replan_ms" in history[0]
    x_label = "plan" if per_plan else "iteration"
    it = np.array([r["iteration"] for r in history])
    fig, (ax_cost, ax_err) = plt.subplots(1, 2, figsize=(9, 3.4), dpi=120)
    marker = "o" if len(it) < 30 else None
    costs = []
    for cost_key, error_key, label, style in _series(per_plan):
        ax_cost.plot(it, [r[cost_key] for r in history], style, marker=marker, ms=3, label=label)
        costs += [r[cost_key] for r in history]
        if error_key in history[0]:
            ax_err.plot(it, [r[error_key] for r in history], style, marker=marker, ms=3, label=label)
    costs = np.array(costs)
    costs = costs[np.isfinite(costs)]
    if costs.size and costs.min() > 0 and costs.max() > 10 * costs.min():
        ax_cost.set_yscale("log")
    ax_cost.set(xlabel=x_label, ylabel="cost", title="cost")
    errors = [r.get(k, 0.0) for r in history for k in ("mean_contact_error", "iteration_mean_contact_error")]
    ax_err.set(xlabel=x_label, ylabel="mean contact error", title="mean contact error",
               ylim=(0, max(0.05, 1.25 * max(errors))))
    for ax in (ax_cost, ax_err):
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    if title:
        fig.suptitle(title)
    _save(fig, path)


def _save(fig, path: Path) -> None:
    """Write `fig` to `path` atomically (a reader never sees half a file) and free it."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    with replacing(path) as tmp:
        fig.savefig(tmp)
    plt.close(fig)
