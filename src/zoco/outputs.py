"""Result directories, the progress display and the contact chart.

A result directory holds:

- ``config.yaml``: the exact resolved config (``zoco solve TASK --config`` on it reproduces the run);
- ``plan.yaml``: the contact plan;
- ``trajectory.npz``: arrays of the best trajectory (see `SolveResult.trajectory`);
- ``metrics.json``: summary numbers (see `zoco.metrics`);
- ``history.csv``: one row per iteration;
- ``contacts.png``: planned vs realized contacts per foot.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from zoco.config import SolveConfig
from zoco.metrics import summarize
from zoco.plan import NO_CONTACT, segments
from zoco.robot import FEET

if TYPE_CHECKING:
    from zoco.solver import SolveResult

_GREY_PLANNED = (0.82, 0.82, 0.82, 1.0)
_GREY_REALIZED = (0.25, 0.25, 0.25, 1.0)


def write_result(result: "SolveResult", out: Path) -> dict:
    """Write every output of `result` into `out` (created if needed); returns the metrics."""
    out.mkdir(parents=True, exist_ok=True)
    problem = result.problem
    # The plan saved beside it, not the file it came from (which may move, or be the installed
    # package's): config.yaml re-runs from wherever the result directory goes.
    saved = result.config if result.config.plan_file is None else result.config.updated({"plan_file": "plan.yaml"})
    saved.save(out / "config.yaml")
    problem.plan.save(out / "plan.yaml")
    traj = result.trajectory()
    np.savez_compressed(out / "trajectory.npz", **traj)
    summary = summarize(result)
    (out / "metrics.json").write_text(json.dumps(summary, indent=2))
    write_history(result.history, out / "history.csv")
    contact_chart(traj["planned_patch"], traj["realized_patch"], problem.compiled.patch_names,
                  [p.rgba for p in problem.compiled.scene.patches], problem.model.opt.timestep,
                  out / "contacts.png", title=f"{result.config.task}: mean contact error "
                                                f"{summary['mean_contact_error']:.3f}")
    return summary


def write_history(history: list[dict[str, float]], path: Path) -> None:
    if not history:
        path.write_text("")
        return
    with path.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(history[0]))
        writer.writeheader()
        writer.writerows(history)


def contact_chart(planned: np.ndarray, realized: np.ndarray, patch_names, patch_colors, dt: float,
                  path: Path, title: str = "") -> None:
    """Planned (thick, light) vs realized (thin, dark) contact bars per foot, as the paper's
    Figures 1, 3 and 4. With one patch the bars are grey; with several, coloured by patch.

    Args:
        planned, realized: `(T, n_ee)` patch index or -1.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch as LegendPatch

    multi = len(patch_names) > 1
    fig, ax = plt.subplots(figsize=(8, 0.6 + 0.55 * len(FEET)), dpi=120)
    for row, foot in enumerate(FEET):
        y = len(FEET) - 1 - row
        for values, height, alpha, grey in ((planned[:, row], 0.7, 0.45, _GREY_PLANNED),
                                            (realized[:, row], 0.22, 1.0, _GREY_REALIZED)):
            for patch, start, stop in segments(values):
                if patch == NO_CONTACT:
                    continue
                color = (*patch_colors[patch][:3], alpha) if multi else grey
                ax.broken_barh([(start * dt, (stop - start) * dt)], (y - height / 2, height), color=color, lw=0)
    ax.set_yticks(range(len(FEET)), list(reversed(FEET)))
    ax.set_xlim(0, planned.shape[0] * dt)
    ax.set_ylim(-0.6, len(FEET) - 0.4)
    ax.set_xlabel("time (s)")
    handles = ([LegendPatch(color=(*c[:3], 0.8), label=n) for n, c in zip(patch_names, patch_colors)] if multi
               else [LegendPatch(color=_GREY_PLANNED, label="planned"),
                     LegendPatch(color=_GREY_REALIZED, label="realized")])
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.28), ncol=len(handles), frameon=False)
    if title:
        ax.set_title(title)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


class ProgressDisplay:
    """A per-iteration progress bar with best cost, mean contact error and elapsed time."""

    def __init__(self, config: SolveConfig):
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, \
            TimeRemainingColumn

        label = f"[bold]{config.task}[/] N={config.cem.samples}"
        if config.refine.free_knots:
            label += f", then N={config.refine.samples} on the last {config.refine.free_knots} knots"
        self._progress = Progress(
            TextColumn(label), BarColumn(), MofNCompleteColumn(),
            TextColumn("cost {task.fields[cost]:>10}  contact err {task.fields[err]:>6}"),
            TimeElapsedColumn(), TextColumn("left"), TimeRemainingColumn(),
        )
        self._task = self._progress.add_task("solve", total=config.total_iterations, cost="-", err="-")
        self._progress.start()

    def update(self, record: dict[str, float]) -> None:
        self._progress.update(self._task, completed=record["iteration"] + 1, cost=f"{record['best_cost']:.2f}",
                              err=f"{record['mean_contact_error']:.3f}")

    def close(self) -> None:
        self._progress.stop()
