"""``hyperik export-urdf``: the arm of a mission, or one described by options, as a URDF file."""

from __future__ import annotations

import math
from pathlib import Path

import typer

from hyperik.cli.app import app
from hyperik.cli.parse import options_named
from hyperik.errors import InvalidInputError

EFFORT_HELP = "Nominal torque limit, N m (default 50)."  # hyperik.kinematics.urdf.DEFAULT_EFFORT_N_M


def _positive(option: str, value: float | None) -> None:
    if value is not None and not (math.isfinite(value) and value > 0):
        raise InvalidInputError(f"{option}: must be a positive finite number, got {value:g}")


@app.command("export-urdf")
def export_urdf(
    mission: Path | None = typer.Argument(None, help="A mission file (YAML): its manipulator block."),
    out: Path = typer.Option(..., "-o", "--out", help="The URDF file to write."),
    dof: int | None = typer.Option(None, "--dof", help="Without a mission: joints n (even, 4..400)."),
    link_length: float | None = typer.Option(
        None, "--link-length", help="Without a mission: link length (m)."),
    link_radius: float | None = typer.Option(None, "--link-radius", help="Link radius (m), default 0.15 L."),
    joint_limit_deg: float | None = typer.Option(None, "--joint-limit-deg", help="Joint limit, +/-deg (90)."),
    max_velocity_deg_s: float | None = typer.Option(
        None, "--max-velocity-deg-s", help="Speed limit of every joint, deg/s (10)."),
    effort: float | None = typer.Option(None, "--effort-nm", help=EFFORT_HELP),
) -> None:
    """Write the arm as URDF: joints q1..qn as hyperik's DH model, capsule links, a base and a tool frame.

    Give a mission file, or --dof and --link-length (with the optional --link-radius, --joint-limit-deg,
    --max-velocity-deg-s).  Exit status 2 for bad input.
    """
    from hyperik.kinematics.chain import Chain
    from hyperik.kinematics.urdf import DEFAULT_EFFORT_N_M, UrdfArm, write_urdf

    effort = DEFAULT_EFFORT_N_M if effort is None else effort
    _positive("--effort-nm", effort)
    options = (("--dof", dof), ("--link-length", link_length), ("--link-radius", link_radius),
               ("--joint-limit-deg", joint_limit_deg), ("--max-velocity-deg-s", max_velocity_deg_s))
    if mission is not None:
        given = [name for name, value in options if value is not None]
        if given:
            raise InvalidInputError(f"{given[0]}: give either a mission file or the arm's options, not both")
        from hyperik.kinematics.urdf import arm_from_mission
        from hyperik.mission import load_mission

        arm = arm_from_mission(load_mission(mission), effort)
    else:
        if dof is None or link_length is None:
            raise InvalidInputError("--dof and --link-length: both are needed without a mission file")
        from hyperik.mission.schema import DEFAULT_RADIUS_OVER_LENGTH, ManipulatorSchema

        for option, value in options[1:]:  # (--dof is checked by the chain)
            _positive(option, value)
        defaults = ManipulatorSchema.model_fields  # the mission file's
        if joint_limit_deg is None:
            joint_limit_deg = defaults["joint_limit_deg"].default
        if max_velocity_deg_s is None:
            max_velocity_deg_s = defaults["max_joint_velocity_deg_s"].default
        with options_named({"dof": "--dof", "link_length_m": "--link-length", "joint_limit": "--joint-limit-deg"}):
            chain = Chain(dof, link_length, math.radians(joint_limit_deg))
        radius = DEFAULT_RADIUS_OVER_LENGTH * chain.link_length_m if link_radius is None else link_radius
        speed = math.radians(max_velocity_deg_s)
        if radius >= chain.link_length_m:
            raise InvalidInputError(
                f"--link-radius: must be less than the link length {chain.link_length_m:g} m, got {radius:g}"
            )
        arm = UrdfArm(chain, radius, speed, effort)
    write_urdf(out, arm)
    typer.echo(f"{out}: {arm.chain.dof} joints q1..q{arm.chain.dof}, link {arm.chain.link_length_m:g} m, "
               f"radius {arm.link_radius_m:g} m")
