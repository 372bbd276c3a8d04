"""The still 3-D view of a plan, drawn once (orthographic, zoomed to fill the picture: the environment, the
tool's path by phase, the node targets and their labels), that the snapshots and the animation's frames blit
their moving parts on (:meth:`Stage.picture`: a few ms a picture)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from functools import lru_cache
from typing import NamedTuple

import numpy as np
from matplotlib.font_manager import FontProperties, findfont
from matplotlib.lines import Line2D
from matplotlib.ticker import MaxNLocator
from matplotlib.transforms import IdentityTransform
from mpl_toolkits.mplot3d.art3d import Poly3DCollection
from PIL import Image, ImageDraw, ImageFont

from hyperik.kinematics.chain import Chain
from hyperik.report import floating
from hyperik.report.plan_files import MISSION_PHASE, PHASES, PlanFiles, check_shapes
from hyperik.report.plots import PHASE_COLOURS
from hyperik.report.png import figure
from hyperik.report.view3d import (
    AZIMUTH_DEG,
    ELEVATION_DEG,
    ViewBox,
    on_screen,
    place_labels,
    scene_polygons,
    view_box,
)

SIZE_IN, DPI = (6.4, 5.6), 100
VIEW_TOP = 0.88  # figure fraction: the view below, a heading and a line of text above
# The 3-D axes: a square as wide as the picture, centred on the view (mplot3d's coordinate system is square
# and clips to it, so a wide view's box needs the picture's whole width); what it has beyond the picture is
# empty, as the box is zoomed into the view (FIT_MARGIN_PX).
AXES_BOX = (0.0, 0.5 * VIEW_TOP - 0.5 * SIZE_IN[0] / SIZE_IN[1], 1.0, SIZE_IN[0] / SIZE_IN[1])
HEADING_PT, LINE_PT = 11, 10
TEXT_BOTTOM = 0.11  # figure fraction from the top: the heading and the line of text end above it
# Room (px) the view's box leaves at the picture's sides, below and above it for the tick and axis labels:
# the box is zoomed until it reaches them.
FIT_MARGIN_PX = (62.0, 44.0, 14.0)
SCENE_ALPHA = 0.55
TARGET_COLOUR = "#d69e2e"
PATH_COLOUR = "0.35"  # the tool's path in the mission (the transfers' in their colours)
PATH_ALPHA = 0.85
TARGET_SIZE_PT2, INSERTED_SIZE_PT2 = 110.0, 45.0  # the stars' areas (scatter sizes; their marker sizes: sqrt)
MAX_LABELS = 30
LABEL_GAP_PX = 3.0  # between a label and the edge of any star
BASE_COLOUR = "0.2"
HEADING_COLOUR = "#1a1a1a"
LABEL_PAD = (3, 3, -3)  # of the x, y, z axis labels: x's and y's off their tick labels, z's inside the picture


class Key(NamedTuple):
    """One entry of a picture's key: its ``label`` and the :class:`matplotlib.lines.Line2D` keywords of its
    sample."""

    label: str
    style: dict

    def line(self) -> Line2D:
        return Line2D([], [], label=self.label, **self.style)


@dataclass(frozen=True)
class StageContent:
    """What a still view shows, in the frame it is drawn in (m): ``arms_m`` (F, M+1, 3) every arm the pictures
    will draw (for the view's box), ``base_m`` (B, 3) every place of the base, ``p_target`` (K, 3) the node
    targets with their ``labels`` (K,) and ``inserted`` (K,) bool, ``p_path`` (S, 3) the tool's path and
    ``path_phase`` (S,) each point's index in :data:`hyperik.report.plan_files.PHASES` (None: the mission),
    the scene (``scene_vertices_m`` (V, 3), ``scene_faces`` (F, 3); None: none) and ``link_radius_m``."""

    chain: Chain
    arms_m: np.ndarray
    base_m: np.ndarray = field(default_factory=lambda: np.zeros((1, 3)))
    p_target: np.ndarray | None = None
    labels: tuple[str, ...] = ()
    inserted: np.ndarray | None = None
    p_path: np.ndarray | None = None
    path_phase: np.ndarray | None = None
    scene_vertices_m: np.ndarray | None = None
    scene_faces: np.ndarray | None = None
    link_radius_m: float | None = None

    def __post_init__(self) -> None:
        k = 0 if self.p_target is None else len(self.p_target)
        if self.inserted is None:
            object.__setattr__(self, "inserted", np.zeros(k, bool))
        path = 0 if self.p_path is None else len(self.p_path)
        check_shapes(self, {"arms_m": (-1, -1, 3), "base_m": (-1, 3), "p_target": (-1, 3), "inserted": (k,),
                            "p_path": (-1, 3), "path_phase": (path,), "scene_vertices_m": (-1, 3),
                            "scene_faces": (-1, 3)})


@dataclass
class Stage:
    """The drawn still view: ``fig``, its 3-D ``ax``, its pixels (``background``), its ``box``, the arm's line
    width (``arm_width_pt``, about its envelope's thickness), the node labels' pixels pasted over the moving
    parts (``labels``: (patch, mask, corner)), the key of what it drew, the labels' boxes ``label_boxes_px``
    (L, 4) (x0, y0, x1, y1 display px) and the stars' radius ``star_radius_px``."""

    fig: object
    ax: object
    background: object
    box: ViewBox
    arm_width_pt: float
    labels: tuple = ()
    keys: tuple[Key, ...] = ()
    label_boxes_px: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    star_radius_px: float = 0.0

    def picture(self, artists: list, heading: str = "", line: str = "", colour: str = "#262626") -> Image.Image:
        """The still view with ``artists`` (``animated=True``, on :attr:`ax` or :attr:`fig`) drawn on it,
        ``heading`` (bold) and ``line`` (in ``colour``) above it; an RGB image."""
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


@lru_cache(maxsize=64)
def _heading_patch(text: str) -> tuple[Image.Image, Image.Image]:
    """``text`` in matplotlib's bold font: a patch of its colour and its 8-bit mask."""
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
    """The still view of a plan, its box holding the arm at the trajectory's ``rows`` and at every solved node
    (in the inertial frame where the base floats)."""
    traj, nodes, scene = plan.trajectory, plan.nodes, plan.scene
    rows = np.asarray(rows, dtype=int)
    node_rows = floating.node_rows(plan)[nodes.solved]
    arms = floating.node_arms(plan)[nodes.solved]
    if len(rows):
        arms = np.concatenate([floating.arms_at(plan, rows, traj.q_rad[rows]), arms])
    base = [floating.base_marks(plan, r, 0.0)[:, 0] for r in (rows, node_rows) if len(r)]
    base_points = np.concatenate(base) if base else np.zeros((1, 3))
    return build_stage(StageContent(
        plan.chain, arms, base_points, floating.node_targets(plan)[0], nodes.label, nodes.inserted,
        floating.tool_path(plan), traj.phase_index, None if scene is None else scene.vertices,
        None if scene is None else scene.faces, plan.number("link_radius_m")))


def build_stage(content: StageContent) -> Stage:
    """Draw the still view of ``content`` in its box zoomed to fill the picture."""
    c = content
    box = view_box(c.chain, [c.arms_m, c.base_m, c.p_target], c.scene_vertices_m)
    box = replace(box, cropped="; ".join(x for x in (box.cropped, _path_beyond(c, box)) if x))
    fig = figure(*SIZE_IN, dpi=DPI)
    ax = fig.add_axes(AXES_BOX, projection="3d", proj_type="ortho")
    keys = []
    if c.scene_vertices_m is not None and c.scene_faces is not None:
        tri, rgba = scene_polygons(c.scene_vertices_m, c.scene_faces, box.centre, box.half_m, SCENE_ALPHA)
        if len(tri):
            ax.add_collection3d(Poly3DCollection(tri, facecolors=rgba, edgecolors="none", axlim_clip=True))
    if c.p_path is not None and len(c.p_path):
        for piece, colour, name in _path_pieces(c.p_path, c.path_phase):
            style = {"color": colour, "lw": 0.9 if colour == PATH_COLOUR else 1.3, "alpha": PATH_ALPHA}
            ax.plot(*piece.T, **style, axlim_clip=True)
            label = "tool path" if name == MISSION_PHASE else f"tool path, {name}"
            if label not in (k.label for k in keys):
                keys.append(Key(label, style))
    if c.p_target is not None and len(c.p_target):
        ax.scatter(*c.p_target.T, s=np.where(c.inserted, INSERTED_SIZE_PT2, TARGET_SIZE_PT2), marker="*",
                   color=TARGET_COLOUR, edgecolors="0.2", depthshade=False, zorder=6)
        star = {"ls": "none", "marker": "*", "color": TARGET_COLOUR, "mec": "0.2", "mew": 1.0}
        keys.append(Key("node target (numbered)", {**star, "ms": math.sqrt(TARGET_SIZE_PT2)}))
        if np.any(c.inserted):
            keys.append(Key("inserted node", {**star, "ms": math.sqrt(INSERTED_SIZE_PT2)}))
    for setter, centre, half in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), box.centre, box.half_m, strict=True):
        setter(centre - half, centre + half)
    for set_label, text, pad in zip((ax.set_xlabel, ax.set_ylabel, ax.set_zlabel), ("x (m)", "y (m)", "z (m)"),
                                    LABEL_PAD, strict=True):
        set_label(text, fontsize=8, labelpad=pad)
    ax.tick_params(labelsize=7, pad=-2)
    ax.zaxis.set_tick_params(pad=2)  # (at -2 the tick mark covers a minus sign)
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):  # five ticks an axis read as well as nine, at half the cost
        axis.set_major_locator(MaxNLocator(5))
    ax.view_init(elev=ELEVATION_DEG, azim=AZIMUTH_DEG)
    _fill_picture(fig, ax, box)
    fig.canvas.draw()
    overlay, label_boxes = (), np.zeros((0, 4))
    star_px = 0.5 * math.sqrt(TARGET_SIZE_PT2) * DPI / 72
    if c.p_target is not None:
        artists, label_boxes = _node_labels(fig, ax, c, star_px)
        if artists:
            below = np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
            for artist in artists:
                fig.draw_artist(artist)
            overlay = _overlay(below, np.asarray(fig.canvas.buffer_rgba())[..., :3])
    width = float(np.clip(2 * (c.link_radius_m or 0.01) * _pt_per_m(ax, box), 1.5, 16.0))
    return Stage(fig, ax, fig.canvas.copy_from_bbox(fig.bbox), box, width, overlay, tuple(keys), label_boxes,
                 star_px)


