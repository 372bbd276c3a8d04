"""The still 3-D view of a plan that the snapshots and the animation draw their moving parts on, drawn once.

A :class:`Stage` is one figure with one 3-D axes in the view of :mod:`hyperik.report.view3d`: the environment,
the tool's path, the base and every node target (a star; the inserted nodes' smaller) with its label (placed
so that none covers another).  :meth:`Stage.picture` puts moving artists on a copy of it (matplotlib's
blitting) and writes a heading and a line of text above the view with Pillow, in matplotlib's font, which
costs a fraction of a matplotlib text: a picture costs a few milliseconds, so the snapshot panels and the
animation's frames share one drawing of everything else (:func:`plan_stage`).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from matplotlib.font_manager import FontProperties, findfont
from matplotlib.lines import Line2D
from matplotlib.ticker import MaxNLocator
from matplotlib.transforms import IdentityTransform
from mpl_toolkits.mplot3d.art3d import Poly3DCollection
from PIL import Image, ImageDraw, ImageFont

from hyperik.kinematics.chain import Chain, forward_kinematics
from hyperik.report import floating
from hyperik.report.plan_files import PHASES, PlanFiles
from hyperik.report.plots import PHASE_COLOURS
from hyperik.report.png import figure
from hyperik.report.view3d import (
    AZIMUTH_DEG,
    ELEVATION_DEG,
    on_screen,
    place_labels,
    scene_polygons,
    view_cube,
)

SIZE_IN, DPI = (6.4, 5.6), 100
AXES_BOX = (0.0, 0.0, 1.0, 0.88)  # figure fraction: a heading and a line of text above
HEADING_PT, LINE_PT = 11, 10
ZOOM = 1.02  # of the 3-D box in its axes: as large as the tick labels allow
SCENE_ALPHA = 0.55
TARGET_COLOUR = "#d69e2e"
PATH_COLOUR = "0.35"  # the tool's path in the mission (the transfers' in their colours)
MAX_LABELS = 30
TARGET_MARK_PX = 6  # half the size of a target's star on the screen: no label covers it


@dataclass
class Stage:
    """The drawn still view: ``fig`` and its 3-D ``ax``, the pixels of the still view (``background``), the
    view cube (``centre`` (3,) m, ``half`` m) and the arm's line width in points (``arm_width_pt``, about its
    envelope's thickness)."""

    fig: object
    ax: object
    background: object
    centre: np.ndarray
    half: float
    arm_width_pt: float
    labels: tuple = ()  # (patch, mask, corner): the node labels' pixels, written over the moving parts

    def picture(self, artists: list, heading: str = "", line: str = "", colour: str = "#262626") -> Image.Image:
        """The still view with ``artists`` (made with ``animated=True`` on :attr:`ax` or :attr:`fig`) drawn on
        it, ``heading`` (bold) and ``line`` (in ``colour``) written above the view; an RGB image."""
        canvas = self.fig.canvas
        canvas.restore_region(self.background)
        for artist in artists:
            if hasattr(artist, "do_3d_projection"):  # a 3-D collection: projected by the axes' own draw only
                artist.do_3d_projection()
            (self.ax if artist.axes is self.ax else self.fig).draw_artist(artist)
        image = Image.frombytes("RGB", canvas.get_width_height(), canvas.buffer_rgba(), "raw", "RGBX")
        for patch, mask, corner in self.labels:  # no arm hides a node's name
            image.paste(patch, corner, mask)
        width, height = self.fig.bbox.width, self.fig.bbox.height
        if heading:  # the same on many pictures: its patch is made once
            patch, mask = _heading_patch(heading)
            image.paste(patch, (round(0.02 * width), round(0.035 * height - mask.size[1] / 2)), mask)
        if line:  # a new text on every picture: drawn at once
            ImageDraw.Draw(image).text((0.02 * width, 0.085 * height), line, font=_font("normal", LINE_PT),
                                       anchor="lm", fill=colour)
        return image


HEADING_COLOUR = "#1a1a1a"


@lru_cache(maxsize=64)
def _heading_patch(text: str) -> tuple[Image.Image, Image.Image]:
    """``text`` in matplotlib's own bold sans-serif font: a patch of its colour and its 8-bit mask."""
    font = _font("bold", HEADING_PT)
    ascent, descent = font.getmetrics()
    mask = Image.new("L", (round(font.getlength(text)) + 2, ascent + descent), 0)
    ImageDraw.Draw(mask).text((0, 0), text, font=font, fill=255)
    return Image.new("RGB", mask.size, HEADING_COLOUR), mask


