"""``report.html``: one self-contained page per result (metrics, figures and video embedded as
base64 data URIs), readable in any browser without a server."""

from __future__ import annotations

import html
import json
from datetime import datetime
from pathlib import Path
from typing import Callable

import yaml

from zoco import render
from zoco.config import RefineConfig
from zoco.viewer import data_uri

FIGURES = (("contacts.png", "Planned (thick, light) vs realized (thin, dark) contacts per foot"),
           ("convergence.png", "Cost and mean contact error per CEM iteration"),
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
            (raises `render.RenderingUnavailable` where no GL backend works); else embed what exists.
    """
    path = Path(path)
    if not (path / "config.yaml").is_file():
        raise FileNotFoundError(f"{path} is not a result directory: missing config.yaml")
    if render_missing and not all((path / name).is_file() for name in RENDERED):
        render.render_result(path, video=not (path / VIDEO).is_file(), log=log)
    out = path / "report.html"
    out.write_text(report_html(path))
    return out


def report_html(path: Path) -> str:
    """The report page of result directory `path`; every picture and the video are inlined."""
    config = yaml.safe_load((path / "config.yaml").read_text())
    metrics = json.loads((path / "metrics.json").read_text()) if (path / "metrics.json").is_file() else {}
    e = html.escape
    parts = [f"<h1>zoco result: {e(str(config.get('task', '?')))}</h1>",
             f"<p class='sub'>{e(path.resolve().name)} &middot; report written "
             f"{datetime.now().strftime('%Y-%m-%d %H:%M')}</p>"]
    if (path / VIDEO).is_file():
        video = data_uri((path / VIDEO).read_bytes(), "video/mp4")
        parts.append(f"<h2>Trajectory (real time)</h2><video controls loop muted autoplay playsinline src='{video}'>"
                     f"</video><p class='legend'>{e(render.LEGEND)}</p>")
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
    title = e(f"zoco report: {config.get('task', '?')}")
    return _PAGE.replace("__TITLE__", title).replace("__BODY__", "\n".join(parts))


def _metrics_table(metrics: dict) -> str:
    if not metrics:
        return "<p class='missing'>No metrics.json.</p>"
    rows = [(label, fmt.format(metrics[key])) for key, label, fmt in _METRICS if key in metrics]
    rows += [(f"cost term: {k}", f"{v:.3g}") for k, v in metrics.get("cost_terms", {}).items()]
    rows += [(f"contact steps on {k}", str(v)) for k, v in metrics.get("patch_contacts", {}).items()]
    return _table("Metrics", rows)


def _config_table(config: dict, metrics: dict) -> str:
    cem, model, weights = config.get("cem", {}), config.get("model", {}), config.get("cost", {})
    rows = [("task", config.get("task")), ("horizon T (steps)", config.get("horizon")),
            ("timestep (s)", model.get("timestep")), ("knots s", config.get("knots")), ("seed", config.get("seed")),
            ("v_des (m/s)", config.get("v_des")), ("elite fraction", cem.get("elite_fraction")),
            ("init std", cem.get("init_std")), ("cost norm", weights.get("norm")),
            ("base position weight", weights.get("position")), ("rest on arrival", weights.get("rest_on_arrival")),
            ("refinement", RefineConfig.model_validate(config.get("refine", {})).describe()),
            ("backend", config.get("backend")), ("stance height (m)", metrics.get("stance", {}).get("height_m"))]
    return _table("Settings", [(k, "" if v is None else f"{v:.4g}" if isinstance(v, float) else str(v))
                               for k, v in rows])


def _table(title: str, rows: list[tuple[str, str]]) -> str:
    body = "".join(f"<tr><th>{html.escape(k)}</th><td>{html.escape(v)}</td></tr>" for k, v in rows)
    return f"<h2>{html.escape(title)}</h2><table>{body}</table>"


_PAGE = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>__TITLE__</title>
<link rel="icon" href="data:,">
<meta name="viewport" content="width=device-width, initial-scale=1">
<style>
body { font-family: system-ui, sans-serif; margin: 24px auto; max-width: 1100px; padding: 0 16px; color: #222; }
.sub, .legend, figcaption { color: #555; font-size: 14px; }
video { width: min(100%, 640px); display: block; background: #e2e9f0; }
img { max-width: 100%; }
figure { margin: 24px 0; }
.cols { display: flex; gap: 40px; flex-wrap: wrap; }
table { border-collapse: collapse; font-size: 14px; }
th { text-align: left; font-weight: normal; color: #444; padding: 2px 16px 2px 0; }
td { font-family: ui-monospace, monospace; padding: 2px 0; }
tr:nth-child(even) { background: #f3f5f7; }
.missing { color: #a33; }
pre { background: #f3f5f7; padding: 8px; overflow: auto; }
</style></head><body>
__BODY__
</body></html>
"""
