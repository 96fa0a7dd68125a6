"""How the command line fails: one red error line on stderr and exit status 2."""

from __future__ import annotations

from typing import NoReturn

import typer
from rich.console import Console
from rich.markup import escape

_stderr = Console(stderr=True)


def fail(message: str) -> NoReturn:
    """Print `message` as an error, literally (brackets in it are not rich markup), and exit 2."""
    _stderr.print(f"[bold red]error:[/] {escape(message)}", soft_wrap=True, highlight=False)
    raise typer.Exit(2)
