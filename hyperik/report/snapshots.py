"""``snapshots.png``: the arm at each node, one 3-D panel per node, the environment in every panel.

Every panel shares the view (:mod:`hyperik.report.view3d`), so the still part, the axes with the scene, the
tool's path and the base, is drawn once; each panel only adds its arm, its target and its title on a copy of
that (matplotlib's blitting), and the panels are put together with a heading strip into one picture.  The arm
is drawn about as thick as its envelope and coloured by its clearance there (red below the margin, orange
within twice the margin), on top of the scene.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection

from hyperik.errors import InvalidInputError
from hyperik.kinematics.chain import Chain, forward_kinematics
from hyperik.report.png import figure, rendered
from hyperik.report.view3d import (
    AZIMUTH_DEG,
    ELEVATION_DEG,
    clearance_colour,
    clearance_text,
    scene_polygons,
    view_cube,
)

PANEL_IN = 5.6  # each panel's side
HEADING_IN = 0.62
SCENE_ALPHA = 0.6
TARGET_COLOUR, DIRECTION_COLOUR, TIP_COLOUR, JOINT_COLOUR = "#d69e2e", "#b7791f", "#e53e3e", "#1a365d"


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
                   inserted=None, clearance_m=None, margin_m: float | None = None) -> Picture:
    """3-D views of the arm at each node (at most ``max_panels``, evenly chosen, when there are more).

    ``node_q_rad`` (K, n) rad (a row of NaN: no solution, the panel says so); the arm is the polyline U1..UM, T
    from forward kinematics, drawn about as thick as ``2 * link_radius_m``; the scene (``scene_vertices_m``
    (V, 3) m, ``scene_faces`` (F, 3) indices, base frame); ``p_target`` (K, 3) the node targets (stars) with
    their directions ``k_target`` (K, 3) (arrows), ``p_path`` (S, 3) the end point's path, ``inserted`` (K,)
    bool the nodes the planner added, ``clearance_m`` (K,) m the arm's clearance at each node (its colour) with
    the ``margin_m``.  Equal scales on the three axes.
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
    targets = None if p_target is None else np.asarray(p_target, dtype=float).reshape(-1, 3)
    directions = None if k_target is None else np.asarray(k_target, dtype=float).reshape(-1, 3)
    added = np.zeros(k_nodes, bool) if inserted is None else np.asarray(inserted, bool).reshape(-1)
    clearance = np.full(k_nodes, np.nan) if clearance_m is None else np.asarray(clearance_m, float).reshape(-1)
    path = None if p_path is None else np.asarray(p_path, dtype=float).reshape(-1, 3)
    verts = None if scene_vertices_m is None else np.asarray(scene_vertices_m, dtype=float).reshape(-1, 3)
    centre, half = view_cube(chain, [points, targets, path], verts)

    fig = figure(PANEL_IN, PANEL_IN)
    ax = fig.add_axes((0.02, 0.0, 0.9, 0.93), projection="3d")
    if verts is not None and scene_faces is not None:
        tri, rgba = scene_polygons(verts, np.asarray(scene_faces, dtype=int).reshape(-1, 3), centre, half,
                                   SCENE_ALPHA)
        if len(tri):
            ax.add_collection3d(Poly3DCollection(tri, facecolors=rgba, edgecolors="none", axlim_clip=True))
    if path is not None and len(path):
        ax.plot(*path.T, color="0.3", lw=1.0, alpha=0.85, axlim_clip=True)
    ax.plot([0], [0], [0], ls="none", marker="s", ms=8, color="0.2")
    for setter, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre, strict=True):
        setter(c - half, c + half)
    ax.set_box_aspect((1, 1, 1), zoom=0.95)
    for axis, name in zip((ax.set_xlabel, ax.set_ylabel, ax.set_zlabel), ("x (m)", "y (m)", "z (m)"), strict=True):
        axis(name, fontsize=9, labelpad=-1)
    ax.tick_params(labelsize=8, pad=-1)
    ax.view_init(elev=ELEVATION_DEG, azim=AZIMUTH_DEG)

    # Points per metre on the panel: the cube's projection spans about 1.8 of its side across the axes.
    pt_per_m = 0.9 * 0.95 * PANEL_IN * 72 / (2 * half * 1.8)
    width = float(np.clip(2 * (link_radius_m or 0.01) * pt_per_m, 1.5, 22.0))
    arm, = ax.plot([], [], [], lw=width, solid_capstyle="round", solid_joinstyle="round", alpha=0.95,
                   marker="o", ms=max(3.0, 0.5 * width), mfc=JOINT_COLOUR, mec="none", animated=True)
    star, = ax.plot([], [], [], ls="none", marker="*", ms=15, mfc=TARGET_COLOUR, mec="0.2", animated=True)
    tip, = ax.plot([], [], [], ls="none", marker="o", ms=5, color=TIP_COLOUR, animated=True)
    arrow = Line3DCollection([], colors=DIRECTION_COLOUR, linewidths=2.0, animated=True)
    ax.add_collection3d(arrow, autolim=False)
    heading = fig.text(0.5, 0.965, "", ha="center", va="center", fontsize=11, animated=True)
    missing = fig.text(0.5, 0.5, "", ha="center", color="#c0392b", fontsize=11, animated=True)
    fig.canvas.draw()
    background = fig.canvas.copy_from_bbox(fig.bbox)

    pick = np.unique(np.round(np.linspace(0, k_nodes - 1, min(k_nodes, max_panels))).astype(int))
    panels = []
    for i in pick:
        fig.canvas.restore_region(background)
        drawn = [heading]
        if solved[i]:
            arm.set_data_3d(*points[i].T)
            arm.set_color(clearance_colour(float(clearance[i]), margin_m))
            arm.set_markerfacecolor(JOINT_COLOUR)
            drawn.append(arm)
        else:
            missing.set_text("no solution at this node")
            drawn.append(missing)
        if targets is not None and i < len(targets):
            if directions is not None and i < len(directions):
                arrow.set_segments(_arrow_segments(targets[i], directions[i], 0.25 * half))
                arrow.do_3d_projection()  # (the axes project their collections only when they draw)
                drawn.append(arrow)
            star.set_data_3d(*targets[i:i + 1].T)
            drawn.append(star)
        if solved[i]:  # the tool point on its target's star
            tip.set_data_3d(*points[i][-1:].T)
            drawn.append(tip)
        name = labels[i] if i < len(labels) else str(i + 1)
        when = f", t = {node_t_s[i]:.2f} s" if node_t_s is not None else ""
        extra = " (inserted)" if added[i] else ""
        clear = f", {clearance_text(float(clearance[i]), None)}" if solved[i] and np.isfinite(clearance[i]) else ""
        heading.set_text(f"node {name}{extra}{when}{clear}")
        for artist in drawn:
            (fig if artist in (heading, missing) else ax).draw_artist(artist)
        panels.append(np.asarray(fig.canvas.buffer_rgba())[..., :3].copy())

    ncols = 2 if len(pick) in (2, 4) else min(3, len(pick))
    nrows = math.ceil(len(pick) / ncols)
    shown = f" ({len(pick)} of {k_nodes} nodes)" if len(pick) < k_nodes else ""
    full_title = title + shown
    h, w = panels[0].shape[:2]
    grid = np.full((nrows * h, ncols * w, 3), 255, np.uint8)
    for slot, panel in enumerate(panels):
        r, c = divmod(slot, ncols)
        grid[r * h:(r + 1) * h, c * w:(c + 1) * w] = panel
    return Picture(np.vstack([_heading(full_title, ncols * PANEL_IN, margin_m is not None), grid]), full_title)


def _heading(title: str, width_in: float, with_margin: bool) -> np.ndarray:
    """The strip above the panels: the title and what the marks mean."""
    fig = figure(width_in, HEADING_IN)
    fig.text(0.5, 0.68, title, ha="center", va="center", fontsize=13, fontweight="bold")
    key = ("blue arm: clear" + ("; orange: within twice the clearance margin; red: below it" if with_margin else "")
           + ";  ★ target, with its tool direction;  red dot: the tool point;  square: the base")
    fig.text(0.5, 0.2, key, ha="center", va="center", fontsize=9, color="0.3")
    return rendered(fig)
