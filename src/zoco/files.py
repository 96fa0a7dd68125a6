"""Reading the project's data files (configs, contact plans, batch specs, robot files) with errors
that name the file, and limits that keep a hostile file from exhausting memory or time."""

from __future__ import annotations

import json
import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import yaml

MAX_BYTES = 10_000_000
"""The largest data file zoco reads (10 MB)."""
MAX_VALUES = 200_000
"""The most values (numbers, strings, list and mapping entries) a data file may hold once its YAML
aliases are expanded: far more than any zoco file needs, far fewer than an alias bomb ("billion
laughs": a few lines that expand to billions of values) makes of itself."""


def _expanded_values(data: Any, budget: int) -> int:
    """How many values `data` holds with shared (aliased) parts counted each time they appear,
    stopping once `budget` is passed."""
    count, stack = 0, [data]
    while stack and count <= budget:
        item = stack.pop()
        count += 1
        if isinstance(item, dict):
            stack.extend(item.keys())
            stack.extend(item.values())
        elif isinstance(item, list):
            stack.extend(item)
    return count


def short(value: Any, limit: int = 60) -> str:
    """`repr(value)`, cut to `limit` characters: messages quote at most a prefix of what a file holds."""
    text = repr(value)
    return text if len(text) <= limit else text[:limit - 3] + "..."


def read_data_file(path: str | Path, what: str, error: type[Exception]) -> tuple[Any, str]:
    """The parsed content of a YAML file (JSON when it ends in .json) and its text.

    An unreadable, oversized or malformed file raises `error` with a message that says which `what`
    (e.g. "plan file") at which path, and why.
    """
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > MAX_BYTES:
            raise error(f"{what} {path} is {size / 1e6:.1f} MB; zoco reads data files of at most "
                        f"{MAX_BYTES / 1e6:.0f} MB")
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as err:
        reason = getattr(err, "strerror", None) or "not a text file"
        raise error(f"cannot read {what} {path}: {reason}") from None
    is_json = path.suffix == ".json"
    try:
        data = json.loads(text) if is_json else yaml.safe_load(text)
    except (json.JSONDecodeError, yaml.YAMLError, RecursionError) as err:
        raise error(f"{path}: not valid {'JSON' if is_json else 'YAML'}: {str(err)[:300]}") from None
    if _expanded_values(data, MAX_VALUES) > MAX_VALUES:
        raise error(f"{path}: holds more than {MAX_VALUES:,} values once its YAML aliases are expanded (too many "
                    "YAML aliases: an alias bomb?)")
    return data, text


@contextmanager
def replacing(path: Path) -> Iterator[Path]:
    """A temporary path beside `path` (same suffix) to write to; on success it replaces `path` in one
    rename, so a reader never sees a half-written file."""
    tmp = path.with_name(f".{path.stem}.partial{path.suffix}")
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
