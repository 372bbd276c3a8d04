"""``hyperik fk`` and ``hyperik solve``: the kinematic core from the shell."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING

import typer

from hyperik.cli.app import app, interrupted_says
from hyperik.cli.parse import float_list, options_named
from hyperik.errors import InvalidInputError

if TYPE_CHECKING:  # the library is imported by the commands that use it: `hyperik --help` stays light
    import numpy as np

    from hyperik.kinematics.chain import Chain
    from hyperik.kinematics.parameters import IKParameters
    from hyperik.kinematics.result import IKResult

DOF = typer.Option(..., "--dof", help="Number of joints n (even, 4..400).")
LINK = typer.Option(..., "--link-length", help="Link length L in metres.")
LIMIT = typer.Option(90.0, "--joint-limit-deg", help="Limit of every joint, +/- degrees.")

# The library's field names in its messages, and the options of fk and solve that give them.
OPTIONS = {
    "dof": "--dof", "link_length_m": "--link-length", "joint_limit": "--joint-limit-deg", "psi": "--psi-deg",
    "rho": "--rho", "rho_target": "--rho-target", "position": "--position", "direction": "--direction",
}


def _chain(dof: int, link_length: float, joint_limit_deg: float) -> Chain:
    import numpy as np

    from hyperik.kinematics.chain import Chain

    with options_named(OPTIONS):
        return Chain(dof, link_length, np.radians(joint_limit_deg))


@app.command()
def fk(
    dof: int = DOF,
    link_length: float = LINK,
    joints_deg: str = typer.Option(..., "--joints-deg", help="n joint angles in degrees, comma-separated."),
    joint_limit_deg: float = LIMIT,
    as_json: bool = typer.Option(False, "--json", help="Print JSON: position, direction, joint_positions."),
) -> None:
    """Forward kinematics: end point, end direction and joint positions for given joint angles."""
    import numpy as np

    from hyperik.kinematics.chain import forward_kinematics

    chain = _chain(dof, link_length, joint_limit_deg)
    q = np.radians(float_list(joints_deg, "--joints-deg"))
    if q.size != chain.dof:
        raise InvalidInputError(f"--joints-deg: expected {chain.dof} joint angles for --dof {chain.dof}, got {q.size}")
    pose = forward_kinematics(chain, q)  # (finite, one per joint: nothing it could refuse)
    if as_json:
        out = {"position": pose.p_base_tip.tolist(), "direction": pose.k_base_tip.tolist(),
               "joint_positions": pose.p_base_points.tolist()}
        typer.echo(json.dumps(out, indent=2))
        return
    typer.echo(f"position (m):  {_fmt(pose.p_base_tip)}")
    typer.echo(f"direction:     {_fmt(pose.k_base_tip)}")
    for j, p in enumerate(pose.p_base_points):
        name = f"U{j + 1}" if j < chain.n_ujoints else "T"
        typer.echo(f"{name:>4}  {_fmt(p)}")


def _fmt(v: np.ndarray) -> str:
    return "  ".join(f"{x:+.9f}" for x in v)


def _params(chain: Chain, psi_deg: str | None, rho: str | None, rho_target: float) -> IKParameters:
    """The IK parameters of the options, their counts checked against the arm's groups."""
    import numpy as np

    from hyperik.kinematics.parameters import IKParameters

    psi = tuple(np.radians(float_list(psi_deg, "--psi-deg"))) if psi_deg else (0.0,)
    rhos = tuple(float_list(rho, "--rho")) if rho else (1.7,)
    with options_named(OPTIONS):
        params = IKParameters(psi_rad=psi[0] if len(psi) == 1 else psi,
                              rho=rhos[0] if len(rhos) == 1 else rhos, rho_target=rho_target)
        params.arm_shape(chain.layout.n_groups)
    return params


