"""The arm moving over the whole trajectory, ``animation.mp4`` where ffmpeg is found, else ``animation.gif``:
at most ``MAX_FRAMES`` samples evenly spaced in time, each a frame on the plan's still view
(:mod:`hyperik.report.stage`) with the arm coloured by its clearance and the path so far."""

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
from matplotlib.lines import Line2D
from matplotlib.transforms import IdentityTransform
from PIL import Image

from hyperik.atomic import atomic_write_bytes
from hyperik.errors import InvalidInputError
from hyperik.report import floating
from hyperik.report.plan_files import MISSION_PHASE, PlanFiles
from hyperik.report.stage import BASE_COLOUR, Stage, plan_stage
from hyperik.report.view3d import (
    ARM_COLOUR,
    CLASH_COLOUR,
    NEAR_COLOUR,
    clearance_colour,
    clearance_text,
    on_screen,
)

ANIMATION_GIF = "animation.gif"
ANIMATION_MP4 = "animation.mp4"
MAX_FRAMES = 120
PLAYBACK_S = (4.0, 15.0)  # the animation plays in real time when the motion lasts this long, faster beyond


def frame_rows(t_s: np.ndarray, max_frames: int = MAX_FRAMES) -> np.ndarray:
    """Indices (F,) of the samples nearest to ``max_frames`` evenly spaced times (the first and the last
    among them), in order, without repeats; ``t_s`` (S,) s, not decreasing."""
    t = np.asarray(t_s, dtype=float).reshape(-1)
    if t.size == 0:
        raise InvalidInputError("t_s: no trajectory samples to animate")
    if t.size <= max_frames:
        return np.arange(t.size)
    wanted = np.linspace(t[0], t[-1], max_frames)
    right = np.clip(np.searchsorted(t, wanted), 1, t.size - 1)
    nearer_left = (wanted - t[right - 1]) <= (t[right] - wanted)
    return np.unique(np.where(nearer_left, right - 1, right))


def frame_duration_s(duration_s: float, frames: int) -> float:
    """Display time of a frame (s), a multiple of GIF's 10 ms: real time for a motion of 4 to 15 s,
    stretched or compressed to that range otherwise."""
    playback = float(np.clip(duration_s, *PLAYBACK_S)) if math.isfinite(duration_s) else PLAYBACK_S[0]
    return max(0.02, round(playback / max(frames, 1), 2))


def render_frames(plan: PlanFiles, rows: np.ndarray, stage: Stage | None = None) -> Iterator[Image.Image]:
    """One RGB image per trajectory row in ``rows``, drawn on ``stage`` (by default the plan's).  The view
    does not move, so every point is projected once and the moving parts are drawn as flat lines in pixels."""
    traj = plan.trajectory
    stage = stage if stage is not None else plan_stage(plan, rows)
    arms = floating.arms_at(plan, rows, traj.q_rad[rows])
    arms_px = on_screen(stage.ax, arms.reshape(-1, 3)).reshape(*arms.shape[:2], 2)
    path_px = on_screen(stage.ax, floating.tool_path(plan))
    base = floating.base_marks(plan, rows, 0.25 * stage.box.half)  # (F, P, 3): its origin, then any axes' tips
    base_px = on_screen(stage.ax, base.reshape(-1, 3)).reshape(*base.shape[:2], 2)
    margin = plan.number("clearance_margin_m")
    fig, width = stage.fig, stage.arm_width_pt
    flat = {"transform": IdentityTransform(), "animated": True}
    trail = fig.add_artist(Line2D([], [], color="#805ad5", lw=1.6, **flat))
    arm = fig.add_artist(Line2D([], [], lw=width, marker="o", ms=max(2.0, 0.55 * width), mfc="#1a365d",
                                mec="none", solid_capstyle="round", solid_joinstyle="round", **flat))
    tip = fig.add_artist(Line2D([], [], ls="none", marker="o", ms=6, color="#e53e3e", **flat))
    moving = [  # the base: its origin, then (where it floats) its x, y, z axes
        fig.add_artist(Line2D([], [], ls="none", marker="s", ms=7, color=BASE_COLOUR, **flat)),
        *[fig.add_artist(Line2D([], [], color=c, lw=2.0, **flat)) for c in floating.AXIS_COLOURS[:base.shape[1] - 1]]]
    try:
        for f, row in enumerate(rows):
            clearance = float(traj.clearance_m[row])
            colour = clearance_colour(clearance, margin)
            trail.set_data(*path_px[: row + 1].T)
            arm.set_data(*arms_px[f].T)
            arm.set_color(colour)
            arm.set_markerfacecolor("#1a365d")
            tip.set_data(*arms_px[f][-1:].T)
            for j, artist in enumerate(moving):
                artist.set_data(*(base_px[f, :1] if j == 0 else base_px[f, [0, j]]).T)
            phase = "" if traj.phase[row] == MISSION_PHASE else f"{traj.phase[row]}    "
            status = f"{phase}t = {traj.t_s[row]:.2f} of {traj.duration_s:.2f} s    {clearance_text(clearance, margin)}"
            yield stage.picture([*moving, trail, arm, tip], plan.mission_name, status,
                                colour if colour != ARM_COLOUR else "#262626")
    finally:
        for artist in (*moving, trail, arm, tip):
            artist.remove()


