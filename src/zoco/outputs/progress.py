"""Progress of long runs: a live bar on a terminal, plain lines in a log.

Where the output is a terminal (or a notebook), a rich progress bar; elsewhere (a log file, a batch
scheduler's capture) one plain line every `interval_s` seconds and at the end, so that a log shows
how far a run got, with no bar redrawn into it.
"""

from __future__ import annotations

import math
import sys
import time
from typing import TextIO

from rich.console import Console
from rich.markup import escape

from zoco.config import SolveConfig

INTERVAL_S = 10.0
"""Seconds between two plain progress lines."""


def duration(seconds: float) -> str:
    """`seconds` as h:mm:ss ('-' when unknown)."""
    if not math.isfinite(seconds):
        return "-"
    seconds = round(seconds)
    return f"{seconds // 3600}:{seconds // 60 % 60:02d}:{seconds % 60:02d}"


def _live(console: Console) -> bool:
    return console.is_terminal or console.is_jupyter


class _Lines:
    """Plain lines on `stream`, at most one per `interval_s` unless forced."""

    def __init__(self, stream: TextIO | None, interval_s: float):
        self.stream, self._interval, self._last = stream or sys.stdout, interval_s, -math.inf

    def emit(self, line: str, force: bool = False) -> None:
        now = time.monotonic()
        if force or now - self._last >= self._interval:
            print(line, file=self.stream, flush=True)
            self._last = now


class SolveProgress:
    """Per-iteration progress of a solve: iteration, best cost, mean contact error, elapsed, time left.

    Args:
        config: the solve's config (task, budget, refinement).
        stream: where plain lines go when it is no terminal (default stdout).
        interval_s: seconds between plain lines.
    """

    def __init__(self, config: SolveConfig, stream: TextIO | None = None, interval_s: float = INTERVAL_S):
        self._task, self._total = config.task, config.total_iterations
        console = Console(file=stream) if stream else Console()
        self._lines = None if _live(console) else _Lines(stream, interval_s)
        if self._lines is None:
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                Progress,
                TextColumn,
                TimeElapsedColumn,
                TimeRemainingColumn,
            )

            label = f"[bold]{escape(config.task)}[/] N={config.optimizer.samples}"
            if config.refine.free_knots:
                label += f", then N={config.refine.samples} on the last {config.refine.free_knots} knots"
            self._progress = Progress(
                TextColumn(label), BarColumn(), MofNCompleteColumn(),
                TextColumn("cost {task.fields[cost]:>10}  contact err {task.fields[err]:>6}"),
                TimeElapsedColumn(), TextColumn("left"), TimeRemainingColumn(), console=console,
            )
            self._bar = self._progress.add_task("solve", total=self._total, cost="-", err="-")
            self._progress.start()

    def update(self, record: dict[str, float]) -> None:
        done, cost, err = int(record["iteration"]) + 1, record["best_cost"], record["mean_contact_error"]
        if self._lines is None:
            self._progress.update(self._bar, completed=done, cost=f"{cost:.2f}", err=f"{err:.3f}")
            return
        elapsed = record["elapsed_s"]
        left = elapsed / done * (self._total - done)
        self._lines.emit(f"{self._task}: iteration {done}/{self._total}  best cost {cost:.2f}  contact error "
                         f"{err:.3f}  elapsed {duration(elapsed)}  left {duration(left)}",
                         force=done in (1, self._total))

    def close(self) -> None:
        if self._lines is None:
            self._progress.stop()


class BatchProgress:
    """Progress of a batch: jobs done, failed and running, rate, time left, and a line per finished job.

    Args:
        total: the number of jobs of the spec.
        stream: where plain lines go when it is no terminal (default stdout).
        interval_s: seconds between plain summary lines (finished jobs print at once).
    """

    def __init__(self, total: int, stream: TextIO | None = None, interval_s: float = INTERVAL_S):
        self._total = total
        self._console = Console(file=stream) if stream else Console()
        self._lines = None if _live(self._console) else _Lines(stream, interval_s)
        if self._lines is None:
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

            self._progress = Progress(
                TextColumn("[bold]jobs[/]"), BarColumn(), MofNCompleteColumn(),
                TextColumn("failed {task.fields[failed]}  running {task.fields[running]}  {task.fields[rate]} jobs/h"),
                TimeElapsedColumn(), TextColumn("left {task.fields[left]}"), console=self._console,
            )
            self._bar = self._progress.add_task("batch", total=total, failed=0, running=0, rate="-", left="-")
            self._progress.start()

    def update(self, report, entry) -> None:
        """After a finished job (`entry`) or, with None, a periodic refresh; `report` is the
        `zoco.batch.run.BatchReport` so far."""
        rate = "-" if math.isnan(report.jobs_per_hour) else f"{report.jobs_per_hour:.0f}"
        finished = report.skipped + report.done + report.failed
        if self._lines is None:
            self._progress.update(self._bar, completed=finished, failed=report.failed, running=report.running,
                                  rate=rate, left=duration(report.eta_s))
        if entry is not None:
            self._finished(entry)
        if self._lines is not None:
            self._lines.emit(f"jobs {finished}/{self._total}  failed {report.failed}  running {report.running}  "
                             f"{rate} jobs/h  elapsed {duration(report.elapsed_s)}  left {duration(report.eta_s)}",
                             force=finished == self._total)

    def _finished(self, entry) -> None:
        label = " ".join(f"{k}={v}" for k, v in entry.params.items())
        if entry.status == "done":
            m = entry.metrics
            line = (f"done   {label}  contact err {m['mean_contact_error']:.3f}  cost {m['final_cost']:.1f}  "
                    f"{m['wall_time_s']:.1f} s")
        else:
            line = f"failed {label}: {entry.error}"
        if self._lines is None:
            style = "green" if entry.status == "done" else "red"
            word, rest = line.split(" ", 1)
            self._progress.console.print(f"[{style}]{word}[/] {escape(rest)}")
        else:
            print(line, file=self._lines.stream, flush=True)

    def close(self) -> None:
        if self._lines is None:
            self._progress.stop()
