"""The typer application object shared by the command modules, and what every command does alike on Ctrl-C.

Help is plain text (``rich_markup_mode=None``): typer's rich help shows every flag with a ``<bool>`` type, as if
``--quiet`` took a value, which it does not.
"""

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
FIRST_COMPILE_ABOUT_S = 40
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
    """Ctrl-C inside the block ends the command with one line on stderr, ``hyperik: interrupted; <what>``
    (what was written or kept), and exit status 130; typer alone would exit 130 without a word.  So does the
    SystemError numba raises when Ctrl-C lands in one of its callbacks."""
    try:
        yield
    except (KeyboardInterrupt, SystemError) as exc:
        if not _interrupt_in(exc):
            raise
        typer.echo(f"hyperik: interrupted; {what}", err=True)
        raise typer.Exit(INTERRUPTED_EXIT) from None


def _interrupt_in(exc: BaseException | None) -> bool:
    """Whether ``exc`` is a KeyboardInterrupt or was raised because of one (its causes and contexts)."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return True
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return False


class _Notices:
    """Whether the command running was given ``--quiet`` (then the compile notice is not written either)."""

    quiet = False


def quiet_notices(quiet: bool) -> None:
    """Silence (or not) the notices of the command now running (:func:`announce_compile`)."""
    _Notices.quiet = quiet


def announce_compile() -> None:
    """Say on stderr (a terminal or a log file) that the kernels are compiling and about how long it takes,
    unless the command was given ``--quiet`` (:func:`hyperik.jit.on_first_compile` calls it)."""
    if not _Notices.quiet:
        typer.echo(COMPILING, err=True)
