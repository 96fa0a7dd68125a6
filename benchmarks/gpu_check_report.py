"""The GPU check's report (benchmarks/gpu_check.py): the machine, and gpu_check.json / gpu_check.md after
every part."""

from __future__ import annotations

import json
import os
import platform
import sys
import time
from dataclasses import asdict
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path


class Report:
    """The results so far, written out after each part."""

    def __init__(self, out: Path, sizes, small: bool, budgets: dict[str, int]):
        self.out, self.start, self.budgets = out, time.perf_counter(), budgets
        self.end = self.start + sum(budgets.values())
        self.data = {"small": small, "sizes": asdict(sizes), "machine": machine(), "backends": {}, "parts": {}}

    def part(self, name: str, result: dict) -> None:
        self.data["parts"][name] = result
        self.data["wall_s"] = round(time.perf_counter() - self.start, 1)
        self.out.mkdir(parents=True, exist_ok=True)
        (self.out / "gpu_check.json").write_text(json.dumps(self.data, indent=1, default=str))
        (self.out / "gpu_check.md").write_text(markdown(self.data))
        print(f"# {name}: {result.get('status')} ({self.data['wall_s']} s so far)", flush=True)

    def run(self, name: str, work) -> dict:
        """`work(deadline)` under the part's budget; an exception becomes its status."""
        deadline = min(time.perf_counter() + self.budgets[name], self.end)
        if deadline - time.perf_counter() < 5:
            result = {"status": "skipped: the five minutes are spent"}
        else:
            try:
                result = work(deadline)
            except Exception as err:  # report it and go on with the next part
                result = {"status": f"error: {type(err).__name__}: {err}"}
        self.part(name, result)
        return result


def machine() -> dict:
    info = {"python": platform.python_version(), "machine": platform.machine(), "cpu_count": os.cpu_count()}
    for name in ("jax", "jaxlib", "mujoco", "mujoco-mjx", "mujoco-warp", "warp-lang", "numpy"):
        try:
            info[name] = version(name)
        except PackageNotFoundError:
            info[name] = None
    jax = sys.modules.get("jax")  # only once the MJX backend loaded it (after setting XLA's flags)
    try:
        info["jax_devices"] = [f"{d.platform}: {d.device_kind}" for d in jax.devices()] if jax else None
    except Exception as err:  # a broken JAX is what this check reports
        info["jax_devices"] = f"error: {err}"
    return info


COLUMNS = {
    "iteration": {"backend": "device", "N": "samples", "ms/iteration": "ms", "stepping ms": "stepping_ms",
                  "rollouts/s": "rollouts_s", "compile s": "compile_s", "first iteration s": "first_iteration_s",
                  "timed": "iterations", "peak device MiB": "peak_device_mib"},
    "equivalence": {"backend": "device", "max dqpos": "max_dqpos", "max dqvel": "max_dqvel",
                    "contacts equal": "contacts_equal", "within tolerance": "within", "max dqpos, all T":
                    "max_dqpos_all_steps", "contacts equal, all T": "contacts_equal_all_steps"},
    "trot": {"backend": "device", "N": "samples", "iterations": "iterations_done", "of": "iterations",
             "compile s": "compile_s", "solve s": "wall_time_s", "ms/iteration": "ms_per_iteration",
             "mean contact error": "mean_contact_error", "replayed on cpu": "cpu_replay_mean_contact_error"},
}
COLUMNS["scaling"] = COLUMNS["iteration"]


def _cell(x) -> str:
    if isinstance(x, float):
        return f"{x:,.0f}" if abs(x) >= 1000 else f"{x:.3g}"
    return "-" if x is None else str(x)


def markdown(data: dict) -> str:
    m = data["machine"]
    lines = [f"# zoco GPU check{' (--small)' if data['small'] else ''}", "",
             f"Python {m['python']}, {m['cpu_count']} CPUs, jax {m['jax']} {m.get('jax_devices')}, "
             f"mujoco {m['mujoco']}, mujoco-mjx {m['mujoco-mjx']}, mujoco-warp {m['mujoco-warp']}; "
             f"{data.get('wall_s')} s.", "", *(f"- {k}: {v}" for k, v in data["backends"].items())]
    for name, part in data["parts"].items():
        rows = part.get("rows", [part] if "backend" in part else [])
        lines += ["", f"## {name}: {part['status']}", ""] + [part.get("summary")] * bool(part.get("summary"))
        lines += part.get("tail", [])
        skipped = [r for r in rows if r is not part and "status" in r]
        lines += [f"- {r['backend']} N={r.get('samples')}: {r['status']}" for r in skipped] + [""] * bool(skipped)
        rows = [r for r in rows if r not in skipped]
        if rows and name in COLUMNS:
            lines += ["| " + " | ".join(COLUMNS[name]) + " |", "|" + "---|" * len(COLUMNS[name])]
            lines += ["| " + " | ".join(_cell(r.get(k)) for k in COLUMNS[name].values()) + " |" for r in rows]
        lines += [""] * bool(part.get("growth")) + [f"- {note}" for note in part.get("growth", {}).values()]
        if name == "trot" and "backend" in part:
            ref = part["cpu_reference"]
            lines += ["", f"CPU backend at the paper's settings: mean contact error {ref['mean_contact_error']} in "
                      f"{ref['wall_time_s']} s ({ref['machine']})" + ("." if part["comparable"] else
                                                                       "; these settings are not comparable.")]
    lines += ["", "timed: iterations timed after the warm-up (0: the warm-up's own time). Peak device memory: the "
              "process's high-water mark so far (JAX's allocator for mjx, Warp's memory pool for warp)."]
    return "\n".join(lines)
