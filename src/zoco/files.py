"""Reading the project's data files (configs, contact plans, batch specs) with errors that name the file."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import yaml


def read_data_file(path: str | Path, what: str, error: type[Exception]) -> tuple[Any, str]:
    """The parsed content of a YAML file (JSON when it ends in .json) and its text.

    An unreadable or malformed file raises `error` with a message that says which `what` (e.g.
    "plan file") at which path, and why.
    """
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as err:
        raise error(f"cannot read {what} {path}: {err.strerror}") from None
    is_json = path.suffix == ".json"
    try:
        return (json.loads(text) if is_json else yaml.safe_load(text)), text
    except (json.JSONDecodeError, yaml.YAMLError) as err:
        raise error(f"{path}: not valid {'JSON' if is_json else 'YAML'}: {err}") from None
