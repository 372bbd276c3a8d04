"""Entry point of the ``hyperik`` command: errors become one clear line and exit status 2."""

from __future__ import annotations

import os
import sys
import threading

import typer

from hyperik import jit
from hyperik.cli import export, kinematics, plan, report, sweep  # noqa: F401  (registers their commands)
from hyperik.cli.app import INTERRUPTED_EXIT, announce_compile, app, quiet_notices
from hyperik.errors import HyperikError
from hyperik.threads import one_blas_thread


def main(argv: list[str] | None = None) -> int:
    """Run the command line ``argv`` (default ``sys.argv[1:]``) and return the exit status: 2 for a usage
    error or a bad value (one line naming the problem, or with ``--debug`` the traceback)."""
    args = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in args
    quiet_notices(False)  # (the commands with --quiet silence them)
    jit.on_first_compile(announce_compile)
    try:
        app(args=args, prog_name="hyperik")
    except SystemExit as exc:  # typer's standalone mode always ends this way
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    except HyperikError as exc:
        if debug:
            raise
        typer.echo(f"hyperik: error: {exc}", err=True)
        return 2
    except KeyboardInterrupt:
        typer.echo("hyperik: interrupted", err=True)
        return INTERRUPTED_EXIT
    return 0


def run() -> None:
    """The console script: :func:`main` with one BLAS thread (unless the user set otherwise), then the process
    ends at once, skipping the tear-down of numba, scipy and pydantic (0.25-0.4 s), unless another thread or
    child process still runs (a sweep's Dask cluster shutting down)."""
    one_blas_thread()
    code = main()
    sys.stdout.flush()
    sys.stderr.flush()
    mp = sys.modules.get("multiprocessing")
    if threading.active_count() == 1 and not (mp is not None and mp.active_children()):
        os._exit(code)
    sys.exit(code)