def gif_bytes(frames: list[Image.Image], frame_s: float, key_colours: tuple[str, ...] = ()) -> bytes:
    """A looping GIF of ``frames`` (RGB, of one size), ``frame_s`` s each, with one palette of 255 colours
    (so that colours do not flicker) from six frames and the ``key_colours`` that must be shown exactly."""
    from matplotlib.colors import to_rgb

    picks = np.unique(np.linspace(0, len(frames) - 1, 6).astype(int))
    width = frames[0].size[0]
    swatches = [np.full((8, width, 3), np.round(255 * np.array(to_rgb(c))), dtype=np.uint8)
                for c in key_colours]
    sample = np.concatenate([np.asarray(frames[i])[::2, ::2] for i in picks]
                            + [s[:, ::2] for s in swatches], axis=0)  # every other pixel is sample enough
    palette = Image.fromarray(sample).quantize(colors=255, method=Image.Quantize.MAXCOVERAGE,
                                               dither=Image.Dither.NONE)
    images = [f.quantize(palette=palette, dither=Image.Dither.NONE) for f in frames]
    out = io.BytesIO()
    images[0].save(out, format="GIF", save_all=True, append_images=images[1:], duration=round(frame_s * 1000),
                   loop=0, optimize=True)
    return out.getvalue()


def mp4_bytes(frames: list[Image.Image], frame_s: float, ffmpeg: str) -> bytes:
    """An H.264 MP4 of ``frames`` at ``1 / frame_s`` frames a second by ``ffmpeg``; OSError where it fails."""
    w, h = frames[0].size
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


def write_animation(plan: PlanFiles, fmt: str | None = None) -> Path:
    """Write the animation of ``plan`` into its folder and return its path.  ``fmt`` ``"mp4"``, ``"gif"`` or
    None: MP4 where ``ffmpeg`` is on the PATH (GIF where it fails), else GIF."""
    _check_format(fmt)
    if plan.trajectory.samples == 0:
        raise InvalidInputError("trajectory.csv: no samples to animate")
    frames = list(render_frames(plan, frame_rows(plan.trajectory.t_s)))
    return save_animation(plan, *encode_animation(plan, frames, fmt))


def _check_format(fmt: str | None) -> None:
    if fmt not in (None, "mp4", "gif"):
        raise InvalidInputError(f"fmt: must be 'mp4', 'gif' or None, got {fmt!r}")


def encode_animation(plan: PlanFiles, frames: list[Image.Image], fmt: str | None = None) -> tuple[str, bytes]:
    """``frames`` encoded as :func:`write_animation` says: the file name and its bytes."""
    _check_format(fmt)
    frame_s = frame_duration_s(plan.trajectory.duration_s, len(frames))
    ffmpeg = shutil.which("ffmpeg") if fmt != "gif" else None
    if fmt == "mp4" and ffmpeg is None:
        raise InvalidInputError("fmt: mp4 needs ffmpeg on the PATH")
    if ffmpeg is not None:
        try:
            return ANIMATION_MP4, mp4_bytes(frames, frame_s, ffmpeg)
        except OSError:
            if fmt == "mp4":
                raise
    return ANIMATION_GIF, gif_bytes(frames, frame_s, (ARM_COLOUR, NEAR_COLOUR, CLASH_COLOUR))


def save_animation(plan: PlanFiles, name: str, data: bytes) -> Path:
    """Write the animation file ``name`` into the plan's folder, remove one of the other format, return its
    path."""
    path = plan.plan_dir / name
    atomic_write_bytes(path, data)
    for other in (ANIMATION_MP4, ANIMATION_GIF):
        if other != name:
            (plan.plan_dir / other).unlink(missing_ok=True)
    return path
