"""A result directory's manifest: which files a complete result holds, their sizes and checksums.

A result directory is written whole into a temporary folder beside its target and renamed into
place, ``manifest.json`` last of its files; whatever reads a result (`render`, `report`, `view`,
``--warm-start``) checks the manifest first, so that a directory cut short or changed since is
refused instead of trusted.
"""

from __future__ import annotations

import hashlib
import json
from importlib.metadata import version
from pathlib import Path

MANIFEST = "manifest.json"


def _digest(path: Path) -> str:
    sha = hashlib.sha256()
    with path.open("rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            sha.update(block)
    return sha.hexdigest()


def write_manifest(directory: Path, names: list[str]) -> None:
    """Record files `names` of `directory` (sizes, SHA-256) and zoco's version in its manifest."""
    files = {name: {"bytes": (directory / name).stat().st_size, "sha256": _digest(directory / name)}
             for name in names}
    (directory / MANIFEST).write_text(json.dumps({"zoco_version": version("zoco"), "files": files}, indent=1))


def verify(directory: Path) -> None:
    """ValueError unless `directory` holds a manifest whose every file is there as it was written."""
    path = directory / MANIFEST
    if not directory.is_dir():
        raise ValueError(f"{directory} is not a result directory")
    try:
        files = json.loads(path.read_text())["files"]
    except FileNotFoundError:
        raise ValueError(f"{directory} is not a result directory, or not a complete one: it has no {MANIFEST} "
                         "(results of zoco 0.1 have none: rerun one with `zoco solve TASK -c DIR/config.yaml "
                         "-o NEW`)") from None
    except (OSError, ValueError, KeyError, TypeError) as err:
        raise ValueError(f"{path}: not a zoco manifest ({err})") from None
    for name, entry in files.items():
        file = directory / name
        if not file.is_file():
            raise ValueError(f"{directory}: {name} is missing (the result is incomplete)")
        if file.stat().st_size != entry["bytes"] or _digest(file) != entry["sha256"]:
            raise ValueError(f"{directory}: {name} does not match {MANIFEST} (changed or damaged since it was "
                             "written)")
