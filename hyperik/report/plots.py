"""The plots of a plan, built from plain arrays so the planner can call them as well as the report.

Every function returns a ``matplotlib.figure.Figure`` on the Agg canvas (pyplot is never used, so no global
backend state and no window); :func:`save_png` renders it, keeps it under ``MAX_PNG_BYTES`` and writes the file
atomically.  Times in s, angles in rad (shown in degrees), lengths in m (clearance shown in mm).
"""

from __future__ import annotations

import contextlib
import io
import math
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import matplotlib
import mpl_toolkits.mplot3d  # noqa: F401  (registers the "3d" projection)
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from hyperik.dynamics.poses import to_inertial
from hyperik.errors import InvalidInputError
from hyperik.kinematics.chain import Chain, forward_kinematics

DPI = 110
MAX_PNG_BYTES = 300_000
MAX_SCENE_FACES = 3000
LIMIT_COLOR = "#c0392b"
MARGIN_COLOR = "#e67e22"


@dataclass(frozen=True)
class NodeMarks:
    """Node times to mark on the time plots: ``t_s`` (K,) s, optional ``labels`` (K names) and ``inserted``
    (K,) bool for nodes the planner added (drawn lighter, not labelled)."""

    t_s: np.ndarray
    labels: tuple[str, ...] = ()
    inserted: np.ndarray | None = field(default=None)

    def __post_init__(self) -> None:
        t = np.asarray(self.t_s, dtype=float).reshape(-1)
        if not np.all(np.isfinite(t)):
            raise InvalidInputError("t_s: node times must be finite")
        object.__setattr__(self, "t_s", t)
        if self.labels and len(self.labels) != t.size:
            raise InvalidInputError(f"labels: expected {t.size} node labels, got {len(self.labels)}")
        ins = np.zeros(t.size, bool) if self.inserted is None else np.asarray(self.inserted, bool).reshape(-1)
        if ins.size != t.size:
            raise InvalidInputError(f"inserted: expected {t.size} flags, got {ins.size}")
        object.__setattr__(self, "inserted", ins)


def atomic_write_bytes(path: Path | str, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (same-folder temporary file, fsync, rename), with the usual file
    mode (0666 less the umask) rather than the private mode of a temporary file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def png_bytes(fig: Figure, max_bytes: int = MAX_PNG_BYTES) -> bytes:
    """Render ``fig`` to PNG at ``DPI``.  Where that exceeds ``max_bytes``, the image is stored with a palette of
    256 colours (max-coverage, no dithering: white stays white, colours move a few levels at most), and only
    if that is still too large is the resolution lowered step by step."""
    dpi = float(DPI)
    while True:
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=dpi)
        data = buf.getvalue()
        if len(data) <= max_bytes:
            return data
        data = _palette_png(data)
        if len(data) <= max_bytes or dpi <= 40:
            return data
        dpi *= 0.85


def _palette_png(data: bytes) -> bytes:
    from PIL import Image

    with Image.open(io.BytesIO(data)) as img:
        pal = img.convert("RGB").quantize(colors=256, method=Image.Quantize.MAXCOVERAGE, dither=Image.Dither.NONE)
    out = io.BytesIO()
    pal.save(out, format="PNG", optimize=True)
    return out.getvalue()


def save_png(fig: Figure, path: Path | str, max_bytes: int = MAX_PNG_BYTES) -> bytes:
    """Write ``fig`` as a PNG to ``path`` atomically and return the bytes written."""
    data = png_bytes(fig, max_bytes)
    atomic_write_bytes(path, data)
    return data


def _figure(width_in: float, height_in: float, layout: str | None = "constrained") -> Figure:
    fig = Figure(figsize=(width_in, height_in), dpi=DPI, layout=layout)
    FigureCanvasAgg(fig)
    return fig


def _note(ax, text: str) -> None:
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center", fontsize=12, color="0.25",
            bbox={"boxstyle": "round,pad=0.6", "fc": "#f4f4f4", "ec": "0.6"})


def _mark_nodes(axes, marks: NodeMarks | None) -> None:
    """Dashed vertical lines at the node times on every axis; names of the mission's nodes on the top one."""
    if marks is None or marks.t_s.size == 0:
        return
    for ax in axes:
        for t, ins in zip(marks.t_s, marks.inserted):
            ax.axvline(t, color="0.8" if ins else "0.45", ls=":" if ins else "--", lw=0.8, zorder=0)
    shown = ~marks.inserted
    if marks.labels and np.count_nonzero(shown) <= 30:
        top = axes[0].secondary_xaxis("top")
        top.set_xticks(marks.t_s[shown], [lab for lab, s in zip(marks.labels, shown) if s], fontsize=8)
        top.tick_params(length=0, pad=1)