def _path_beyond(content: StageContent, box: ViewBox) -> str:
    """Which phases of the tool's path run beyond ``box`` (it holds the arms drawn, not every point the tool
    passes), in words; "" where none does."""
    if content.p_path is None or not len(content.p_path):
        return ""
    lo, hi = box.bounds_m
    out = np.any((content.p_path < lo - 1e-9) | (content.p_path > hi + 1e-9), axis=1)
    if not np.any(out):
        return ""
    phase = np.full(len(out), PHASES.index(MISSION_PHASE)) if content.path_phase is None else content.path_phase
    names = [name for k, name in enumerate(PHASES) if np.any(out & (phase == k))]
    what = " and ".join(names) if MISSION_PHASE not in names else "tool path"
    verb = "run" if len(names) > 1 and MISSION_PHASE not in names else "runs"
    return f"the {what} {verb} beyond the view (the animation and the 3-D view show the whole motion)"


def _fill_picture(fig, ax, box: ViewBox) -> None:
    """One scale on the three axes, zoomed until the box's projection reaches :data:`FIT_MARGIN_PX` from the
    picture's edges (orthographic: its size is proportional to the zoom)."""
    ax.set_box_aspect(box.half_m.copy(), zoom=1.0)  # (it scales the array it is given in place)
    ax.apply_aspect()
    lo, hi = box.bounds_m
    corners = np.array(np.meshgrid(*zip(lo, hi, strict=True))).reshape(3, -1).T
    px = on_screen(ax, corners)
    size = px.max(axis=0) - px.min(axis=0)
    width, height = fig.bbox.width, fig.bbox.height * VIEW_TOP
    side, below, above = FIT_MARGIN_PX
    zoom = min((width - 2 * side) / max(size[0], 1.0), (height - below - above) / max(size[1], 1.0))
    ax.set_box_aspect(box.half_m.copy(), zoom=zoom)
    ax.apply_aspect()


