"""``hyperik report DIR``: rebuild the plots and report.html of a plan folder from its files."""

from __future__ import annotations

from pathlib import Path

import typer

from hyperik.cli.app import app


@app.command("report")
def report_cmd(
    plan_dir: Path = typer.Argument(..., help="A plan folder ('hyperik plan') or a sweep ('hyperik sweep')."),
    no_animation: bool = typer.Option(False, "--no-animation", help="Skip the animation of a plan's motion."),
) -> None:
    """Rebuild joints.png, end_effector.png, clearance.png, velocity.png, snapshots.png, the animation and
    report.html; of a sweep folder, sweep.csv, its plots and sweep.html."""
    from hyperik.report import build_report  # matplotlib loads only for this command
    from hyperik.sweep.record import is_sweep_folder

    if is_sweep_folder(plan_dir):  # a folder of 'hyperik sweep': its table, plots and sweep.html
        from hyperik.sweep.page import build_sweep_report

        build = build_sweep_report
    else:
        def build(folder):
            return build_report(folder, animation=not no_animation)
    for path in build(plan_dir):
        typer.echo(str(path))