def _check_series(t_s, name: str, values, width: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    t = np.asarray(t_s, dtype=float).reshape(-1)
    v = np.asarray(values, dtype=float)
    if v.shape[0] != t.size or (width is not None and (v.ndim != 2 or v.shape[1] != width)):
        want = f"({t.size}, {width})" if width is not None else f"({t.size}, ...)"
        raise InvalidInputError(f"{name}: expected shape {want}, got {v.shape}")
    return t, v


def plot_joints(t_s, q_rad, marks: NodeMarks | None = None, joint_limit_rad: float | None = None,
                title: str = "Joint angles") -> Figure:
    """Joint angles in degrees against time.  ``t_s`` (S,) s, ``q_rad`` (S, n) rad; the joint limit, if given,
    as two red lines."""
    q_rad = np.asarray(q_rad, dtype=float)
    t, q = _check_series(t_s, "q_rad", q_rad, q_rad.shape[1] if q_rad.ndim == 2 else -1)
    n = q.shape[1]
    fig = _figure(10, 5.2)
    ax = fig.add_subplot()
    cmap = matplotlib.colormaps["turbo"]
    colors = [cmap(0.05 + 0.9 * j / max(n - 1, 1)) for j in range(n)]
    if t.size == 0:
        _note(ax, "No trajectory samples in this plan")
    for j in range(n):
        ax.plot(t, np.degrees(q[:, j]), color=colors[j], lw=1.3, label=f"q{j + 1}")
    if joint_limit_rad is not None and t.size:
        lim = math.degrees(joint_limit_rad)
        for s in (1, -1):
            ax.axhline(s * lim, color=LIMIT_COLOR, ls="--", lw=1.2, label=f"limit ±{lim:g}°" if s > 0 else None)
    _mark_nodes([ax], marks)
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("joint angle (deg)")
    ax.set_title(title, fontweight="bold")
    ax.grid(alpha=0.3)
    if t.size and n <= 12:
        ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8, frameon=False)
    elif t.size:
        sm = ScalarMappable(Normalize(1, n), cmap)
        fig.colorbar(sm, ax=ax, label="joint number", pad=0.01)
    return fig


def plot_end_effector(t_s, p_base_tip, k_base_tip, marks: NodeMarks | None = None, p_target=None, k_target=None,
                      title: str = "End point and end direction") -> Figure:
    """End point x, y, z (m) and end direction kx, ky, kz against time, base frame.  ``p_base_tip``,
    ``k_base_tip`` (S, 3); the node targets ``p_target``, ``k_target`` (K, 3) are drawn at ``marks.t_s``."""
    t, p = _check_series(t_s, "p_base_tip", p_base_tip, 3)
    _, k = _check_series(t_s, "k_base_tip", k_base_tip, 3)
    fig = _figure(10, 6.4)
    ax_p, ax_k = fig.subplots(2, 1, sharex=True)
    colors = ("#1f77b4", "#2ca02c", "#d62728")
    for ax, series, targets, names, unit in (
        (ax_p, p, p_target, ("x", "y", "z"), "end point (m)"),
        (ax_k, k, k_target, ("kx", "ky", "kz"), "end direction (unit vector)"),
    ):
        for j in range(3):
            ax.plot(t, series[:, j], color=colors[j], lw=1.6, label=names[j])
        if targets is not None and marks is not None:
            tg = np.asarray(targets, dtype=float).reshape(-1, 3)
            if tg.shape[0] != marks.t_s.size:
                raise InvalidInputError(f"targets: expected {marks.t_s.size} rows, got {tg.shape[0]}")
            for j in range(3):
                ax.scatter(marks.t_s, tg[:, j], s=36, facecolors="none", edgecolors=colors[j], lw=1.4, zorder=3,
                           label="node targets" if j == 0 else None)
        ax.set_ylabel(unit)
        ax.grid(alpha=0.3)
        ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8, frameon=False)
        if t.size == 0:
            _note(ax, "No trajectory samples in this plan")
    _mark_nodes([ax_p, ax_k], marks)
    ax_k.set_xlabel("time t (s)")
    ax_p.set_title(title, fontweight="bold")
    return fig


