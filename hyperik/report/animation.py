"""The arm moving over the whole trajectory: ``animation.mp4`` where ffmpeg is found, else ``animation.gif``.

At most ``MAX_FRAMES`` samples of trajectory.csv, evenly spaced in time, each drawn as one frame: the arm (the
polyline U1..UM, T from forward kinematics, about as thick as its envelope) coloured by its clearance, the
tool path, the node targets (stars, labelled where no label covers another) and the scene mesh, in the view of
:mod:`hyperik.report.view3d`.  The still parts are drawn once and every frame only adds the moving ones on a
copy (matplotlib's blitting); the line of time and clearance is written on each frame by Pillow, with
matplotlib's font, which costs a fraction of drawing it as a matplotlib text.  The GIF has one palette for all
frames, taken from a few of them, so colours do not flicker, and each frame stores only the box that changed.
"""

from __future__ import annotations

import io
import math
import os
import shutil
import subprocess
import tempfile
from collections.abc import Iterator
from functools import cache
from pathlib import Path

import numpy as np
from matplotlib.font_manager import FontProperties, findfont
from matplotlib.lines import Line2D
from matplotlib.transforms import IdentityTransform
from mpl_toolkits.mplot3d.art3d import Poly3DCollection
from PIL import Image, ImageDraw, ImageFont

from hyperik.atomic import atomic_write_bytes
from hyperik.errors import InvalidInputError
from hyperik.kinematics.chain import forward_kinematics
from hyperik.report.plan_files import PlanFiles
from hyperik.report.png import figure
from hyperik.report.view3d import (
    ARM_COLOUR,
    AZIMUTH_DEG,
    CLASH_COLOUR,
    ELEVATION_DEG,
    NEAR_COLOUR,
    clearance_colour,
    clearance_text,
    on_screen,
    place_labels,
    scene_polygons,
    view_cube,
)

__all__ = ["ARM_COLOUR", "CLASH_COLOUR", "NEAR_COLOUR", "clearance_colour", "frame_duration_s", "frame_rows",
           "render_frames", "write_animation"]

ANIMATION_GIF = "animation.gif"
ANIMATION_MP4 = "animation.mp4"
ANIMATION_FILES = (ANIMATION_MP4, ANIMATION_GIF)
MAX_FRAMES = 120
SCENE_ALPHA = 0.5
SIZE_IN, DPI = (6.4, 4.8), 100
PLAYBACK_S = (4.0, 15.0)  # the animation plays in real time when the motion lasts this long, faster beyond
MAX_LABELS = 30
STATUS_PT = 10
TARGET_MARK_PX = 6  # half the size of a target's star on the screen: no label covers it


def frame_rows(t_s: np.ndarray, max_frames: int = MAX_FRAMES) -> np.ndarray:
    """Indices (F,) of the samples to draw, F <= ``max_frames``: the first, the last and the ones nearest to
    evenly spaced times between them, in order and without repeats.  ``t_s`` (S,) s, not decreasing."""
    t = np.asarray(t_s, dtype=float).reshape(-1)
    if t.size == 0:
        raise InvalidInputError("t_s: no trajectory samples to animate")
    if max_frames < 2:
        raise InvalidInputError(f"max_frames: must be at least 2, got {max_frames}")
    if t.size <= max_frames:
        return np.arange(t.size)
    wanted = np.linspace(t[0], t[-1], max_frames)
    right = np.clip(np.searchsorted(t, wanted), 1, t.size - 1)
    nearer_left = (wanted - t[right - 1]) <= (t[right] - wanted)
    return np.unique(np.where(nearer_left, right - 1, right))


def frame_duration_s(duration_s: float, frames: int) -> float:
    """Display time of one frame (s), a multiple of 10 ms (GIF's unit), for ``frames`` frames of a motion of
    ``duration_s``: real time when the motion lasts between 4 and 15 s, stretched or compressed to that range
    otherwise."""
    playback = float(np.clip(duration_s, *PLAYBACK_S)) if math.isfinite(duration_s) else PLAYBACK_S[0]
    return max(0.02, round(playback / max(frames, 1), 2))


@cache
def _status_font() -> ImageFont.FreeTypeFont:
    """matplotlib's own sans-serif font at the status line's size, for Pillow."""
    return ImageFont.truetype(findfont(FontProperties(family="DejaVu Sans")), round(STATUS_PT * DPI / 72))


