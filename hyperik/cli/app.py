"""The typer application shared by the command modules, and what every command does alike on Ctrl-C.  Help is
plain text: typer's rich help shows every flag with a ``<bool>`` type, as if ``--quiet`` took a value."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

import typer

app = typer.Typer(
    name="hyperik",
    help="Mission planning for hyper-redundant manipulators (the modified modal method).",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
)

INTERRUPTED_EXIT = 130  # the shells' status for a process ended by SIGINT
# About how long (s of CPU) the first plan of a machine, or of a new version, compiles the kernels: what the
# command line says while it happens; written by benchmarks/readme_figures.py from benchmarks/results/.
FIRST_COMPILE_ABOUT_S = 45
COMPILING = (
    f"hyperik: compiling the kernels for this machine and version of hyperik, once: about "
    f"{FIRST_COMPILE_ABOUT_S} s of CPU, longer where other work shares the cores (kept out of the solve "
    "times; later runs load them)"
)


@app.callback()
def _root(
    debug: bool = typer.Option(False, "--debug", help="Show a traceback for errors instead of a one-line message."),
) -> None:
    """Global options (the flag is read by :func:`hyperik.cli.main.main`)."""


@contextlib.contextmanager
def interrupted_says(what: str) -> Iterator[None]:
    """Ctrl-C inside the block (or the SystemError numba raises when it lands in one of its callbacks) ends
    the command with ``hyperik: interrupted; <what>`` on stderr and exit status 130."""
    try:
        yield
    except (KeyboardInterrupt, SystemError) as exc:
        if not _interrupt_in(exc):
            raise
        typer.echo(f"hyperik: interrupted; {what}", err=True)
        raise typer.Exit(INTERRUPTED_EXIT) from None


def _interrupt_in(exc: BaseException | None) -> bool:
    """Whether ``exc`` is a KeyboardInterrupt or was raised because of one."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return True
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return False


_quiet = False  # the command running was given --quiet: no compile notice either


def quiet_notices(quiet: bool) -> None:
    global _quiet
    _quiet = quiet


def announce_compile() -> None:
    """Say on stderr that the kernels are compiling, unless the command was given ``--quiet``
    (:func:`hyperik.jit.on_first_compile` calls it)."""
    if not _quiet:
        typer.echo(COMPILING, err=True)
