"""The typer application object shared by the command modules."""

from __future__ import annotations

import typer

app = typer.Typer(
    name="hyperik",
    help="Mission planning for hyper-redundant manipulators (the modified modal method).",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


@app.callback()
def _root(
    debug: bool = typer.Option(False, "--debug", help="Show a traceback for errors instead of a one-line message."),
) -> None:
    """Global options (the flag is read by :func:`hyperik.cli.main.main`)."""