def _label_nodes(fig, ax, plan: PlanFiles) -> list:
    """Text and leader-line artists of the mission's node labels (not the inserted nodes'), placed by
    :func:`hyperik.report.view3d.place_labels` on the drawn view: none covers another or a target."""
    nodes = plan.nodes
    shown = np.flatnonzero(~nodes.inserted)
    if not shown.size or shown.size > MAX_LABELS:
        return []
    renderer = fig.canvas.get_renderer()
    texts = [fig.text(0, 0, nodes.label[i], fontsize=8, color="0.15", transform=IdentityTransform(),
                      ha="left", va="bottom") for i in shown]
    sizes = np.array([(e.width, e.height) for e in (t.get_window_extent(renderer) for t in texts)])
    anchors = on_screen(ax, nodes.p_target[shown])
    keep_out = np.vstack([on_screen(ax, nodes.p_target), on_screen(ax, np.zeros((1, 3)))])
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


def render_frames(plan: PlanFiles, rows: np.ndarray) -> Iterator[np.ndarray]:
    """Yield one (H, W, 3) uint8 image per trajectory row in ``rows`` of the plan."""
    traj, nodes, chain = plan.trajectory, plan.nodes, plan.chain
    arms = forward_kinematics(chain, traj.q_rad[rows]).p_base_points  # (F, M+1, 3)
    margin = plan.number("clearance_margin_m")
    scene = plan.scene
    verts = None if scene is None else np.asarray(scene.vertices, dtype=float)
    centre, half = view_cube(chain, [arms, nodes.p_target, traj.p_base_tip], verts)

    fig = figure(*SIZE_IN, dpi=DPI)
    canvas = fig.canvas
    ax = fig.add_axes((0.0, 0.0, 1.0, 0.9), projection="3d")
    if verts is not None:
        tri, rgba = scene_polygons(verts, np.asarray(scene.faces, dtype=int), centre, half, SCENE_ALPHA)
        if len(tri):
            ax.add_collection3d(Poly3DCollection(tri, facecolors=rgba, edgecolors="none", axlim_clip=True))
    ax.plot(*traj.p_base_tip.T, color="0.45", lw=0.9, alpha=0.8, axlim_clip=True)
    ax.plot([0], [0], [0], ls="none", marker="s", ms=7, color="0.2")
    ax.scatter(*nodes.p_target.T, s=np.where(nodes.inserted, 45, 110), marker="*", color="#d69e2e",
               edgecolors="0.2", depthshade=False, zorder=6)
    for setter, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre, strict=True):
        setter(c - half, c + half)
    ax.set_box_aspect((1, 1, 1), zoom=1.0)
    ax.set_xlabel("x (m)", fontsize=8, labelpad=-4)
    ax.set_ylabel("y (m)", fontsize=8, labelpad=-4)
    ax.set_zlabel("z (m)", fontsize=8, labelpad=-4)
    ax.tick_params(labelsize=6, pad=-2)
    ax.view_init(elev=ELEVATION_DEG, azim=AZIMUTH_DEG)
    fig.text(0.02, 0.97, plan.mission_name, fontsize=11, fontweight="bold", va="center")
    canvas.draw()
    for artist in _label_nodes(fig, ax, plan):
        fig.draw_artist(artist)

    pt_per_m = 0.9 * SIZE_IN[1] * 72 / (2 * half * 1.8)
    width = float(np.clip(2 * (plan.number("link_radius_m") or 0.01) * pt_per_m, 1.5, 14.0))
    trail, = ax.plot([], [], [], color="#805ad5", lw=1.6, animated=True)
    arm, = ax.plot([], [], [], lw=width, marker="o", ms=max(2.0, 0.55 * width), mfc="#1a365d", mec="none",
                   solid_capstyle="round", solid_joinstyle="round", animated=True)
    tip, = ax.plot([], [], [], ls="none", marker="o", ms=6, color="#e53e3e", animated=True)
    background = canvas.copy_from_bbox(fig.bbox)
    font = _status_font()
    status_at = (0.02 * fig.bbox.width, (1 - 0.925) * fig.bbox.height)
    duration = float(traj.t_s[-1] - traj.t_s[0]) if traj.samples else 0.0
    for f, row in enumerate(rows):
        canvas.restore_region(background)
        clearance = float(traj.clearance_m[row])
        colour = clearance_colour(clearance, margin)
        points = arms[f]
        trail.set_data_3d(*traj.p_base_tip[: row + 1].T)
        arm.set_data_3d(*points.T)
        arm.set_color(colour)
        arm.set_markerfacecolor("#1a365d")
        tip.set_data_3d(*points[-1:].T)
        for artist in (trail, arm, tip):
            ax.draw_artist(artist)
        image = Image.frombuffer("RGBA", canvas.get_width_height(), canvas.buffer_rgba(), "raw", "RGBA", 0, 1)
        image = image.convert("RGB")
        status = f"t = {traj.t_s[row]:.2f} of {duration:.2f} s    {clearance_text(clearance, margin)}"
        ImageDraw.Draw(image).text(status_at, status, font=font, anchor="lm",
                                   fill=colour if colour != ARM_COLOUR else "#262626")
        yield np.asarray(image)


