"""``zoco batch`` and ``zoco dataset``: the command-line side of `zoco.batch` and the datasets."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer
from rich.markup import escape

from zoco.cli.terminal import console, fail, sigterm_as_ctrl_c
from zoco.outputs.progress import duration

dataset_app = typer.Typer(no_args_is_help=True, help="Inspect datasets written by `zoco batch`.")


def batch(
    spec: Path = typer.Argument(..., help="batch spec (YAML), e.g. examples/batch/small.yaml"),
    address: Optional[str] = typer.Argument(None, metavar="[ADDRESS]",
                                            help="with --ray: cluster address (auto, HOST:6379, ray://HOST:10001); "
                                                 "none starts a local Ray instance"),
    out: Path = typer.Option(..., "--out", "-o", help="dataset file (HDF5); rerunning skips the jobs it holds"),
    ray: bool = typer.Option(False, "--ray", help="run the jobs as Ray tasks (needs the optional extra \"ray\")"),
    workers: Optional[int] = typer.Option(None, "--workers", "-j", min=1,
                                          help="jobs in parallel (default: cores / threads)"),
    threads: Optional[int] = typer.Option(None, "--threads", min=1,
                                          help="rollout threads per job (default: 1, more when jobs < cores)"),
    retries: int = typer.Option(2, "--retries", min=0, help="reruns of a job whose worker died"),
    dry_run: bool = typer.Option(False, "--dry-run", help="list the jobs and exit"),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="no progress display"),
) -> None:
    """Run every job of SPEC (a grid of tasks, gaits, speeds, seeds, ...) into the dataset OUT."""
    from zoco.batch.spec import load_spec
    from zoco.errors import ConfigError

    if address is not None and not ray:
        fail(f"ADDRESS {address!r} given without --ray")
    try:
        batch_spec = load_spec(spec)
    except ConfigError as err:
        fail(str(err))
    jobs = batch_spec.jobs
    dropped = f" ({batch_spec.duplicates} duplicate grid points dropped)" if batch_spec.duplicates else ""
    console.print(f"[bold]{escape(batch_spec.name)}[/]: {len(jobs)} jobs{dropped} -> {escape(str(out))}")
    if dry_run:
        for job in jobs:
            typer.echo(f"{job.index:5d}  {job.job_id}  {job.config.task:6s} {job.label()}")
        return
    if ray:
        try:
            import ray as _  # noqa: F401
        except ImportError:
            fail("--ray needs Ray: pip install 'zoco[ray]'")
    report = _run(batch_spec, out, quiet, workers=workers, threads=threads, ray=ray, ray_address=address,
                  retries=retries)
    for note in report.notes:
        console.print(f"[yellow]note:[/] {escape(note)}")
    if report.skipped == report.total:
        console.print(f"all {report.total} jobs are already in {escape(str(out))}")
        return
    console.print(f"{report.done} done, {report.failed} failed, {report.skipped} already in {escape(str(out))}; "
                  f"{report.executor}: {report.workers} x {report.threads} threads, "
                  f"{duration(report.elapsed_s)} ({report.jobs_per_hour:.0f} jobs/h)")
    if report.failed:
        console.print(f"[yellow]{report.failed} job(s) failed[/]: `zoco dataset info {escape(str(out))}` lists why; "
                      f"rerunning retries them")
        raise typer.Exit(1)


def _run(batch_spec, out: Path, quiet: bool, **options):
    """`run_batch` with progress; an interrupt (Ctrl-C, SIGTERM) keeps every finished job and exits 130."""
    from zoco.batch.run import run_batch
    from zoco.outputs.progress import BatchProgress

    display = None if quiet else BatchProgress(len(batch_spec.jobs))
    error = None
    try:
        with sigterm_as_ctrl_c():
            return run_batch(batch_spec, out, on_update=display.update if display else None, **options)
    except KeyboardInterrupt:
        pass
    except (RuntimeError, ValueError, OSError) as err:
        error = str(err)
    finally:
        if display:
            display.close()
    if error is not None:
        fail(error)
    console.print("[yellow]interrupted[/]: finished jobs are in the dataset; run the same command to resume")
    raise typer.Exit(130)


@dataset_app.command("info")
def info(
    path: Path = typer.Argument(..., help="dataset file written by `zoco batch`"),
    max_contact_error: float = typer.Option(0.1, "--max-contact-error", min=0.0,
                                            help="a trajectory succeeds at or below this mean contact error"),
    bins: int = typer.Option(10, "--bins", min=1, help="contact-error histogram bins"),
) -> None:
    """Summary of a dataset: jobs by status and task, success rate, contact-error histogram."""
    from zoco.outputs.dataset_reader import summary

    if not path.exists():
        fail(f"no such dataset: {path}")
    try:
        s = summary(path, max_contact_error, bins)
    except (OSError, ValueError) as err:
        fail(str(err))
    status = s["status"]
    typer.echo(f"{path}: {s['jobs']} jobs, {status['done']} done, {status['failed']} failed, "
               f"{status['pending']} pending; {s['size_bytes'] / 1e6:.1f} MB")
    typer.echo("tasks: " + ", ".join(f"{t} {n}" for t, n in s["tasks"].items()) + "; gaits: "
               + ", ".join(f"{g} {n}" for g, n in s["gaits"].items()))
    ran = status["done"] + status["failed"]
    if ran:
        typer.echo(f"success (done, mean contact error <= {max_contact_error:g}): {s['successes']}/{ran} "
                   f"({100 * s['success_rate']:.1f}%)")
    if status["done"]:
        e, c = s["contact_error"], s["cost"]
        typer.echo(f"mean contact error: min {e['min']:.3f}  median {e['median']:.3f}  max {e['max']:.3f}")
        typer.echo(f"final cost: min {c['min']:.1f}  median {c['median']:.1f}  max {c['max']:.1f}")
        typer.echo("contact-error histogram:")
        edges, counts = s["histogram"]["edges"], s["histogram"]["counts"]
        scale = 40 / max(max(counts), 1)
        for lo, hi, n in zip(edges, edges[1:], counts):
            typer.echo(f"  {lo:.3f}-{hi:.3f} {'#' * round(n * scale):40s} {n}")
    if s["robustness"]:
        r = s["robustness"]
        typer.echo(f"robustness (open loop, {'/'.join(map(str, r['draws']))} drawn plants each): "
                   f"{r['survived_all']}/{r['trajectories']} survive every draw; mean survival "
                   f"{100 * r['mean_survival']:.1f}%, mean contact error on the plants {r['mean_contact_error']:.3f}")
    for job_id, error in s["failures"][:10]:
        typer.echo(f"failed {job_id}: {error}")
