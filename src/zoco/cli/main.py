"""The ``zoco`` command line: every command, registered from the module that holds it, behind one
error boundary (any failure is one ``error:`` line and exit status 2; ``--debug`` shows the traceback)."""

from __future__ import annotations

import typer
from typer.core import TyperGroup

from zoco.cli import batch, mpc, pictures, replay, solve
from zoco.cli.terminal import fail


class _Commands(TyperGroup):
    """The root command: a command that raises ends in `fail`'s one error line, unless --debug."""

    def invoke(self, ctx: typer.Context):
        try:
            return super().invoke(ctx)
        except (typer.Exit, typer.Abort, typer.TyperException):  # exits, Ctrl-C and usage errors: typer's own
            raise
        except Exception as err:
            if ctx.params.get("debug"):
                raise
            known = isinstance(err, (ValueError, OSError, RuntimeError, MemoryError))  # zoco's errors are ValueErrors
            fail(str(err) if known and str(err) else f"internal error, {type(err).__name__}: {err} (rerun with "
                 "--debug for the traceback, and please report it)")


app = typer.Typer(cls=_Commands, add_completion=False, no_args_is_help=True,
                  help="Contact-explicit zero-order trajectory optimization of legged robots in MuJoCo.")


@app.callback()
def _options(debug: bool = typer.Option(False, "--debug", help="on a failure, show the traceback")) -> None:
    """Contact-explicit zero-order trajectory optimization of legged robots in MuJoCo."""


app.command("tasks")(solve.list_tasks)
app.command("robots")(solve.list_robots)
app.command("optimizers")(solve.list_optimizers)
app.command("solve")(solve.solve)
app.command("render")(pictures.render)
app.command("view")(pictures.view)
app.command("report")(pictures.report)
app.command("replay")(replay.replay)
app.command("mpc")(mpc.mpc)
app.command("batch")(batch.batch)
app.add_typer(batch.dataset_app, name="dataset")


def main() -> None:
    app()


if __name__ == "__main__":
    main()