def gif_bytes(frames: list[np.ndarray], frame_s: float, key_colours: tuple[str, ...] = ()) -> bytes:
    """An endlessly looping GIF of ``frames`` ((H, W, 3) uint8 each), ``frame_s`` seconds per frame, with one
    palette of 255 colours taken from six frames spread over the motion and from ``key_colours`` (colour names
    or hex codes that must be shown exactly, such as the arm's clearance colours)."""
    from matplotlib.colors import to_rgb
    from PIL import Image

    if not frames:
        raise InvalidInputError("frames: nothing to encode")
    picks = np.unique(np.linspace(0, len(frames) - 1, 6).astype(int))
    width = frames[0].shape[1]
    swatches = [np.full((8, width, 3), np.round(255 * np.array(to_rgb(c))), dtype=np.uint8)
                for c in key_colours]
    sample = np.concatenate([frames[i] for i in picks] + swatches, axis=0)
    palette = Image.fromarray(sample).quantize(colors=255, method=Image.Quantize.MAXCOVERAGE,
                                               dither=Image.Dither.NONE)
    images = [Image.fromarray(f).quantize(palette=palette, dither=Image.Dither.NONE) for f in frames]
    out = io.BytesIO()
    images[0].save(out, format="GIF", save_all=True, append_images=images[1:], duration=round(frame_s * 1000),
                   loop=0, optimize=True)
    return out.getvalue()


def mp4_bytes(frames: list[np.ndarray], frame_s: float, ffmpeg: str) -> bytes:
    """An H.264 MP4 (yuv420p, even size, fast start) of ``frames`` at ``1 / frame_s`` frames per second,
    encoded by the ``ffmpeg`` executable; raise :class:`OSError` when it fails."""
    if not frames:
        raise InvalidInputError("frames: nothing to encode")
    h, w = frames[0].shape[:2]
    with tempfile.TemporaryDirectory(prefix="hyperik-mp4-") as tmp:
        target = os.path.join(tmp, ANIMATION_MP4)
        cmd = [ffmpeg, "-hide_banner", "-loglevel", "error", "-y", "-f", "rawvideo", "-pix_fmt", "rgb24",
               "-s", f"{w}x{h}", "-r", f"{1 / frame_s:.6g}", "-i", "-",
               "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2",
               "-c:v", "libx264", "-pix_fmt", "yuv420p", "-crf", "26", "-movflags", "+faststart", target]
        raw = b"".join(f.tobytes() for f in frames)
        proc = subprocess.run(cmd, input=raw, capture_output=True, check=False)
        if proc.returncode != 0 or not os.path.exists(target):
            raise OSError(f"ffmpeg exited {proc.returncode}: {proc.stderr.decode(errors='replace')[-500:]}")
        with open(target, "rb") as fh:
            return fh.read()


def write_animation(plan: PlanFiles, fmt: str | None = None, max_frames: int = MAX_FRAMES) -> Path:
    """Write the animation of ``plan`` into its folder (atomically) and return its path.

    ``fmt`` ``"mp4"`` or ``"gif"``; None takes MP4 where ``ffmpeg`` is on the PATH (and falls back to GIF when
    it fails), GIF otherwise.  An older animation of the other format is removed.
    """
    if fmt not in (None, "mp4", "gif"):
        raise InvalidInputError(f"fmt: must be 'mp4', 'gif' or None, got {fmt!r}")
    traj = plan.trajectory
    if traj.samples == 0:
        raise InvalidInputError("trajectory.csv: no samples to animate")
    rows = frame_rows(traj.t_s, max_frames)
    frames = list(render_frames(plan, rows))
    frame_s = frame_duration_s(float(traj.t_s[-1] - traj.t_s[0]), len(frames))
    ffmpeg = shutil.which("ffmpeg") if fmt != "gif" else None
    if fmt == "mp4" and ffmpeg is None:
        raise InvalidInputError("fmt: mp4 needs ffmpeg on the PATH")
    data, name = None, ANIMATION_GIF
    if ffmpeg is not None:
        try:
            data, name = mp4_bytes(frames, frame_s, ffmpeg), ANIMATION_MP4
        except OSError:
            if fmt == "mp4":
                raise
    if data is None:
        data = gif_bytes(frames, frame_s, (ARM_COLOUR, NEAR_COLOUR, CLASH_COLOUR))
    path = plan.plan_dir / name
    atomic_write_bytes(path, data)
    for other in ANIMATION_FILES:
        if other != name:
            (plan.plan_dir / other).unlink(missing_ok=True)
    return path
