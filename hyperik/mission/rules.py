"""The rules of a mission that relate several keys, checked once every key is valid on its own."""

from __future__ import annotations

import numpy as np

from hyperik.kinematics.attempt import reach
from hyperik.kinematics.layout import Layout
from hyperik.mission.messages import MISSING, Problem
from hyperik.mission.schema import CircleSchema, EnvironmentSchema, IKSchema, MissionSchema, WaypointsSchema


def cross_check(m: MissionSchema) -> list[Problem]:
    problems: list[Problem] = []
    arm = m.manipulator
    groups = Layout(arm.dof // 2).n_groups
    ik = m.ik or IKSchema()
    if ik.psi_deg is not None and len(ik.psi_deg) != groups:
        why = f"expected {groups} values (psi_1..psi_G for {arm.dof} DOF), got {len(ik.psi_deg)}"
        problems.append(("ik.psi_deg", why))
    if ik.rho is not None and len(ik.rho) != groups - 1:
        why = f"expected {max(groups - 1, 0)} values (rho_2..rho_G for {arm.dof} DOF), got {len(ik.rho)}"
        problems.append(("ik.rho", why))
    if arm.link_radius_m is not None and arm.link_radius_m >= arm.link_length_m:
        why = f"must be smaller than link_length_m ({arm.link_length_m:g} m)"
        problems.append(("manipulator.link_radius_m", why))
    if m.environment is not None:
        problems += _environment_problems(m.environment)
    if m.optimize is not None and len(set(m.optimize.variables)) != len(m.optimize.variables):
        problems.append(("optimize.variables", "lists a variable twice"))
    problems += _trajectory_problems(m.trajectory, arm.dof // 2, arm.link_length_m)
    problems += _configuration_problems(m.trajectory, arm.dof, arm.joint_limit_deg)
    problems += _base_problems(m)
    return problems


def _configuration_problems(traj: WaypointsSchema | CircleSchema, dof: int, joint_limit_deg: float
                            ) -> list[Problem]:
    """The start and end configurations: one value per joint, each within the joint limit."""
    problems: list[Problem] = []
    if traj.end == "start" and traj.start is None:
        problems.append(("trajectory.end", "'start' needs trajectory.start"))
    for key in ("start", "end"):
        given = getattr(traj, key)
        if given is None or given == "start":
            continue
        here = f"trajectory.{key}.joints_deg"
        if len(given.joints_deg) != dof:
            problems.append((here, f"expected {dof} values (one per joint), got {len(given.joints_deg)}"))
            continue
        beyond = [(j, x) for j, x in enumerate(given.joints_deg) if abs(x) > joint_limit_deg]
        if beyond:
            j, x = beyond[0]
            more = f" ({len(beyond) - 1} more beyond it)" if len(beyond) > 1 else ""
            why = f"joint {j + 1} is {x:g} deg, beyond the joint limit of +/-{joint_limit_deg:g} deg{more}"
            problems.append((here, why))
    return problems


def _base_problems(m: MissionSchema) -> list[Problem]:
    """A free-floating base needs its mass and inertia and the arm's masses; the quiet-base search needs it."""
    problems: list[Problem] = []
    floating = m.base is not None and m.base.free_floating
    if floating:
        for key in ("mass_kg", "inertia_kgm2"):
            if getattr(m.base, key) is None:
                problems.append((f"base.{key}", f"{MISSING} (with free_floating: true)"))
        links = m.manipulator.link_mass_kg
        n_links = m.manipulator.dof // 2
        if links is None:
            problems.append(("manipulator.link_mass_kg", f"{MISSING} (with base.free_floating: true)"))
        elif isinstance(links, tuple) and len(links) not in (1, n_links):
            why = f"expected one mass or {n_links} (one per link), got {len(links)}"
            problems.append(("manipulator.link_mass_kg", why))
    opt = m.optimize
    if opt is not None and opt.base_attitude and not floating:
        problems.append(("optimize.base_attitude", "needs a free-floating base (base.free_floating: true)"))
    for key in ("base_attitude_weight_m_per_deg", "joint_motion_weight_m_per_deg"):
        if opt is not None and getattr(opt, key) is not None and not opt.base_attitude:
            problems.append((f"optimize.{key}", "used only with base_attitude: true"))
    return problems


def _environment_problems(env: EnvironmentSchema) -> list[Problem]:
    problems: list[Problem] = []
    if env.truss is not None and 2 * env.truss.strut_radius_m >= env.truss.bay_size_m:
        problems.append(("environment.truss.strut_radius_m", "must be less than half of bay_size_m"))
    needs = {"box": ("size_m",), "sphere": ("radius_m",), "cylinder": ("radius_m", "length_m")}
    for i, prim in enumerate(env.primitives):
        for key in ("size_m", "radius_m", "length_m"):
            here = f"environment.primitives[{i}].{key}"
            given = getattr(prim, key) is not None
            if key in needs[prim.kind] and not given:
                problems.append((here, f"required for a {prim.kind}"))
            elif key not in needs[prim.kind] and given:
                problems.append((here, f"not used by a {prim.kind}; remove it"))
    return problems


def _trajectory_problems(traj: WaypointsSchema | CircleSchema, n_ujoints: int, link_length_m: float
                         ) -> list[Problem]:
    problems: list[Problem] = []
    if isinstance(traj, WaypointsSchema):
        if traj.nodes[0].t_s != 0:
            why = f"the first node must be at 0 s, got {traj.nodes[0].t_s:g}"
            problems.append(("trajectory.nodes[0].t_s", why))
        for i in range(1, len(traj.nodes)):
            prev, now = traj.nodes[i - 1].t_s, traj.nodes[i].t_s
            if now <= prev:
                why = f"must be later than the previous node ({prev:g} s), got {now:g}"
                problems.append((f"trajectory.nodes[{i}].t_s", why))
        for i, node in enumerate(traj.nodes):
            why = _reach_problem(node.position_m, node.direction, n_ujoints, link_length_m)
            if why:
                problems.append((f"trajectory.nodes[{i}].position_m", why))
        return problems
    if traj.direction is not None and traj.directions is not None:
        why = "give direction (one for every node) or directions, not both"
        problems.append(("trajectory.directions", why))
    elif traj.direction is None and traj.directions is None:
        problems.append(("trajectory.direction", f"{MISSING} (or directions, one per node)"))
    elif traj.directions is not None and len(traj.directions) != traj.segments + 1:
        why = f"expected {traj.segments + 1} directions (segments + 1), got {len(traj.directions)}"
        problems.append(("trajectory.directions", why))
    else:
        for j, (p, k) in enumerate(zip(*traj.points_and_directions())):
            why = _reach_problem(p, k, n_ujoints, link_length_m)
            if why:
                problems.append(("trajectory.center_m", f"node {j} of the circle: {why}"))
                break
    return problems


def _reach_problem(p: np.ndarray | tuple, k: np.ndarray | tuple, n_ujoints: int, link_length_m: float
                   ) -> str | None:
    """Why the tip of an arm of ``n_ujoints`` links of ``link_length_m`` cannot be at ``p`` (3,) along ``k``
    (3,): the IK's own reach check (:func:`hyperik.kinematics.attempt.reach`)."""
    k = np.asarray(k, dtype=float)
    where, dist = reach(np.asarray(p, dtype=float), k / np.linalg.norm(k), n_ujoints, float(link_length_m))
    arm = n_ujoints * link_length_m
    if where == 1:
        return f"lies {dist:.4g} m from the base, beyond the arm's length {arm:.4g} m"
    if where == 2:
        return (
            f"with this direction the last U-joint would lie {dist:.4g} m from the base, beyond the "
            f"{arm - link_length_m:.4g} m the other links reach"
        )
    return None