def plot_clearance(t_s, clearance_m, margin_m: float | None = None, marks: NodeMarks | None = None,
                   node_clearance_m=None, node_default_clearance_m=None,
                   title: str = "Clearance to the environment") -> Figure:
    """Clearance in mm against time with the margin line.  ``clearance_m`` (S,) m, ``inf`` where there is no
    environment (then the figure says so); node clearances (K,) at ``marks.t_s``: the plan's and the one with
    the default arm parameters."""
    t, c = _check_series(t_s, "clearance_m", np.asarray(clearance_m, dtype=float).reshape(-1))
    node_c = None if node_clearance_m is None else np.asarray(node_clearance_m, float).reshape(-1)
    node_d = None if node_default_clearance_m is None else np.asarray(node_default_clearance_m, float).reshape(-1)
    fig = _figure(10, 4.6)
    ax = fig.add_subplot()
    ax.set_title(title, fontweight="bold")
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("clearance (mm)")
    has_any = np.any(np.isfinite(c)) or any(v is not None and np.any(np.isfinite(v)) for v in (node_c, node_d))
    if not has_any:
        ax.set_xlim(*(t[[0, -1]] if t.size and t[-1] > t[0] else (0, 1)))
        ax.set_yticks([])
        _note(ax, "No environment in this plan:\nclearance is not defined (infinite).")
        _mark_nodes([ax], marks)
        return fig
    fin = np.isfinite(c)
    ax.plot(t, np.where(fin, c, np.nan) * 1e3, color="#1f77b4", lw=1.6, label="clearance")
    if marks is not None:
        for values, style, label in ((node_d, {"marker": "x", "color": "0.45"}, "nodes, default psi/rho"),
                                     (node_c, {"marker": "o", "color": "#1f77b4"}, "nodes, planned")):
            if values is None:
                continue
            if values.size != marks.t_s.size:
                raise InvalidInputError(f"node clearance: expected {marks.t_s.size} values, got {values.size}")
            ok = np.isfinite(values)
            ax.scatter(marks.t_s[ok], values[ok] * 1e3, s=30, zorder=3, label=label, **style)
    ax.axhline(0.0, color=LIMIT_COLOR, lw=1.2, label="contact (0 mm)")
    if margin_m is not None and np.isfinite(margin_m):
        ax.axhline(margin_m * 1e3, color=MARGIN_COLOR, ls="--", lw=1.4, label=f"margin {margin_m * 1e3:g} mm")
    if np.any(fin):
        i = int(np.nanargmin(np.where(fin, c, np.nan)))
        ax.annotate(f"min {c[i] * 1e3:.1f} mm\nat t = {t[i]:.2f} s", (t[i], c[i] * 1e3), xytext=(12, 18),
                    textcoords="offset points", fontsize=8, arrowprops={"arrowstyle": "->", "color": "0.3"})
    _mark_nodes([ax], marks)
    ax.grid(alpha=0.3)
    ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8, frameon=False)
    return fig


def _limit_array(limit, n: int, name: str) -> np.ndarray | None:
    if limit is None:
        return None
    lim = np.asarray(limit, dtype=float).reshape(-1)
    if lim.size == 1:
        lim = np.full(n, lim[0])
    if lim.size != n:
        raise InvalidInputError(f"{name}: expected one limit or {n}, got {lim.size}")
    return lim if np.all(np.isfinite(lim) & (lim > 0)) else None


