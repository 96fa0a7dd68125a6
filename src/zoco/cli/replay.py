"""``zoco replay``: a result's controls executed open loop on perturbed plants (`zoco.plant`)."""

from __future__ import annotations

import json
import statistics
from pathlib import Path
from typing import Any

import typer
from rich.markup import escape

from zoco.cli.terminal import console, fail
from zoco.files import replacing
from zoco.outputs.results import load_result
from zoco.plant import PerturbConfig, read_perturb_file, robustness

_DEFAULTS = PerturbConfig().model_dump(mode="json")


def replay(
    directory: Path = typer.Argument(..., help="result directory of `zoco solve`"),
    perturb: Path = typer.Option(None, "--perturb", help="perturb file (YAML; docs/plant.md) (default none, the "
                                 "model the trajectory was optimized on)"),
    draws: int = typer.Option(1, "--draws", min=1, max=100_000, help="plants drawn from the file's ranges"),
    seed: int = typer.Option(0, "--seed", min=0, help="seed of the draws"),
    json_file: Path = typer.Option(None, "--json", help="also write one record per draw to this JSON file"),
) -> None:
    """Replay DIRECTORY's servo targets open loop on perturbed plants: per draw the realized contact
    error, whether the robot fell and how far it went, then how many draws it survived."""
    if json_file and not json_file.parent.is_dir():
        fail(f"--json: the folder {json_file.parent} does not exist")
    settings = read_perturb_file(str(perturb)) if perturb else PerturbConfig()
    loaded = load_result(directory)
    records = robustness(loaded.problem, loaded.traj["ctrl"], settings, draws, seed)
    source = escape(str(perturb)) if perturb else "no perturbation"
    own = loaded.metrics.get("mean_contact_error", float("nan"))
    console.print(f"{loaded.config.task} ({loaded.config.robot}): {draws} draw{'s' if draws > 1 else ''} of "
                  f"{source}, seed {seed}; the solve's own contact error {own:.4f}", highlight=False)
    for record in records:
        typer.echo(f"draw {record['draw']}: contact error {record['realized_contact_error']:.4f}  "
                   f"fell {'yes' if record['fell'] else 'no '}  distance {record['distance_m']:.2f} m  "
                   f"{_changed(record['perturb'])}".rstrip())
    errors = [r["realized_contact_error"] for r in records]
    survived = sum(not r["fell"] for r in records)
    typer.echo(f"survived {survived} of {draws} without falling; contact error mean {statistics.fmean(errors):.4f}, "
               f"worst {max(errors):.4f}")
    if json_file:
        try:
            with replacing(json_file) as tmp:
                tmp.write_text(json.dumps(records, indent=1))
        except OSError as err:
            fail(f"cannot write {json_file}: {err.strerror or err}")


def _changed(drawn: dict[str, Any]) -> str:
    """The drawn settings that are not the defaults, as `name value` pairs."""
    return "  ".join(f"{name} {json.dumps(_rounded(value), separators=(',', ':'))}" for name, value in drawn.items()
                     if value != _DEFAULTS[name])


def _rounded(value: Any) -> Any:
    """`value` with every float rounded to 3 decimals (for reading, not for the JSON records)."""
    if isinstance(value, float):
        return round(value, 3)
    if isinstance(value, dict):
        return {k: _rounded(v) for k, v in value.items() if v is not None}
    if isinstance(value, list):
        return [_rounded(v) for v in value]
    return value
