"""The HTML pages of the viewer and the report, kept as package data in ``zoco/pictures/html/``."""

from __future__ import annotations

from functools import cache
from importlib import resources


@cache
def template(name: str) -> str:
    """The text of page template `name` (e.g. ``viewer.html``)."""
    return (resources.files("zoco.pictures") / "html" / name).read_text()
