"""How the command line fails (one red error line on stderr and exit status 2) and stops."""

from __future__ import annotations

import signal
from collections.abc import Iterator
from contextlib import contextmanager
from typing import NoReturn

import typer
from rich.console import Console
from rich.markup import escape

console = Console(stderr=True, soft_wrap=True)
"""Where the command line writes messages (stderr; paths in them stay copyable)."""


def fail(message: str) -> NoReturn:
    """Print `message` as an error, literally (brackets in it are not rich markup), and exit 2."""
    console.print(f"[bold red]error:[/] {escape(message)}", highlight=False)
    raise typer.Exit(2)


@contextmanager
def sigterm_as_ctrl_c() -> Iterator[None]:
    """Within the block SIGTERM raises KeyboardInterrupt, as Ctrl-C does: schedulers and `kill` stop
    jobs with SIGTERM, and a run started in the background from a script ignores SIGINT."""
    previous = signal.signal(signal.SIGTERM, signal.default_int_handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
