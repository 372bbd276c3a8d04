"""``hyperik sweep``: plan a mission for every combination of some of its keys' values."""

from __future__ import annotations

import sys
from pathlib import Path

import typer

from hyperik.cli.app import announce_compile, app, interrupted_says, quiet_notices

SET_HELP = (
    "KEY=VALUES, repeatable. KEY is a dotted path into the mission (ik.rho_default, "
    "trajectory.nodes[2].position_m); VALUES are YAML values: v1,v2,... (commas inside [...] stay in the "
    "value: [0.6,0.3,0.1],[0.6,0.3,0.2]), v1;v2 (split at semicolons only), or lo:hi:count (evenly spaced)."
)


@app.command("sweep")
def sweep_cmd(
    source: Path = typer.Argument(..., help="A mission file (then give --set) or a sweep file (YAML)."),
    sets: list[str] | None = typer.Option(None, "--set", help=SET_HELP),
    out: Path | None = typer.Option(
        None, "--out",
        help="Sweep folder (default results/sweeps/<sweep file name>, or <mission>_<keys> for --set).",
    ),
    workers: int | None = typer.Option(None, "--workers", help="Local worker processes (default: cores)."),
    scheduler: str | None = typer.Option(
        None, "--scheduler", help="Run the cases on this Dask scheduler (tcp://host:port) instead."
    ),
    retry_failed: bool = typer.Option(False, "--retry-failed", help="Run again the cases that failed."),
    no_report: bool = typer.Option(
        False, "--no-report", help="Skip each case's plots and report.html (the sweep's page is still built)."
    ),
    no_animation: bool = typer.Option(False, "--no-animation", help="No animation in each case's report."),
    quiet: bool = typer.Option(False, "--quiet", help="No progress bar and no summary lines."),
) -> None:
    """Plan the mission once per combination of the --set values (the Cartesian product), each case into
    <out>/cases/<case id>/; write <out>/sweep.csv, plots and sweep.html.

    Every case is checked before any runs (an invalid one: exit 2, nothing runs).  Finished cases are
    recorded: the same command again runs only the missing ones (and the failed ones with --retry-failed);
    another set of keys or values into the same folder is refused.  Exit status 0 when every case has run
    (a failed plan is a result: see sweep.csv), 1 when a case raised an error or could not run, 2 for
    invalid input, 130 when interrupted.
    """
    from hyperik.errors import InvalidInputError
    from hyperik.jit import kernels_cached
    from hyperik.sweep.page import build_sweep_report
    from hyperik.sweep.record import STATUS_ERROR, STATUS_FAILED, STATUS_SUCCEEDED
    from hyperik.sweep.run import run_sweep
    from hyperik.sweep.spec import load_sweep

    quiet_notices(quiet)
    sweep = load_sweep(source, tuple(sets or ()))
    if workers is not None and workers < 1:
        raise InvalidInputError(f"--workers: must be 1 or more, got {workers}")
    dest = out or sweep.out_dir or sweep.default_out_dir
    show = not quiet and sys.stderr.isatty()
    if not kernels_cached():  # the workers compile them: say it here, where the terminal is
        announce_compile()
    options = {"workers": workers or sweep.workers, "scheduler": scheduler or sweep.scheduler,
               "retry_failed": retry_failed, "with_report": not no_report, "animation": not no_animation}
    with interrupted_says(f"the finished cases are recorded in {dest}: run the same command again to do the "
                          "rest"):
        result = _run_with_bar(sweep, dest, options) if show else run_sweep(sweep, dest, **options)
        build_sweep_report(result.out_dir)
    errors, not_run = result.ids_with(STATUS_ERROR), result.not_run
    if not quiet:
        planned, failed = len(result.ids_with(STATUS_SUCCEEDED)), len(result.ids_with(STATUS_FAILED))
        more = f", {len(not_run)} not run" if not_run else ""
        counts = f"{planned} planned, {failed} failed, {len(errors)} errors{more}"
        typer.echo(f"{sweep.mission_name}: {len(result.cases)} cases: {counts} ({len(result.ran)} run now, "
                   f"{len(result.skipped)} done before)")
        typer.echo(f"results in {result.out_dir} (sweep.csv, sweep.html)")
    for case_id in errors:
        typer.echo(f"hyperik: case {case_id}: {result.records[case_id]['reason']}", err=True)
    if errors or not_run:
        raise typer.Exit(1)


def _run_with_bar(sweep, dest: Path, options: dict):
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from hyperik.sweep.run import run_sweep

    columns = (TextColumn("cases"), BarColumn(), MofNCompleteColumn(), TextColumn("{task.fields[detail]}"),
               TimeElapsedColumn())
    with Progress(*columns, console=Console(stderr=True), transient=True) as bar:
        task = bar.add_task("cases", total=sweep.case_count, detail="")

        def progress(counts) -> None:
            bar.update(task, completed=counts.done, detail=f"{counts.failed} failed, {counts.left} left")

        return run_sweep(sweep, dest, progress=progress, **options)
