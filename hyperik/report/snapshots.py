"""``snapshots.png``: the arm at each node, one 3-D panel per node, put together into one picture.

Every panel is the plan's still view (:mod:`hyperik.report.stage`: the environment, the tool's path, the
labelled node targets, drawn once) with the arm at that node, the node's tool direction and a heading; the
panels are laid out in a grid under a strip with the title and what the marks mean.  The arm is drawn about as
thick as its envelope and coloured by its clearance there (red below the margin, orange within twice the
margin), on top of the scene.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from mpl_toolkits.mplot3d.art3d import Line3DCollection

from hyperik.dynamics.poses import to_inertial
from hyperik.errors import InvalidInputError
from hyperik.kinematics.chain import Chain, forward_kinematics
from hyperik.report import stage as st
from hyperik.report.png import figure, rendered
from hyperik.report.view3d import ARM_COLOUR, clearance_colour, clearance_text

HEADING_IN = 0.62
DIRECTION_COLOUR, TIP_COLOUR, JOINT_COLOUR = "#b7791f", "#e53e3e", "#1a365d"


@dataclass(frozen=True)
class Picture:
    """A picture put together from several renderings: its pixels (H, W, 3) uint8 and its title."""

    rgb: np.ndarray
    title: str


def _arrow_segments(start: np.ndarray, direction: np.ndarray, length: float) -> np.ndarray:
    """The shaft and the two strokes of an arrow head (3, 2, 3) from ``start`` along ``direction``."""
    k = direction / max(float(np.linalg.norm(direction)), 1e-300)
    tip = start + length * k
    side = np.cross(k, [0.0, 0.0, 1.0] if abs(k[2]) < 0.9 else [1.0, 0.0, 0.0])
    side /= np.linalg.norm(side)
    back = tip - 0.3 * length * k
    return np.array([[start, tip], [tip, back + 0.15 * length * side], [tip, back - 0.15 * length * side]])


def plot_snapshots(chain: Chain, node_q_rad, labels: tuple[str, ...] = (), node_t_s=None,
                   link_radius_m: float | None = None, scene_vertices_m=None, scene_faces=None, p_target=None,
                   p_path=None, max_panels: int = 12, title: str = "The arm at the nodes", k_target=None,
                   inserted=None, clearance_m=None, margin_m: float | None = None,
                   stage: st.Stage | None = None, node_poses=None) -> Picture:
    """3-D views of the arm at each node (at most ``max_panels``, evenly chosen, when there are more).

    ``node_q_rad`` (K, n) rad (a row of NaN: no solution, the panel says so); the arm is the polyline U1..UM, T
    from forward kinematics, drawn about as thick as ``2 * link_radius_m``; the scene (``scene_vertices_m``
    (V, 3) m, ``scene_faces`` (F, 3) indices, base frame); ``p_target`` (K, 3) the node targets (stars) with
    their directions ``k_target`` (K, 3) (the panel's own, an arrow), ``p_path`` (S, 3) the end point's path,
    ``inserted`` (K,) bool the nodes the planner added, ``clearance_m`` (K,) m the arm's clearance at each node
    (its colour) with the ``margin_m``.  ``stage``: the still view to draw on (by default one of these
    arrays, :func:`hyperik.report.stage.build_stage`).  ``node_poses`` (K, 7): the pose of a floating base at
    each node in the inertial frame (position m, quaternion w x y z): the arm is drawn there, with the base's
    place, and everything else is given in that frame.  Equal scales on the three axes.
    """
    q = np.asarray(node_q_rad, dtype=float)
    if q.ndim != 2 or q.shape[1] != chain.dof:
        raise InvalidInputError(f"node_q_rad: expected shape (K, {chain.dof}), got {q.shape}")
    k_nodes = q.shape[0]
    if k_nodes == 0:
        raise InvalidInputError("node_q_rad: no nodes to draw")
    solved = np.all(np.isfinite(q), axis=1)
    points = np.full((k_nodes, chain.n_ujoints + 1, 3), np.nan)
    if np.any(solved):
        points[solved] = forward_kinematics(chain, q[solved]).p_base_points
    poses = None if node_poses is None else np.asarray(node_poses, dtype=float).reshape(k_nodes, 7)
    if poses is not None and np.any(solved):
        points[solved] = to_inertial(poses[solved], points[solved])
    targets = None if p_target is None else np.asarray(p_target, dtype=float).reshape(-1, 3)
    directions = None if k_target is None else np.asarray(k_target, dtype=float).reshape(-1, 3)
    added = np.zeros(k_nodes, bool) if inserted is None else np.asarray(inserted, bool).reshape(-1)
    clearance = np.full(k_nodes, np.nan) if clearance_m is None else np.asarray(clearance_m, float).reshape(-1)
    if stage is None:
        stage = st.build_stage(chain, points[solved], targets, tuple(labels), added, p_path, scene_vertices_m,
                               scene_faces, link_radius_m)
    ax, width = stage.ax, stage.arm_width_pt
    arm, = ax.plot([], [], [], lw=width, solid_capstyle="round", solid_joinstyle="round", alpha=0.95,
                   marker="o", ms=max(3.0, 0.5 * width), mfc=JOINT_COLOUR, mec="none", animated=True)
    tip, = ax.plot([], [], [], ls="none", marker="o", ms=5, color=TIP_COLOUR, animated=True)
    base, = ax.plot([], [], [], ls="none", marker="s", ms=7, color="0.2", animated=True)  # where it floats
    arrow = Line3DCollection([], colors=DIRECTION_COLOUR, linewidths=2.0, animated=True)
    ax.add_collection3d(arrow, autolim=False)

    pick = np.unique(np.round(np.linspace(0, k_nodes - 1, min(k_nodes, max_panels))).astype(int))
    panels = []
    try:
        for i in pick:
            drawn = []
            if targets is not None and directions is not None and i < min(len(targets), len(directions)):
                arrow.set_segments(_arrow_segments(targets[i], directions[i], 0.25 * stage.half))
                drawn.append(arrow)
            if solved[i]:
                colour = clearance_colour(float(clearance[i]), margin_m)
                arm.set_data_3d(*points[i].T)
                arm.set_color(colour)
                arm.set_markerfacecolor(JOINT_COLOUR)
                tip.set_data_3d(*points[i][-1:].T)
                drawn += [arm, tip]
                line = clearance_text(float(clearance[i]), margin_m) if np.isfinite(clearance[i]) else ""
            else:
                colour, line = "#c0392b", "no solution at this node"
            if poses is not None:  # the floating base where it is at this node
                base.set_data_3d(*poses[i, None, :3].T)
                drawn.append(base)
            name = labels[i] if i < len(labels) else str(i + 1)
            when = f", t = {node_t_s[i]:.2f} s" if node_t_s is not None else ""
            heading = f"node {name}{' (inserted)' if added[i] else ''}{when}"
            picture = stage.picture(drawn, heading, line, colour if colour != ARM_COLOUR else "#262626")
            panels.append(np.asarray(picture))
    finally:
        for artist in (arm, tip, base, arrow):
            artist.remove()

    ncols = 2 if len(pick) in (2, 4) else min(3, len(pick))
    nrows = math.ceil(len(pick) / ncols)
    shown = f" ({len(pick)} of {k_nodes} nodes)" if len(pick) < k_nodes else ""
    full_title = title + shown
    h, w = panels[0].shape[:2]
    grid = np.full((nrows * h, ncols * w, 3), 255, np.uint8)
    for slot, panel in enumerate(panels):
        r, c = divmod(slot, ncols)
        grid[r * h:(r + 1) * h, c * w:(c + 1) * w] = panel
    return Picture(np.vstack([_heading(full_title, ncols * w, margin_m is not None), grid]), full_title)


def _heading(title: str, width_px: int, with_margin: bool) -> np.ndarray:
    """The strip above the panels (H, ``width_px``, 3): the title and what the marks mean."""
    fig = figure(width_px / st.DPI, HEADING_IN, dpi=st.DPI)
    fig.text(0.5, 0.68, title, ha="center", va="center", fontsize=13, fontweight="bold")
    key = ("arm blue: clear" + ("; orange: within twice the clearance margin; red: below it" if with_margin else "")
           + ".   ★ node target (numbered), arrow: its tool direction, red dot: the tool point, square: the base")
    fig.text(0.5, 0.2, key, ha="center", va="center", fontsize=9, color="0.3")
    return rendered(fig)[:, :width_px]