def _result_json(r: IKResult) -> dict:
    import numpy as np

    return {
        "success": r.success,
        "joints_rad": None if r.q_rad is None else r.q_rad.tolist(),
        "joints_deg": None if r.q_rad is None else np.degrees(r.q_rad).tolist(),
        "position_error_m": None if not np.isfinite(r.position_error_m) else r.position_error_m,
        "direction_error_rad": None if not np.isfinite(r.direction_error_rad) else r.direction_error_rad,
        "reason": r.reason,
        "parameters": None if r.parameters is None else r.parameters.to_dict(),
        "solve_time_s": r.solve_time_s,
        "attempts": r.attempts,
    }


@app.command("solve")
def solve_cmd(
    dof: int = DOF,
    link_length: float = LINK,
    position: str | None = typer.Option(None, "--position", help="Target end point x,y,z in metres."),
    direction: str | None = typer.Option(None, "--direction", help="Target end direction kx,ky,kz."),
    targets: Path | None = typer.Option(None, "--targets", help="Batch: CSV with the header x,y,z,kx,ky,kz."),
    out: Path | None = typer.Option(None, "--out", help="Batch: where to write the solutions CSV."),
    psi_deg: str | None = typer.Option(None, "--psi-deg", help="Arm angles psi_1..psi_G in degrees (one or G)."),
    rho: str | None = typer.Option(None, "--rho", help="rho_2..rho_G over L (one or G-1 values; default 1.7)."),
    rho_target: float = typer.Option(1.7, "--rho-target", help="Wanted rho_1 = |U1 U3| over L."),
    joint_limit_deg: float = LIMIT,
    no_search: bool = typer.Option(False, "--no-search", help="One attempt with the given parameters only."),
    as_json: bool = typer.Option(False, "--json", help="Print the result as JSON."),
) -> None:
    """Inverse kinematics of one target (--position/--direction) or of a CSV of targets (--targets/--out).

    Exit status 0 when every target is solved, 1 when some are not, 2 for bad input.
    """
    import numpy as np

    from hyperik.cli.targets_csv import read_targets_csv, write_solutions_csv
    from hyperik.kinematics.batch import solve_batch
    from hyperik.kinematics.parameters import Target
    from hyperik.kinematics.solver import solve

    chain = _chain(dof, link_length, joint_limit_deg)
    params = _params(chain, psi_deg, rho, rho_target)
    if targets is not None:
        if position is not None or direction is not None:
            raise InvalidInputError("--targets: give either --targets or --position/--direction, not both")
        if out is None:
            raise InvalidInputError("--out: a batch (--targets) needs --out for the solutions CSV")
        rows = read_targets_csv(targets)
        p = np.array([t.p_base_tip for t in rows]).reshape(-1, 3)
        k = np.array([t.k_base_tip for t in rows]).reshape(-1, 3)
        with interrupted_says(f"nothing was written to {out}"):
            batch = solve_batch(chain, p, k, params, search=not no_search)
            write_solutions_csv(out, batch, chain.dof)
        solved, count = int(np.count_nonzero(batch.success)), len(batch)
        typer.echo(f"{solved} of {count} targets solved in {batch.wall_time_s:.3g} s "
                   f"({1e3 * batch.wall_time_s / count:.3g} ms per target); solutions in {out}", err=True)
        raise typer.Exit(0 if solved == count else 1)
    if position is None or direction is None:
        raise InvalidInputError("--position and --direction: both are needed (or --targets for a batch)")
    with options_named(OPTIONS):
        target = Target(
            np.array(float_list(position, "--position", 3)), np.array(float_list(direction, "--direction", 3))
        )
    with interrupted_says("nothing was solved"):
        result = solve(chain, target, params, search=not no_search)
    if as_json:
        typer.echo(json.dumps(_result_json(result), indent=2))
    elif result.success:
        typer.echo("solved: joints (deg) " + ", ".join(f"{x:.6f}" for x in np.degrees(result.q_rad)))
        typer.echo(f"position error {result.position_error_m:.3e} m, direction error {result.direction_error_rad:.3e} rad")
    else:
        typer.echo(f"not solved: {result.reason}")
    raise typer.Exit(0 if result.success else 1)