def _pt_per_m(ax, box: ViewBox) -> float:
    """Points per metre on the screen, across the line of sight (a vertical metre seen from the view's
    elevation is foreshortened by its cosine)."""
    ends = on_screen(ax, np.array([box.centre, box.centre + [0.0, 0.0, box.half]]))
    return float(np.linalg.norm(ends[1] - ends[0])) / (box.half * np.cos(np.radians(ELEVATION_DEG))) * 72 / DPI


def _path_pieces(path: np.ndarray, phase) -> list[tuple[np.ndarray, str, str]]:
    """The tool's path (S, 3) cut where its phase changes, each piece (with the first point of the next, so
    that they join) with its colour and its phase's name."""
    if phase is None or len(phase) != len(path):
        return [(path, PATH_COLOUR, MISSION_PHASE)]
    phase = np.asarray(phase, dtype=int)
    cuts = np.flatnonzero(np.diff(phase)) + 1
    starts, ends = np.concatenate([[0], cuts]), np.concatenate([cuts, [len(path)]])
    return [(path[a: min(b + 1, len(path))], PHASE_COLOURS.get(PHASES[phase[a]], PATH_COLOUR), PHASES[phase[a]])
            for a, b in zip(starts, ends, strict=True)]


def _overlay(below: np.ndarray, above: np.ndarray) -> tuple:
    """What drawing changed from ``below`` to ``above`` (H, W, 3) uint8, as one ``(patch, mask, corner)`` to
    paste (the changed pixels' box of ``above``, their mask, its top-left corner); () where nothing did."""
    changed = np.any(below != above, axis=2)
    rows, cols = np.flatnonzero(changed.any(axis=1)), np.flatnonzero(changed.any(axis=0))
    if not rows.size:
        return ()
    box = np.s_[rows[0]: rows[-1] + 1, cols[0]: cols[-1] + 1]
    patch = Image.fromarray(np.ascontiguousarray(above[box]), "RGB")
    mask = Image.fromarray(np.where(changed[box], 255, 0).astype(np.uint8), "L")
    return ((patch, mask, (int(cols[0]), int(rows[0]))),)