@lru_cache(maxsize=4)
def _font(weight: str, size_pt: int) -> ImageFont.FreeTypeFont:
    return ImageFont.truetype(findfont(FontProperties(family="DejaVu Sans", weight=weight)),
                              round(size_pt * DPI / 72))


def plan_stage(plan: PlanFiles, rows: np.ndarray) -> Stage:
    """The still view of a plan folder, its cube holding the arm at the trajectory's ``rows`` and at every
    solved node."""
    traj, nodes, scene = plan.trajectory, plan.nodes, plan.scene
    solved = np.all(np.isfinite(nodes.q_rad), axis=1)
    rows = np.asarray(rows, dtype=int)
    arms = [floating.arms_in_view(plan, r, forward_kinematics(plan.chain, q).p_base_points)  # inertial where
            for r, q in ((rows, traj.q_rad[rows]), (floating.node_rows(plan)[solved], nodes.q_rad[solved]))  # it
            if len(q)]  # floats
    return build_stage(plan.chain, np.concatenate(arms) if arms else np.zeros((0, 1, 3)),
                       floating.node_targets(plan)[0], nodes.label, nodes.inserted, floating.tool_path(plan),
                       None if scene is None else scene.vertices, None if scene is None else scene.faces,
                       plan.number("link_radius_m"), traj.phase_index)


def build_stage(chain: Chain, arms_m: np.ndarray, p_target=None, labels: tuple[str, ...] = (), inserted=None,
                p_path=None, scene_vertices_m=None, scene_faces=None, link_radius_m: float | None = None,
                path_phase=None) -> Stage:
    """Draw the still view of a plan.

    ``arms_m`` (F, M+1, 3) every arm the pictures will show (for the view cube), ``p_target`` (K, 3) the node
    targets with their ``labels`` (K,) and ``inserted`` (K,) bool, ``p_path`` (S, 3) the tool's path, the scene
    (``scene_vertices_m`` (V, 3) m, ``scene_faces`` (F, 3) indices), all in the base frame; ``path_phase``
    (S,) the phase of each path point (its index in :data:`hyperik.report.plan_files.PHASES`): the approach's
    and the retreat's stretches are drawn in their colours (:data:`hyperik.report.plots.PHASE_COLOURS`).
    """
    targets = None if p_target is None else np.asarray(p_target, dtype=float).reshape(-1, 3)
    added = np.zeros(0 if targets is None else len(targets), bool) if inserted is None else np.asarray(inserted, bool)
    path = None if p_path is None else np.asarray(p_path, dtype=float).reshape(-1, 3)
    verts = None if scene_vertices_m is None else np.asarray(scene_vertices_m, dtype=float).reshape(-1, 3)
    centre, half = view_cube(chain, [arms_m, targets, path], verts)

    fig = figure(*SIZE_IN, dpi=DPI)
    ax = fig.add_axes(AXES_BOX, projection="3d")
    if verts is not None and scene_faces is not None:
        tri, rgba = scene_polygons(verts, np.asarray(scene_faces, dtype=int).reshape(-1, 3), centre, half,
                                   SCENE_ALPHA)
        if len(tri):
            ax.add_collection3d(Poly3DCollection(tri, facecolors=rgba, edgecolors="none", axlim_clip=True))
    if path is not None and len(path):
        for piece, colour in _path_pieces(path, path_phase):
            ax.plot(*piece.T, color=colour, lw=0.9 if colour == PATH_COLOUR else 1.3, alpha=0.85, axlim_clip=True)
    ax.plot([0], [0], [0], ls="none", marker="s", ms=7, color="0.2")
    if targets is not None and len(targets):
        ax.scatter(*targets.T, s=np.where(added, 45, 110), marker="*", color=TARGET_COLOUR, edgecolors="0.2",
                   depthshade=False, zorder=6)
    for setter, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre, strict=True):
        setter(c - half, c + half)
    ax.set_box_aspect((1, 1, 1), zoom=ZOOM)
    for set_label, text in zip((ax.set_xlabel, ax.set_ylabel, ax.set_zlabel), ("x (m)", "y (m)", "z (m)"),
                               strict=True):
        set_label(text, fontsize=8, labelpad=-3)
    ax.tick_params(labelsize=7, pad=-2)
    ax.zaxis.set_tick_params(pad=2)  # (at -2 the tick mark covers a minus sign)
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):  # five ticks an axis read as well as nine, at half the cost
        axis.set_major_locator(MaxNLocator(5))
    ax.view_init(elev=ELEVATION_DEG, azim=AZIMUTH_DEG)
    fig.canvas.draw()
    overlay = ()
    artists = [] if targets is None else _node_labels(fig, ax, targets, labels, added)
    if artists:
        below = np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
        for artist in artists:
            fig.draw_artist(artist)
        overlay = _overlay(below, np.asarray(fig.canvas.buffer_rgba())[..., :3])
    # Points per metre on the screen: the cube's projection spans about 1.8 of its side across the axes.
    pt_per_m = ZOOM * AXES_BOX[3] * SIZE_IN[1] * 72 / (2 * half * 1.8)
    width = float(np.clip(2 * (link_radius_m or 0.01) * pt_per_m, 1.5, 16.0))
    return Stage(fig, ax, fig.canvas.copy_from_bbox(fig.bbox), centre, half, width, overlay)


