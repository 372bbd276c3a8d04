"""The report of a plan on a free-floating base: the base's pose moves the arm into the inertial frame (where
the environment is) in the 3-D pictures, draws the base's axes, and is plotted (``base_motion.png``)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from matplotlib.figure import Figure

from hyperik.dynamics.poses import pose_matrices, rotation_vectors_rad, to_inertial
from hyperik.kinematics.chain import forward_kinematics
from hyperik.report.plan_files import PlanFiles
from hyperik.report.plots import NodeMarks, _check_series, _figure, _finish, _key

AXIS_COLOURS = ("#c53030", "#2f855a", "#2b6cb0")  # the base's x, y, z axes
BASE_MOTION = "base_motion.png"  # the picture a floating base adds to the report


def floats(plan: PlanFiles) -> bool:
    return plan.trajectory.base_poses is not None


def node_rows(plan: PlanFiles) -> np.ndarray:
    """The trajectory row of each node (the sample at or just before its time)."""
    t = plan.trajectory.t_s
    return np.clip(np.searchsorted(t, plan.nodes.t_s, side="right") - 1, 0, max(t.size - 1, 0))


def arms_at(plan: PlanFiles, rows: np.ndarray, q_rad: np.ndarray) -> np.ndarray:
    """(F, M+1, 3) the arm's points U1..UM, T of joints ``q_rad`` (F, n) at trajectory ``rows`` (F,), in the
    inertial frame where the base floats."""
    points = forward_kinematics(plan.chain, q_rad).p_base_points
    if not floats(plan) or len(rows) == 0:
        return points
    return to_inertial(plan.trajectory.base_poses[rows], points)


def node_arms(plan: PlanFiles) -> np.ndarray:
    """(K, M+1, 3) the arm's points U1..UM, T at each node as drawn (NaN rows: no solution)."""
    nodes, solved = plan.nodes, plan.nodes.solved
    arms = np.full((nodes.count, plan.chain.n_ujoints + 1, 3), np.nan)
    if np.any(solved):
        arms[solved] = arms_at(plan, node_rows(plan)[solved], nodes.q_rad[solved])
    return arms


def tool_path(plan: PlanFiles) -> np.ndarray:
    """(S, 3) the tool's path (inertial where the base floats)."""
    return plan.trajectory.p_inertial_tip if floats(plan) else plan.trajectory.p_base_tip


def node_targets(plan: PlanFiles) -> tuple[np.ndarray, np.ndarray]:
    """The nodes' targets (K, 3) and directions (K, 3), inertial where the base floats."""
    nodes = plan.nodes
    if not floats(plan) or plan.trajectory.samples == 0:
        return nodes.p_target, nodes.k_target
    T = pose_matrices(np.ascontiguousarray(plan.trajectory.base_poses[node_rows(plan)]))
    return (np.einsum("kij,kj->ki", T[:, :3, :3], nodes.p_target) + T[:, :3, 3],
            np.einsum("kij,kj->ki", T[:, :3, :3], nodes.k_target))


def base_marks(plan: PlanFiles, rows: np.ndarray, length_m: float) -> np.ndarray:
    """(F, P, 3) the base at trajectory ``rows``: its origin and, where it floats, the tips of its x, y, z
    axes of ``length_m`` (P = 4); a fixed base's origin alone (P = 1)."""
    rows = np.asarray(rows, dtype=int).reshape(-1)
    if not floats(plan):
        return np.zeros((rows.size, 1, 3))
    T = pose_matrices(np.ascontiguousarray(plan.trajectory.base_poses[rows]))
    origin = T[:, :3, 3]
    return np.concatenate([origin[:, None], origin[:, None] + length_m * np.swapaxes(T[:, :3, :3], 1, 2)], axis=1)


def base_figures(plan: PlanFiles, marks: NodeMarks | None) -> dict[str, Callable[[], Figure]]:
    """The time plots a floating base adds to the report, by file name, each drawn when called."""
    if not floats(plan):
        return {}
    traj = plan.trajectory
    return {BASE_MOTION: lambda: plot_base_motion(traj.t_s, traj.base_poses, marks,
                                                  title=f"The free-floating base: {plan.mission_name}")}


def plot_base_motion(t_s, poses, marks: NodeMarks | None = None, title: str = "The free-floating base") -> Figure:
    """The base's attitude (rotation vector and angle, deg) and position (mm) against time; ``poses`` (S, 7)
    position m, quaternion w x y z."""
    t, p = _check_series(t_s, "poses", poses, 7)
    rotation = np.degrees(rotation_vectors_rad(np.ascontiguousarray(p[:, 3:])))
    angle = np.linalg.norm(rotation, axis=1)
    ax_a, ax_p = _figure(10, 6.4, rows=2)
    for j, name in enumerate("xyz"):
        ax_a.plot(t, rotation[:, j], color=AXIS_COLOURS[j], lw=1.6, label=f"rotation about {name}")
        ax_p.plot(t, 1e3 * p[:, j], color=AXIS_COLOURS[j], lw=1.6, label=name)
    ax_a.plot(t, angle, color="0.2", lw=1.2, ls="--", label="angle")
    ax_p.plot(t, 1e3 * np.linalg.norm(p[:, :3], axis=1), color="0.2", lw=1.2, ls="--", label="distance")
    ax_a.set_ylabel("base attitude (deg)")
    ax_p.set_ylabel("base position (mm)")
    for ax in (ax_a, ax_p):
        ax.grid(alpha=0.3)
        _key(ax)
    return _finish([ax_a, ax_p], title, marks)
