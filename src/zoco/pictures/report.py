"""``report.html``: one self-contained page per result (metrics, figures and video embedded as
base64 data URIs), readable in any browser without a server."""

from __future__ import annotations

import html
import json
from collections.abc import Callable
from datetime import datetime
from pathlib import Path

import yaml

from zoco.config import SolveConfig, validate
from zoco.files import replacing
from zoco.manifest import verify
from zoco.pictures.replay import LEGEND
from zoco.pictures.templates import template
from zoco.pictures.video import render_result
from zoco.pictures.viewer import data_uri

FIGURES = (("contacts.png", "Planned (thick, light) vs realized (thin, dark) contacts per end-effector"),
           ("convergence.png", "Cost and mean contact error per iteration"),
           ("snapshots.png", "Snapshots along the trajectory"))
VIDEO = "video.mp4"
RENDERED = ("convergence.png", "snapshots.png", VIDEO)

_METRICS = (
    ("mean_contact_error", "mean contact error", "{:.3f}"),
    ("contact_errors", "contact errors (steps x feet)", "{:d}"),
    ("forward_distance_m", "forward distance (m)", "{:.3f}"),
    ("distance_m", "distance in the plane (m)", "{:.3f}"),
    ("final_height_m", "final base height (m)", "{:.3f}"),
    ("min_height_m", "lowest base height (m)", "{:.3f}"),
    ("final_cost", "final cost", "{:.2f}"),
    ("best_iteration", "best found at iteration", "{:d}"),
    ("iterations", "iterations K", "{:d}"),
    ("samples", "samples per iteration N", "{:d}"),
    ("wall_time_s", "solve wall time (s)", "{:.1f}"),
    ("rollouts_per_second", "rollouts per second", "{:.0f}"),
    ("interrupted", "interrupted", "{}"),
)


def write_report(path: str | Path, render_missing: bool = True, log: Callable[[str], None] | None = None) -> Path:
    """Write ``report.html`` into the result directory `path`; returns its path.

    Args:
        render_missing: first render convergence.png, snapshots.png and video.mp4 if any is missing
            (raises `RenderingUnavailable` where no GL backend works); else embed what exists.
    """
    path = Path(path)
    verify(path)
    if render_missing and not all((path / name).is_file() for name in RENDERED):
        render_result(path, video=not (path / VIDEO).is_file(), log=log)
    out = path / "report.html"
    with replacing(out) as tmp:
        tmp.write_text(report_html(path))
    return out


def report_html(path: Path) -> str:
    """The report page of result directory `path`; every picture and the video are inlined."""
    config = validate(yaml.safe_load((path / "config.yaml").read_text()), str(path / "config.yaml"))
    metrics = json.loads((path / "metrics.json").read_text()) if (path / "metrics.json").is_file() else {}
    e = html.escape
    parts = [f"<h1>zoco result: {e(config.task)}</h1>",
             f"<p class='sub'>{e(path.resolve().name)} &middot; report written "
             f"{datetime.now().strftime('%Y-%m-%d %H:%M')}</p>"]
    if (path / VIDEO).is_file():
        video = data_uri((path / VIDEO).read_bytes(), "video/mp4")
        parts.append(f"<h2>Trajectory (real time)</h2><video controls loop muted autoplay playsinline src='{video}'>"
                     f"</video><p class='legend'>{e(LEGEND)}</p>")
    else:
        parts.append("<p class='missing'>No video.mp4 in this directory (run <code>zoco render</code> with the "
                     "<code>video</code> extra installed).</p>")
    parts.append("<div class='cols'><div>" + _metrics_table(metrics) + "</div><div>" + _config_table(config, metrics)
                 + "</div></div>")
    for name, caption in FIGURES:
        if (path / name).is_file():
            parts.append(f"<figure><img alt='{e(name)}' src='{data_uri((path / name).read_bytes(), 'image/png')}'>"
                         f"<figcaption>{e(caption)} ({e(name)})</figcaption></figure>")
        else:
            parts.append(f"<p class='missing'>{e(name)} is missing.</p>")
    parts.append(f"<details><summary>config.yaml</summary><pre>{e((path / 'config.yaml').read_text())}</pre></details>")
    title = e(f"zoco report: {config.task}")
    return template("report.html").replace("__TITLE__", title).replace("__BODY__", "\n".join(parts))


def _metrics_table(metrics: dict) -> str:
    if not metrics:
        return "<p class='missing'>No metrics.json.</p>"
    rows = [(label, fmt.format(metrics[key])) for key, label, fmt in _METRICS if key in metrics]
    rows += [(f"cost term: {k}", f"{v:.3g}") for k, v in metrics.get("cost_terms", {}).items()]
    rows += [(f"contact steps on {k}", str(v)) for k, v in metrics.get("patch_contacts", {}).items()]
    rows += [(f"contact errors: {k}", str(v)) for k, v in metrics.get("contact_error_kinds", {}).items()]
    rows += [(f"contact errors of {k}", str(v)) for k, v in metrics.get("contact_errors_per_end_effector", {}).items()]
    return _table("Metrics", rows)


def _config_table(config: SolveConfig, metrics: dict) -> str:
    optimizer, weights = config.optimizer.model_dump(), config.cost
    rows = [("task", config.task), ("robot", config.robot), ("horizon T (steps)", config.horizon),
            ("timestep (s)", config.model.timestep), ("knots s", config.knots), ("seed", config.seed),
            ("v_des (m/s)", config.v_des), ("optimizer", optimizer.pop("name"))]
    rows += [(f"optimizer {name}", value) for name, value in optimizer.items()]
    rows += [("cost norm", weights.norm), ("base position weight", weights.position),
             ("rest on arrival", weights.rest_on_arrival), ("refinement", config.refine.describe()),
             ("backend", config.backend), ("stance height (m)", metrics.get("stance", {}).get("height_m"))]
    return _table("Settings", [(k, "" if v is None else f"{v:.4g}" if isinstance(v, float) else str(v))
                               for k, v in rows])


def _table(title: str, rows: list[tuple[str, str]]) -> str:
    body = "".join(f"<tr><th>{html.escape(k)}</th><td>{html.escape(v)}</td></tr>" for k, v in rows)
    return f"<h2>{html.escape(title)}</h2><table>{body}</table>"
