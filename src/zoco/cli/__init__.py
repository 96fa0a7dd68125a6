"""The ``zoco`` command line (`zoco.cli.main`)."""

from zoco.cli.main import app, main

__all__ = ["app", "main"]