def _path_pieces(path: np.ndarray, phase) -> list[tuple[np.ndarray, str]]:
    """The tool's path (S, 3) cut where its phase changes, each piece with its colour (a piece keeps the first
    point of the next, so that they join)."""
    if phase is None or len(phase) != len(path):
        return [(path, PATH_COLOUR)]
    phase = np.asarray(phase, dtype=int)
    cuts = np.flatnonzero(np.diff(phase)) + 1
    starts, ends = np.concatenate([[0], cuts]), np.concatenate([cuts, [len(path)]])
    return [(path[a: min(b + 1, len(path))], PHASE_COLOURS.get(PHASES[phase[a]], PATH_COLOUR))
            for a, b in zip(starts, ends, strict=True)]


def _overlay(below: np.ndarray, above: np.ndarray) -> tuple:
    """What drawing changed from ``below`` to ``above`` (H, W, 3) uint8, as one ``(patch, mask, corner)`` for
    :meth:`Stage.picture` to paste: the changed pixels' box of ``above``, a mask of the changed pixels in it
    and the box's top-left corner; () where nothing changed."""
    changed = np.any(below != above, axis=2)
    rows, cols = np.flatnonzero(changed.any(axis=1)), np.flatnonzero(changed.any(axis=0))
    if not rows.size:
        return ()
    box = np.s_[rows[0]: rows[-1] + 1, cols[0]: cols[-1] + 1]
    patch = Image.fromarray(np.ascontiguousarray(above[box]), "RGB")
    mask = Image.fromarray(np.where(changed[box], 255, 0).astype(np.uint8), "L")
    return ((patch, mask, (int(cols[0]), int(rows[0]))),)


def _node_labels(fig, ax, targets: np.ndarray, labels: tuple[str, ...], inserted: np.ndarray) -> list:
    """Text and leader-line artists of the mission's node labels (not the inserted nodes'), placed by
    :func:`hyperik.report.view3d.place_labels` on the drawn view: none covers another or a target."""
    shown = [i for i in range(min(len(labels), len(targets))) if not inserted[i]]
    if not shown or len(shown) > MAX_LABELS:
        return []
    renderer = fig.canvas.get_renderer()
    texts = [fig.text(0, 0, labels[i], fontsize=8, color="0.15", transform=IdentityTransform(), ha="left",
                      va="bottom") for i in shown]
    sizes = np.array([(e.width, e.height) for e in (t.get_window_extent(renderer) for t in texts)])
    anchors = on_screen(ax, targets[shown])
    keep_out = np.vstack([on_screen(ax, targets), on_screen(ax, np.zeros((1, 3)))])
    box = ax.get_window_extent(renderer)
    corners, away = place_labels(anchors, sizes, keep_out, TARGET_MARK_PX, (box.x0, box.y0, box.x1, box.y1))
    artists = []
    for text, corner, size, anchor, off in zip(texts, corners, sizes, anchors, away, strict=True):
        text.set_position(corner)
        artists.append(text)
        if off:  # a leader from the star to the nearest point of its label
            end = np.clip(anchor, corner, corner + size)
            artists.append(fig.add_artist(Line2D([anchor[0], end[0]], [anchor[1], end[1]], lw=0.7, color="0.4",
                                                 transform=IdentityTransform())))
    return artists
