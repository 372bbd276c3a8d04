"""``hyperik plan`` and ``hyperik validate``: missions from the shell."""

from __future__ import annotations

import sys
from pathlib import Path

import typer

from hyperik.cli.app import app


def _load(mission_path: Path):
    from hyperik.mission import load_mission

    return load_mission(mission_path)


@app.command()
def validate(mission: Path = typer.Argument(..., help="The mission file (YAML).")) -> None:
    """Check a mission file without planning it (its start and end configurations' clearance too)."""
    from hyperik.planning.plan import check_configurations

    m = _load(mission)
    check_configurations(m)
    env = "free space" if m.environment is None or m.environment.is_empty else "with an environment"
    typer.echo(f"{mission}: valid: {m.name}, {m.chain.dof} DOF, {len(m.nodes)} nodes, {env}")


@app.command()
def plan(
    mission: Path = typer.Argument(..., help="The mission file (YAML)."),
    out: Path | None = typer.Option(None, "--out", help="Output folder (default results/<mission name>)."),
    quiet: bool = typer.Option(False, "--quiet", help="No progress bar and no summary lines."),
    no_report: bool = typer.Option(False, "--no-report", help="Skip the plots and report.html."),
    no_animation: bool = typer.Option(False, "--no-animation", help="Skip the animation of the motion."),
) -> None:
    """Plan a mission: IK per node, timing, whole-path checks; write CSV, plots and an HTML report.

    Exit status 0 on success, 1 when the plan fails (the reason on stderr; diagnostics in <out>.failed, an
    earlier result in <out> untouched), 2 for an invalid mission.
    """
    from hyperik.planning.output import write_plan
    from hyperik.planning.plan import plan_mission

    m = _load(mission)
    dest = out if out is not None else Path("results") / m.name
    show = not quiet and sys.stderr.isatty()
    if show:
        from rich.progress import Progress

        with Progress(transient=True) as bar:
            task = bar.add_task("nodes", total=None)

            def progress(stage: str, done: int, total: int) -> None:
                bar.update(task, description=stage, completed=done, total=total)

            result = plan_mission(m, progress)
    else:
        result = plan_mission(m)
    written = write_plan(result, dest, mission.read_text(encoding="utf-8"), with_report=not no_report,
                         animation=not no_animation)
    for mesh in result.meshes:
        for warning in mesh["warnings"]:
            typer.echo(f"hyperik: warning: {warning}", err=True)
    traj = result.trajectory
    if traj is not None and m.timing.mode == "schedule":
        for name, ratio in (("velocity", traj.max_velocity_ratio), ("acceleration", traj.max_acceleration_ratio)):
            if ratio > 1.0:
                typer.echo(
                    f"hyperik: warning: the schedule exceeds the joint {name} limit by {100 * (ratio - 1):.1f}%",
                    err=True,
                )
    if not result.success:
        typer.echo(f"hyperik: plan failed: {result.reason}", err=True)
        typer.echo(f"hyperik: diagnostics in {written}", err=True)
        raise typer.Exit(1)
    if not quiet:
        clear = result.min_clearance_dense_m
        clear_txt = "no environment" if clear == float("inf") else f"min clearance {1e3 * clear:.1f} mm"
        typer.echo(
            f"{m.name}: planned {len(result.nodes)} nodes ({sum(n.inserted for n in result.nodes)} inserted), "
            f"{traj.duration_s:.2f} s, {clear_txt}, max tool deviation {1e3 * result.max_path_deviation_m:.2f} mm"
        )
        typer.echo(f"results in {written}")