def _node_labels(fig, ax, content: StageContent, star_px: float) -> tuple[list, np.ndarray]:
    """The text and leader-line artists of the mission's node labels, none covering another, a star (within
    ``star_px`` + :data:`LABEL_GAP_PX`) or the base, and the labels' boxes (L, 4) px."""
    targets, labels, inserted = content.p_target, content.labels, content.inserted
    shown = [i for i in range(min(len(labels), len(targets))) if not inserted[i]]
    if not shown or len(shown) > MAX_LABELS:
        return [], np.zeros((0, 4))
    renderer = fig.canvas.get_renderer()
    texts = [fig.text(0, 0, labels[i], fontsize=8, color="0.15", transform=IdentityTransform(), ha="left",
                      va="bottom") for i in shown]
    sizes = np.array([(e.width, e.height) for e in (t.get_window_extent(renderer) for t in texts)])
    anchors = on_screen(ax, targets[shown])
    keep_out = np.vstack([on_screen(ax, targets), on_screen(ax, content.base_m[:1])])
    view = (0.0, 0.0, fig.bbox.width, fig.bbox.height * VIEW_TOP)
    corners, away = place_labels(anchors, sizes, keep_out, star_px + LABEL_GAP_PX, view)
    artists = []
    for text, corner, size, anchor, off in zip(texts, corners, sizes, anchors, away, strict=True):
        text.set_position(corner)
        artists.append(text)
        if off:  # a leader from the star's edge to the nearest point of its label
            end = np.clip(anchor, corner, corner + size)
            gap = end - anchor
            start = anchor + gap * min(1.0, star_px / max(float(np.linalg.norm(gap)), 1e-9))
            artists.append(fig.add_artist(Line2D([start[0], end[0]], [start[1], end[1]], lw=0.7, color="0.4",
                                                 transform=IdentityTransform())))
    return artists, np.column_stack([corners, corners + sizes])