def plot_velocity(t_s, dq_rad_s, ddq_rad_s2, max_velocity_rad_s, max_acceleration_rad_s2,
                  marks: NodeMarks | None = None, title: str = "Joint velocity and acceleration") -> Figure:
    """|joint velocity| and |joint acceleration| as fractions of their limits against time, limit line at 1.
    ``dq_rad_s``, ``ddq_rad_s2`` (S, n); the limits one value or (n,), rad/s and rad/s^2 (None: not given)."""
    dq_rad_s = np.asarray(dq_rad_s, dtype=float)
    n = dq_rad_s.shape[1] if dq_rad_s.ndim == 2 else -1
    t, dq = _check_series(t_s, "dq_rad_s", dq_rad_s, n)
    _, ddq = _check_series(t_s, "ddq_rad_s2", ddq_rad_s2, n)
    fig = _figure(10, 6.4)
    axes = fig.subplots(2, 1, sharex=True)
    for ax, values, limit, what, unit in (
        (axes[0], dq, _limit_array(max_velocity_rad_s, n, "max_velocity_rad_s"), "velocity", "rad/s"),
        (axes[1], ddq, _limit_array(max_acceleration_rad_s2, n, "max_acceleration_rad_s2"), "acceleration",
         "rad/s²"),
    ):
        ax.set_ylabel(f"|{what}| / limit")
        ax.grid(alpha=0.3)
        if limit is None or t.size == 0:
            _note(ax, f"No joint {what} limit in this plan" if t.size else "No trajectory samples in this plan")
            continue
        ratio = np.abs(values) / limit
        for j in range(n):
            ax.plot(t, ratio[:, j], color="#7f9fbf", lw=0.7, alpha=0.5, label="each joint" if j == 0 else None)
        peak = ratio.max(axis=1)
        ax.plot(t, peak, color="#1a3d6d", lw=1.8, label=f"largest (peak {peak.max():.2f})")
        ax.axhline(1.0, color=LIMIT_COLOR, ls="--", lw=1.4, label=f"limit {np.max(limit):.4g} {unit}"
                   if np.ptp(limit) == 0 else "limit (per joint)")
        ax.set_ylim(0, max(1.1, 1.05 * peak.max()))
        ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8, frameon=False)
    _mark_nodes(list(axes), marks)
    axes[1].set_xlabel("time t (s)")
    axes[0].set_title(title, fontweight="bold")
    return fig


def _view_cube(chain: Chain, points: list[np.ndarray], scene_vertices: np.ndarray | None):
    """Centre and half side of a cube holding the arm, the targets and the nearby scene."""
    pts = np.vstack([np.zeros((1, 3))] + [p.reshape(-1, 3) for p in points if p is not None])
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    if scene_vertices is not None and len(scene_vertices):
        reach = 0.5 * chain.total_length_m
        s_lo = np.maximum(scene_vertices.min(axis=0), lo - reach)
        s_hi = np.minimum(scene_vertices.max(axis=0), hi + reach)
        if np.all(s_hi >= s_lo):
            lo, hi = np.minimum(lo, s_lo), np.maximum(hi, s_hi)
    centre = 0.5 * (lo + hi)
    half = 0.5 * max(float(np.max(hi - lo)), 0.2 * chain.total_length_m) * 1.08
    return centre, half


def _scene_polygons(vertices: np.ndarray, faces: np.ndarray, centre: np.ndarray, half: float,
                    max_faces: int = MAX_SCENE_FACES):
    """Triangles (F', 3, 3) of the scene inside the view cube, subsampled evenly to at most ``max_faces``, and
    their RGBA colours (light, translucent, shaded by the angle to a fixed light)."""
    tri = vertices[faces]
    inside = np.all(np.abs(tri - centre) <= half * 1.02, axis=2).any(axis=1)
    tri = tri[inside]
    if len(tri) > max_faces:
        tri = tri[np.linspace(0, len(tri) - 1, max_faces).astype(int)]
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-300)
    light = np.array([0.35, -0.45, 0.82]) / np.linalg.norm([0.35, -0.45, 0.82])
    shade = 0.6 + 0.4 * np.abs(normal @ light)
    rgba = np.empty((len(tri), 4))
    rgba[:, :3] = np.array([0.62, 0.66, 0.74]) * shade[:, None]
    rgba[:, 3] = 0.28
    return tri, rgba


