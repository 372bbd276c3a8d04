"""The arm moving over the whole trajectory: ``animation.mp4`` where ffmpeg is found, else ``animation.gif``.

At most ``MAX_FRAMES`` samples of trajectory.csv, evenly spaced in time, each drawn as one frame: the arm (the
polyline U1..UM, T from forward kinematics, about as thick as its envelope) coloured by its clearance, the
tool path, the node targets (stars) and the scene mesh (light, its faces subsampled).  The still parts are
drawn once and every frame only adds the moving ones on a copy (matplotlib's blitting), so a frame costs a few
milliseconds.  The GIF has one palette for all frames, taken from a few of them, so colours do not flicker,
and each frame stores only the box that changed.
"""

from __future__ import annotations

import io
import math
import os
import shutil
import subprocess
import tempfile
from collections.abc import Iterator
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from hyperik.errors import InvalidInputError
from hyperik.kinematics.chain import forward_kinematics
from hyperik.report import floating
from hyperik.report.plan_files import PlanFiles
from hyperik.report.plots import _scene_polygons, _view_cube, atomic_write_bytes

ANIMATION_GIF = "animation.gif"
ANIMATION_MP4 = "animation.mp4"
ANIMATION_FILES = (ANIMATION_MP4, ANIMATION_GIF)
MAX_FRAMES = 120
MAX_SCENE_FACES = 3000
SCENE_ALPHA = 0.45
SIZE_IN, DPI = (6.4, 4.8), 100
PLAYBACK_S = (4.0, 15.0)  # the animation plays in real time when the motion lasts this long, faster beyond
ARM_COLOUR, NEAR_COLOUR, CLASH_COLOUR = "#2b6cb0", "#dd6b20", "#c53030"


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


def clearance_colour(clearance_m: float, margin_m: float | None) -> str:
    """The arm's colour: red below the clearance margin (or touching where there is no margin), orange within
    twice the margin, blue otherwise and where there is no environment (``inf``) or no value (NaN)."""
    if not math.isfinite(clearance_m):
        return ARM_COLOUR
    margin = margin_m if margin_m is not None and margin_m > 0 else 0.0
    if clearance_m <= 0 or clearance_m < margin:
        return CLASH_COLOUR
    return NEAR_COLOUR if clearance_m < 2 * margin else ARM_COLOUR


def _clearance_text(clearance_m: float, margin_m: float | None) -> str:
    if math.isinf(clearance_m) and clearance_m > 0:
        return "no environment"
    if not math.isfinite(clearance_m):
        return "clearance n/a"
    text = f"clearance {1e3 * clearance_m:.1f} mm"
    return text + (f" (margin {1e3 * margin_m:.0f} mm)" if margin_m else "")


def render_frames(plan: PlanFiles, rows: np.ndarray) -> Iterator[np.ndarray]:
    """Yield one (H, W, 3) uint8 image per trajectory row in ``rows`` of the plan."""
    traj, nodes, chain = plan.trajectory, plan.nodes, plan.chain
    # (F, M+1, 3), and the tool path and targets, in the inertial frame where the base floats
    arms = floating.arms_in_view(plan, rows, forward_kinematics(chain, traj.q_rad[rows]).p_base_points)
    path, targets = floating.tool_path(plan), floating.node_targets(plan)[0]
    margin = plan.number("clearance_margin_m")
    scene = plan.scene
    verts = None if scene is None else np.asarray(scene.vertices, dtype=float)
    centre, half = _view_cube(chain, [arms, targets, path], verts)
    base = floating.base_axes(plan, rows, 0.25 * half)  # (F, 4, 3) or None

    fig = Figure(figsize=SIZE_IN, dpi=DPI)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_axes((0.0, 0.0, 1.0, 0.9), projection="3d")
    if verts is not None:
        tri, rgba = _scene_polygons(verts, np.asarray(scene.faces, dtype=int), centre, half, MAX_SCENE_FACES)
        rgba[:, 3] = SCENE_ALPHA
        if len(tri):
            ax.add_collection3d(Poly3DCollection(tri, facecolors=rgba, edgecolors="none", axlim_clip=True))
    ax.plot(*path.T, color="0.45", lw=0.9, alpha=0.8, axlim_clip=True)
    if base is None:
        ax.scatter(0, 0, 0, s=50, marker="s", color="0.2", depthshade=False)
    ax.scatter(*targets.T, s=np.where(nodes.inserted, 45, 110), marker="*", color="#d69e2e",
               edgecolors="0.2", depthshade=False, zorder=6)
    shown = ~nodes.inserted
    if np.count_nonzero(shown) <= 30:
        for label, p in zip(np.array(nodes.label, dtype=object)[shown], targets[shown], strict=True):
            ax.text(*(p + 0.04 * half), label, fontsize=8, color="0.25")
    for setter, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre, strict=True):
        setter(c - half, c + half)
    ax.set_box_aspect((1, 1, 1), zoom=1.0)
    ax.set_xlabel("x (m)", fontsize=8, labelpad=-4)
    ax.set_ylabel("y (m)", fontsize=8, labelpad=-4)
    ax.set_zlabel("z (m)", fontsize=8, labelpad=-4)
    ax.tick_params(labelsize=6, pad=-2)
    ax.view_init(elev=22, azim=-58)
    fig.text(0.02, 0.97, plan.mission_name, fontsize=11, fontweight="bold", va="center")

    pt_per_m = 0.9 * SIZE_IN[1] * 72 / (2 * half * 1.8)
    width = float(np.clip(2 * (plan.number("link_radius_m") or 0.01) * pt_per_m, 1.5, 14.0))
    trail, = ax.plot([], [], [], color="#805ad5", lw=1.6, animated=True)
    arm, = ax.plot([], [], [], lw=width, marker="o", ms=max(2.0, 0.55 * width), mfc="#1a365d", mec="none",
                   solid_capstyle="round", solid_joinstyle="round", animated=True)
    tip, = ax.plot([], [], [], ls="none", marker="o", ms=6, color="#e53e3e", animated=True)
    status = fig.text(0.02, 0.925, "", fontsize=10, va="center", animated=True)
    moving = [] if base is None else [ax.plot([], [], [], ls="none", marker="s", ms=7, color="0.2", animated=True)[0]]
    moving += [ax.plot([], [], [], color=c, lw=2.0, animated=True)[0] for c in floating.AXIS_COLOURS] if moving else []

    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    duration = float(traj.t_s[-1] - traj.t_s[0]) if traj.samples else 0.0
    for f, row in enumerate(rows):
        canvas.restore_region(background)
        clearance = float(traj.clearance_m[row])
        colour = clearance_colour(clearance, margin)
        points = arms[f]
        trail.set_data_3d(*path[: row + 1].T)
        for j, artist in enumerate(moving):  # the floating base: its origin, then its axes
            artist.set_data_3d(*(base[f, :1] if j == 0 else base[f, [0, j]]).T)
        arm.set_data_3d(*points.T)
        arm.set_color(colour)
        arm.set_markerfacecolor("#1a365d")
        tip.set_data_3d(*points[-1:].T)
        when = f"t = {traj.t_s[row]:.2f} of {duration:.2f} s"
        status.set_text(f"{when}    {_clearance_text(clearance, margin)}")
        status.set_color(colour if colour != ARM_COLOUR else "0.15")
        for artist in (*moving, trail, arm, tip):
            ax.draw_artist(artist)
        fig.draw_artist(status)
        yield np.asarray(canvas.buffer_rgba())[..., :3].copy()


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
