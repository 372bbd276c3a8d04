"""``hyperik plan`` and ``hyperik validate``: missions from the shell."""

from __future__ import annotations

import sys
from pathlib import Path

import typer

from hyperik.cli.app import app, interrupted_says, quiet_notices


@app.command()
def validate(mission: Path = typer.Argument(..., help="The mission file (YAML), or a sweep file.")) -> None:
    """Check a mission file without planning it (its start and end configurations' clearance too); a sweep
    file, every case of it as a mission."""
    from hyperik.mission import load_mission
    from hyperik.mission.load import read_yaml
    from hyperik.planning.nodes import check_configurations
    from hyperik.sweep.spec import is_sweep_file

    if is_sweep_file(read_yaml(mission)):
        from hyperik.sweep.spec import load_sweep, validate_cases

        sweep = load_sweep(mission)
        cases = sweep.cases()
        validate_cases(sweep, cases)
        typer.echo(f"{mission}: a valid sweep file: {len(cases)} cases of {sweep.mission_name} "
                   f"({', '.join(sweep.keys)}); run it with: hyperik sweep {mission}")
        return
    m = load_mission(mission)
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

    Every message goes to stderr: the progress bar on a terminal, or else a line when planning starts and one
    when the kernels start compiling; then the summary line.  Exit status 0 on success, 1 when the plan fails
    (the reason on stderr; diagnostics in <out>.failed, an earlier result in <out> untouched), 2 for an
    invalid mission, 130 when interrupted (nothing written).
    """
    from hyperik.report import ahead

    quiet_notices(quiet)
    report = None if no_report else ahead.start()  # the report's imports on the other core meanwhile
    try:
        _plan(mission, out, quiet, no_report, no_animation, report)
    finally:
        if report is not None:
            report.stop()


def _plan(mission: Path, out: Path | None, quiet: bool, no_report: bool, no_animation: bool, report) -> None:
    from hyperik import jit
    from hyperik.mission import load_mission
    from hyperik.planning import compile as first_compile
    from hyperik.planning.output import start_scene_stl, write_plan
    from hyperik.planning.plan import plan_mission

    with interrupted_says("nothing was written"):
        cold = not jit.kernels_cached()
        m = load_mission(mission)
        first_compile.begin(m, cold)  # a first compile on both cores
        dest = out if out is not None else Path("results") / m.name
        kept = f"{dest} is as it was" if dest.exists() else "nothing was written"
        bar = not quiet and sys.stderr.isatty()
        if not quiet and not bar:  # a log file: say that it started (the compile notice follows, if any)
            typer.echo(f"hyperik: planning {m.name} ({len(m.nodes)} nodes, {m.chain.dof} DOF) into {dest}",
                       err=True)
        scene = start_scene_stl(m)  # built beside the plan, on the other core
        try:
            with interrupted_says(f"the plan was not finished and {kept}"):
                result = _plan_with_bar(m) if bar else plan_mission(m)
            with interrupted_says(f"the plan's files were not written and {kept}"):
                t0 = jit.work_clock()
                written = write_plan(result, dest, mission.read_text(encoding="utf-8"), with_report=not no_report,
                                     animation=not no_animation, scene=scene, report_ahead=report)
                writing_s = jit.work_clock() - t0
        finally:
            if scene is not None:
                scene.stop()
    for mesh in result.meshes:
        for warning in mesh["warnings"]:
            typer.echo(f"hyperik: warning: {warning}", err=True)
    traj = result.trajectory
    if traj is not None and m.timing.mode == "schedule":
        for name, ratio in (("velocity", traj.max_velocity_ratio), ("acceleration", traj.max_acceleration_ratio)):
            if ratio > 1.0:
                beyond = f"the schedule exceeds the joint {name} limit by {100 * (ratio - 1):.1f}%"
                typer.echo(f"hyperik: warning: {beyond}", err=True)
    if not result.success:
        typer.echo(f"hyperik: plan failed: {result.reason}", err=True)
        typer.echo(f"hyperik: diagnostics in {written} (the whole account in failure.txt)", err=True)
        raise typer.Exit(1)
    if not quiet:
        typer.echo(summary_line(result, writing_s, with_report=not no_report), err=True)
        typer.echo(f"results in {written}", err=True)


def summary_line(result, writing_s: float, with_report: bool) -> str:
    """The line a successful plan ends with."""
    clear = result.min_clearance_dense_m
    clear_txt = "no environment" if clear == float("inf") else f"min clearance {1e3 * clear:.1f} mm"
    compiled = f" (and {result.compile_s:.0f} s compiling the kernels, once)" if result.compile_s >= 0.5 else ""
    files = "files and report" if with_report else "files"
    inserted = sum(n.inserted for n in result.nodes)
    return (f"{result.mission.name}: {len(result.nodes)} nodes ({inserted} inserted), a motion of "
            f"{result.trajectory.duration_s:.2f} s; planned in {result.planning_s:.2f} s{compiled}, {files} in "
            f"{writing_s:.2f} s; {clear_txt}, max tool deviation {1e3 * result.max_path_deviation_m:.2f} mm")


def _plan_with_bar(m):
    from rich.console import Console
    from rich.progress import Progress

    from hyperik.planning.plan import plan_mission

    # Redrawn when the plan reports progress, not by rich's refresh thread: with no other thread running, the
    # sampling planner's calls run in forked children (hyperik.planning.sampling), as in a --quiet run.
    with Progress(console=Console(stderr=True), transient=True, auto_refresh=False) as bar:
        task = bar.add_task("nodes", total=None)

        def progress(stage: str, done: int, total: int) -> None:
            bar.update(task, description=stage, completed=done, total=total, refresh=True)

        return plan_mission(m, progress)
