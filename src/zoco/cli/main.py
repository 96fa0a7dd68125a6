"""The ``zoco`` command line: every command, registered from the module that holds it."""

from __future__ import annotations

import typer

from zoco.cli import batch, pictures, solve

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="Contact-explicit zero-order trajectory optimization of legged robots in MuJoCo.")
app.command("tasks")(solve.list_tasks)
app.command("robots")(solve.list_robots)
app.command("optimizers")(solve.list_optimizers)
app.command("solve")(solve.solve)
app.command("render")(pictures.render)
app.command("view")(pictures.view)
app.command("report")(pictures.report)
app.command("batch")(batch.batch)
app.add_typer(batch.dataset_app, name="dataset")


def main() -> None:
    app()


if __name__ == "__main__":
    main()
