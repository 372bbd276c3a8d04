"""``hyperik report DIR``: rebuild the plots and report.html of a plan folder from its files."""

from __future__ import annotations

from pathlib import Path

import typer

from hyperik.cli.app import app


@app.command("report")
def report_cmd(
    plan_dir: Path = typer.Argument(..., help="A plan folder written by 'hyperik plan'."),
) -> None:
    """Rebuild joints.png, end_effector.png, clearance.png, velocity.png, snapshots.png and report.html."""
    from hyperik.report import build_report  # matplotlib loads only for this command

    for path in build_report(plan_dir):
        typer.echo(str(path))