def plot_snapshots(chain: Chain, node_q_rad, labels: tuple[str, ...] = (), node_t_s=None,
                   link_radius_m: float | None = None, scene_vertices_m=None, scene_faces=None, p_target=None,
                   p_path=None, max_panels: int = 12, title: str = "The arm at the nodes", k_target=None,
                   inserted=None, node_poses=None) -> Figure:
    """3-D views of the arm at each node (at most ``max_panels``, evenly chosen, when there are more).

    ``node_q_rad`` (K, n) rad (a row of NaN: no solution, the panel says so); the arm is the polyline U1..UM, T
    from forward kinematics, drawn about as thick as ``2 * link_radius_m``; the scene is a light translucent
    mesh (``scene_vertices_m`` (V, 3) m, ``scene_faces`` (F, 3) indices, base frame); ``p_target`` (K, 3) the
    node targets (stars) with their directions ``k_target`` (K, 3) (arrows), ``p_path`` (S, 3) the end point's
    path, ``inserted`` (K,) bool the nodes the planner added; ``node_poses`` (K, 7) the pose of a floating base
    at each node in the inertial frame (the arm is drawn there, everything else given in that frame).  Equal
    scales on the three axes.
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
    bases = np.zeros((k_nodes, 3))
    if node_poses is not None:
        points[solved] = to_inertial(np.asarray(node_poses)[solved], points[solved])
        bases = np.asarray(node_poses, dtype=float)[:, :3]
    targets = None if p_target is None else np.asarray(p_target, dtype=float).reshape(-1, 3)
    directions = None if k_target is None else np.asarray(k_target, dtype=float).reshape(-1, 3)
    added = np.zeros(k_nodes, bool) if inserted is None else np.asarray(inserted, bool).reshape(-1)
    path = None if p_path is None else np.asarray(p_path, dtype=float).reshape(-1, 3)
    verts = None if scene_vertices_m is None else np.asarray(scene_vertices_m, dtype=float).reshape(-1, 3)
    centre, half = _view_cube(chain, [points, targets, path], verts)
    polys = None
    if verts is not None and scene_faces is not None:
        polys = _scene_polygons(verts, np.asarray(scene_faces, dtype=int).reshape(-1, 3), centre, half)

    pick = np.unique(np.round(np.linspace(0, k_nodes - 1, min(k_nodes, max_panels))).astype(int))
    ncols = 2 if len(pick) in (2, 4) else min(3, len(pick))
    nrows = math.ceil(len(pick) / ncols)
    panel_in = 4.2
    fig = _figure(panel_in * ncols, panel_in * nrows + 0.5, layout=None)
    fig.subplots_adjust(left=0.0, right=1.0, bottom=0.02, top=1 - 0.55 / (panel_in * nrows + 0.5),
                        wspace=0.02, hspace=0.08)
    shown = f" ({len(pick)} of {k_nodes} nodes)" if len(pick) < k_nodes else ""
    fig.suptitle(title + shown, fontweight="bold", fontsize=13)
    # Points per metre on the panel: the cube's projection spans about 1.8 of its side across the panel.
    pt_per_m = 0.78 * panel_in * 72 / (2 * half * 1.8)
    lw = float(np.clip(2 * (link_radius_m or 0.01) * pt_per_m, 1.5, 18.0))
    for slot, i in enumerate(pick):
        ax = fig.add_subplot(nrows, ncols, slot + 1, projection="3d")
        if polys is not None and len(polys[0]):
            ax.add_collection3d(Poly3DCollection(polys[0], facecolors=polys[1], edgecolors="none",
                                                 axlim_clip=True))
        if path is not None and len(path):
            ax.plot(*path.T, color="0.35", lw=0.9, ls="-", alpha=0.8, axlim_clip=True)
        if solved[i]:
            arm = points[i]
            ax.plot(*arm.T, color="#2b6cb0", lw=lw, solid_capstyle="round", solid_joinstyle="round", alpha=0.9)
            ax.scatter(*arm[:-1].T, s=max(lw, 3) ** 2 * 0.35, color="#1a365d", depthshade=False, zorder=4)
            ax.scatter(*arm[-1], s=40, color="#e53e3e", depthshade=False, zorder=5)
        else:
            ax.text2D(0.5, 0.5, "no solution at this node", transform=ax.transAxes, ha="center", color="#c0392b")
        ax.scatter(*bases[i], s=60, marker="s", color="0.2", depthshade=False)
        if targets is not None and i < len(targets):
            ax.scatter(*targets[i], s=110, marker="*", color="#d69e2e", edgecolors="0.2", depthshade=False,
                       zorder=6)
            if directions is not None and i < len(directions):
                ax.quiver(*targets[i], *directions[i], length=0.25 * half, color="#b7791f", lw=1.6,
                          arrow_length_ratio=0.35)
        for setter, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre):
            setter(c - half, c + half)
        ax.set_box_aspect((1, 1, 1))
        ax.set_xlabel("x (m)", fontsize=8, labelpad=-2)
        ax.set_ylabel("y (m)", fontsize=8, labelpad=-2)
        ax.set_zlabel("z (m)", fontsize=8, labelpad=-2)
        ax.tick_params(labelsize=7, pad=-1)
        ax.view_init(elev=22, azim=-58)
        name = labels[i] if i < len(labels) else str(i + 1)
        when = f", t = {node_t_s[i]:.2f} s" if node_t_s is not None else ""
        extra = " (inserted)" if i < added.size and added[i] else ""
        ax.set_title(f"node {name}{extra}{when}", fontsize=10, pad=0)
    return fig
