"""``hyperik report DIR``: rebuild the plots and report.html of a plan folder from its files."""

from __future__ import annotations

from pathlib import Path

import typer

from hyperik.cli.app import app, interrupted_says


@app.command("report")
def report_cmd(
    plan_dir: Path = typer.Argument(..., help="A plan folder ('hyperik plan') or a sweep ('hyperik sweep')."),
    no_animation: bool = typer.Option(False, "--no-animation", help="Skip the animation of a plan's motion."),
) -> None:
    """Rebuild joints.png, end_effector.png, clearance.png, velocity.png, snapshots.png, the animation and
    report.html (all or none of them); of a sweep folder, sweep.csv, its plots and sweep.html.

    Exit status 0 when rebuilt, 2 for a folder that is not a plan or a sweep, 130 when interrupted.
    """
    from hyperik.report import rebuild_report  # matplotlib loads only for this command
    from hyperik.sweep.record import is_sweep_folder

    if is_sweep_folder(plan_dir):  # a folder of 'hyperik sweep': its table, plots and sweep.html
        from hyperik.sweep.page import build_sweep_report

        with interrupted_says(f"sweep.csv, the plots and sweep.html of {plan_dir} may be rebuilt in part (the "
                              "cases are untouched): run the same command again"):
            written = build_sweep_report(plan_dir)
    else:
        with interrupted_says(f"nothing was changed in {plan_dir}"):
            written = rebuild_report(plan_dir, animation=not no_animation)
    for path in written:
        typer.echo(str(path))
