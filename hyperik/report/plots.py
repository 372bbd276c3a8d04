"""The time plots of a plan (joints, end point, clearance, velocity) from plain arrays: each a Figure on the
Agg canvas laid out by fixed margins in inches (a layout engine would cost a second pass over every text).
Times in s, angles in rad (shown in degrees), lengths in m (clearance shown in mm)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import matplotlib
import numpy as np
from matplotlib.cm import ScalarMappable
from matplotlib.collections import LineCollection
from matplotlib.colors import BoundaryNorm
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.ticker import MaxNLocator

from hyperik.errors import InvalidInputError
from hyperik.report.png import figure

LIMIT_COLOR = "#c0392b"
MARGIN_COLOR = "#e67e22"
LEGEND_IN = 1.8  # the room on the right of the plots for their legends
JOINTS_PER_PANEL = 20  # ten U-joints a panel: a colour each, their first joint solid, their second dashed
MAX_JOINT_PANELS = 5  # beyond 100 joints, one panel and a colour bar
JOINT_COLOURS = matplotlib.colormaps["tab10"].colors
PHASE_COLOURS = {"approach": "#2c7a7b", "retreat": "#97266d"}  # the transfers, told apart from the mission
PHASE_SHADES = {"approach": "#e6f4f1", "retreat": "#f8e8f1"}  # their time spans on the time plots
NAME_PT_PER_CHAR = 5.0  # a name's width in 8 pt DejaVu Sans, per character (at most; digits 5.1 pt, a-z ~4.8)
NODE_NAME_GAP_PT = 14.0  # room kept for a node's name at a span's end
CEILING_COLOUR = "0.45"
CEILING_TOLERANCE_M = 1e-4  # a clearance this close to the own links' ceiling reaches it


@dataclass(frozen=True)
class NodeMarks:
    """Node times to mark: ``t_s`` (K,) s, ``labels`` (K,), ``inserted`` (K,) bool (drawn lighter, not
    labelled); ``spans``: the approach and the retreat as (phase, start s, end s), shaded and named."""

    t_s: np.ndarray
    labels: tuple[str, ...] = ()
    inserted: np.ndarray | None = None
    spans: tuple[tuple[str, float, float], ...] = ()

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


def _figure(width_in: float, height_in: float, rows: int = 1, bottom_in: float = 0.6) -> list:
    """The axes of a figure of ``rows`` plots one above the other sharing their time axis (labelled), with fixed margins:
    the title and node names above, the axes' labels left and below (``bottom_in``), the legends right."""
    fig = figure(width_in, height_in)
    fig.subplots_adjust(left=0.85 / width_in, right=1 - LEGEND_IN / width_in,
                        bottom=bottom_in / height_in, top=1 - 0.62 / height_in, hspace=0.22)
    axes = fig.subplots(rows, 1, sharex=True, squeeze=False)[:, 0]
    for ax in axes:  # a few ticks fewer than matplotlib's nine: as readable, and their texts cost time
        ax.xaxis.set_major_locator(MaxNLocator(7))
        ax.yaxis.set_major_locator(MaxNLocator(6))
    axes[-1].set_xlabel("time t (s)")
    return list(axes)


def _key(ax, order: list[int] | None = None, ncols: int = 1, title: str | None = None) -> None:
    """The legend of ``ax`` on its right (``order`` of its lines, ``ncols`` columns filled top to bottom),
    drawn as plain lines and texts: a fraction of the cost of a matplotlib legend."""
    fig = ax.figure
    handles, names = ax.get_legend_handles_labels()
    if order is not None:
        handles, names = [handles[i] for i in order], [names[i] for i in order]
    if not handles:
        return
    width_in, height_in = fig.get_size_inches()
    box = ax.get_position()
    rows = math.ceil(len(handles) / ncols) + (title is not None)
    row_in, column_in, sample_in = 0.19, (LEGEND_IN - 0.2) / ncols, 0.32
    top = 0.5 * (box.y0 + box.y1) + 0.5 * (rows - 1) * row_in / height_in
    if title is not None:
        fig.text(box.x1 + 0.14 / width_in, top, title, fontsize=8, va="center")
        top -= row_in / height_in
    per_column = math.ceil(len(handles) / ncols)
    for k, (handle, name) in enumerate(zip(handles, names, strict=True)):
        col, row = divmod(k, per_column)
        x0 = box.x1 + (0.14 + col * column_in) / width_in
        y = top - row * row_in / height_in
        xs = [x0, x0 + sample_in / width_in]
        if isinstance(handle, Line2D):
            style = {"color": handle.get_color(), "ls": handle.get_linestyle(), "lw": handle.get_linewidth(),
                     "marker": handle.get_marker(), "ms": handle.get_markersize(), "mfc": handle.get_markerfacecolor(),
                     "mec": handle.get_markeredgecolor(), "mew": handle.get_markeredgewidth(),
                     "alpha": handle.get_alpha()}
            if style["ls"] in ("None", "none", ""):
                xs = [0.5 * (xs[0] + xs[1])]
        else:  # a LineCollection
            style = {"color": handle.get_colors()[0], "lw": handle.get_linewidths()[0], "alpha": handle.get_alpha()}
        fig.add_artist(Line2D(xs, [y] * len(xs), transform=fig.transFigure, **style))
        fig.text(x0 + (sample_in + 0.06) / width_in, y, name, fontsize=8, va="center")


def _note(ax, text: str) -> None:
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center", fontsize=12, color="0.25",
            bbox={"boxstyle": "round,pad=0.6", "fc": "#f4f4f4", "ec": "0.6"})


def _mark_nodes(axes, marks: NodeMarks | None) -> None:
    """Dashed lines at the node times and the approach and the retreat shaded, on every axis; the mission's
    nodes and the phases named above the top one."""
    if marks is None or marks.t_s.size == 0:
        return
    top = axes[0].get_xaxis_transform()  # x in data, y in axes fraction: just above the plot
    for name, t0, t1 in marks.spans:
        for ax in axes:
            ax.axvspan(t0, t1, color=PHASE_SHADES[name], lw=0, zorder=-1)
    for name, t in _phase_name_places(axes[0], marks):  # above the plot, where no curve is
        axes[0].text(t, 1.005, name, transform=top, ha="center", va="bottom", fontsize=8,
                     color=PHASE_COLOURS[name], clip_on=False)
    for ax in axes:
        for t, ins in zip(marks.t_s, marks.inserted):
            ax.axvline(t, color="0.8" if ins else "0.45", ls=":" if ins else "--", lw=0.8, zorder=0)
    shown = ~marks.inserted
    if marks.labels and np.count_nonzero(shown) <= 30:
        for t, label in zip(marks.t_s[shown], [lab for lab, s in zip(marks.labels, shown) if s], strict=True):
            axes[0].text(t, 1.005, label, transform=top, ha="center", va="bottom", fontsize=8, clip_on=False)


def _phase_name_places(ax, marks: NodeMarks) -> list[tuple[str, float]]:
    """The time (s) of each phase's name above ``ax``: the middle of its span, moved inwards off the names of
    the nodes at its ends."""
    lo, hi = ax.get_xlim()
    width_in = ax.get_position().width * ax.figure.get_size_inches()[0]
    s_per_pt = (hi - lo) / (72 * width_in)
    places = []
    for name, t0, t1 in marks.spans:
        half = 0.5 * (NAME_PT_PER_CHAR * len(name) + NODE_NAME_GAP_PT) * s_per_pt
        mid = 0.5 * (t0 + t1)
        places.append((name, float(np.clip(mid, t0 + half, t1 - half)) if t1 - t0 > 2 * half else mid))
    return places


def _finish(axes, title: str, marks: NodeMarks | None) -> Figure:
    """The figure of ``axes`` with the nodes marked and the bold title above the node and phase names."""
    _mark_nodes(axes, marks)
    named = marks is not None and (bool(marks.labels) or bool(marks.spans))
    axes[0].set_title(title, fontweight="bold", pad=16 if named else 6)
    return axes[0].figure


def _check_series(t_s, name: str, values, width: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    t = np.asarray(t_s, dtype=float).reshape(-1)
    v = np.asarray(values, dtype=float)
    if v.shape[0] != t.size or (width is not None and (v.ndim != 2 or v.shape[1] != width)):
        want = f"({t.size}, {width})" if width is not None else f"({t.size}, ...)"
        raise InvalidInputError(f"{name}: expected shape {want}, got {v.shape}")
    return t, v


def plot_joints(t_s, q_rad, marks: NodeMarks | None = None, joint_limit_rad: float | None = None,
                title: str = "Joint angles") -> Figure:
    """Joint angles (deg) against time, ``t_s`` (S,) s, ``q_rad`` (S, n) rad, the joint limit as red lines.
    Ten U-joints a panel, a colour each (first joint solid, second dashed); beyond ``MAX_JOINT_PANELS``
    panels, one panel coloured by joint number with a colour bar."""
    q_rad = np.asarray(q_rad, dtype=float)
    t, q = _check_series(t_s, "q_rad", q_rad, q_rad.shape[1] if q_rad.ndim == 2 else -1)
    n = q.shape[1]
    panels = math.ceil(n / JOINTS_PER_PANEL)
    by_number = panels > MAX_JOINT_PANELS
    rows = 1 if by_number else panels
    axes = _figure(10, 5.2 if rows == 1 else 1.2 + 2.9 * rows, rows)
    if t.size == 0:
        _note(axes[0], "No trajectory samples in this plan")
    lim = None if joint_limit_rad is None or not t.size else math.degrees(joint_limit_rad)
    for p, ax in enumerate(axes):
        joints = range(n) if by_number else range(p * JOINTS_PER_PANEL, min(n, (p + 1) * JOINTS_PER_PANEL))
        for j in joints:
            if by_number:
                colour, style = matplotlib.colormaps["turbo"](0.05 + 0.9 * j / max(n - 1, 1)), "-"
            else:
                colour, style = JOINT_COLOURS[(j // 2) % len(JOINT_COLOURS)], "-" if j % 2 == 0 else "--"
            ax.plot(t, np.degrees(q[:, j]), color=colour, ls=style, lw=1.4, label=f"q{j + 1}")
        if lim is not None:
            for sign in (1, -1):
                ax.axhline(sign * lim, color=LIMIT_COLOR, ls="--", lw=1.2)
            ax.text(0.995, lim, f"joint limit ±{lim:g}°", transform=ax.get_yaxis_transform(), ha="right",
                    va="top", fontsize=8, color=LIMIT_COLOR, bbox={"fc": "white", "ec": "none", "alpha": 0.8,
                                                                  "pad": 1.0})
        ax.set_ylabel("joint angle (deg)")
        ax.grid(alpha=0.3)
        if t.size and not by_number:
            count = len(joints)
            order = [*range(0, count, 2), *range(1, count, 2)]  # a row per U-joint
            _key(ax, order, ncols=2, title=f"U{joints[0] // 2 + 1}–U{joints[-1] // 2 + 1}")
    if t.size and by_number:
        bar = axes[0].figure.colorbar(ScalarMappable(BoundaryNorm(np.arange(0.5, n + 1.5), 256), "turbo"),
                                      ax=axes[0], label="joint number", pad=0.01)
        bar.locator = MaxNLocator(integer=True)
        bar.update_ticks()
    return _finish(axes, title, marks)


def plot_end_effector(t_s, p_base_tip, k_base_tip, marks: NodeMarks | None = None, p_target=None, k_target=None,
                      title: str = "End point and end direction") -> Figure:
    """End point (S, 3) m and direction (S, 3) against time, base frame; the node targets (K, 3) at
    ``marks.t_s``."""
    t, p = _check_series(t_s, "p_base_tip", p_base_tip, 3)
    _, k = _check_series(t_s, "k_base_tip", k_base_tip, 3)
    ax_p, ax_k = _figure(10, 6.4, 2)
    colors = ("#1f77b4", "#2ca02c", "#d62728")
    for ax, series, targets, names, unit in (
        (ax_p, p, p_target, ("x", "y", "z"), "end point (m)"),
        (ax_k, k, k_target, ("kx", "ky", "kz"), "end direction (unit vector)"),
    ):
        for j in range(3):
            ax.plot(t, series[:, j], color=colors[j], lw=1.6, label=names[j])
        if targets is not None and marks is not None:
            tg = np.asarray(targets, dtype=float).reshape(-1, 3)
            for j in range(3):
                ax.plot(marks.t_s, tg[:, j], ls="none", marker="o", ms=6, mfc="none", mec=colors[j], mew=1.4,
                        zorder=3, label="node targets" if j == 0 else None)
        ax.set_ylabel(unit)
        ax.grid(alpha=0.3)
        _key(ax)
        if t.size == 0:
            _note(ax, "No trajectory samples in this plan")
    return _finish([ax_p, ax_k], title, marks)


def plot_clearance(t_s, clearance_m, margin_m: float | None = None, marks: NodeMarks | None = None,
                   node_clearance_m=None, node_default_clearance_m=None, ceiling_m: float | None = None,
                   title: str = "Clearance to the environment", least: tuple[float, float] | None = None) -> Figure:
    """Clearance (mm) against time with the margin line; ``clearance_m`` (S,) m, ``inf`` without an
    environment; the node clearances (K,), planned and with the default arm parameters, at ``marks.t_s``.
    Where the curve reaches ``ceiling_m`` (:func:`hyperik.clearance.capsules.own_links_ceiling_m`), a line and
    a note say why it is flat.  The least clearance is marked with its time and phase: ``least`` (t s,
    clearance m) from the plan's dense check (it may lie between the rows), else the least of the rows."""
    t, c = _check_series(t_s, "clearance_m", np.asarray(clearance_m, dtype=float).reshape(-1))
    node_c = None if node_clearance_m is None else np.asarray(node_clearance_m, float).reshape(-1)
    node_d = None if node_default_clearance_m is None else np.asarray(node_default_clearance_m, float).reshape(-1)
    fin = np.isfinite(c)
    at_ceiling = (ceiling_m is not None and 0 < ceiling_m and np.any(fin)
                  and float(np.max(c[fin])) >= ceiling_m - CEILING_TOLERANCE_M)
    (ax,) = _figure(10, 4.6 + 0.25 * at_ceiling, bottom_in=0.6 + 0.25 * at_ceiling)
    ax.set_ylabel("clearance (mm)")
    has_any = np.any(fin) or any(v is not None and np.any(np.isfinite(v)) for v in (node_c, node_d))
    if not has_any:
        ax.set_xlim(*(t[[0, -1]] if t.size and t[-1] > t[0] else (0, 1)))
        ax.set_yticks([])
        _note(ax, "No environment in this plan:\nclearance is not defined (infinite).")
        return _finish([ax], title, marks)
    ax.plot(t, np.where(fin, c, np.nan) * 1e3, color="#1f77b4", lw=1.6, label="clearance")
    if marks is not None:
        for values, style, label in ((node_d, {"marker": "x", "color": "0.45", "mew": 1.5}, "nodes, default psi/rho"),
                                     (node_c, {"marker": "o", "color": "#1f77b4"}, "nodes, planned")):
            if values is None:
                continue
            ok = np.isfinite(values)
            ax.plot(marks.t_s[ok], values[ok] * 1e3, ls="none", ms=6, zorder=3, label=label, **style)
    ax.axhline(0.0, color=LIMIT_COLOR, lw=1.2, label="contact (0 mm)")
    if margin_m is not None and np.isfinite(margin_m):
        ax.axhline(margin_m * 1e3, color=MARGIN_COLOR, ls="--", lw=1.4, label=f"margin {margin_m * 1e3:g} mm")
    if at_ceiling:
        ceiling_mm = f"{ceiling_m * 1e3:g} mm"
        ax.axhline(ceiling_m * 1e3, color=CEILING_COLOUR, ls=":", lw=1.4, label=f"ceiling {ceiling_mm}")
        ax.figure.text(ax.get_position().x0, 0.1 / ax.figure.get_size_inches()[1],
                       f"Ceiling: the clearance counts the arm's own links too.  Links two apart are one link "
                       f"length apart, so it never exceeds {ceiling_mm}\n(the link length less two link radii).  "
                       f"Flat at {ceiling_mm}: the arm is straight there and the environment is farther away.",
                       fontsize=8, color="0.3", va="bottom", ha="left")
    if np.any(fin):
        if least is not None and np.all(np.isfinite(least)):
            t_least, c_least = float(least[0]), float(least[1])
        else:
            i = int(np.nanargmin(np.where(fin, c, np.nan)))
            t_least, c_least = float(t[i]), float(c[i])
        phase = next((f"\nin the {name}" for name, t0, t1 in (marks.spans if marks is not None else ())
                      if t0 <= t_least <= t1), "\nin the mission" if marks is not None and marks.spans else "")
        # Below the least clearance, where the curve never is, and towards the plot's middle, off a node's line
        left = t[-1] > t[0] and t_least > 0.5 * (t[0] + t[-1])
        ax.annotate(f"min {c_least * 1e3:.1f} mm\nat t = {t_least:.2f} s{phase}", (t_least, c_least * 1e3),
                    xytext=(-14 if left else 14, -10), textcoords="offset points", ha="right" if left else "left",
                    va="top", fontsize=8, arrowprops={"arrowstyle": "->", "color": "0.3"})
    ax.grid(alpha=0.3)
    _key(ax)
    return _finish([ax], title, marks)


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
    """|joint velocity| (S, n) and |acceleration| (S, n) over their limits (one or (n,), None: not given)
    against time, limit line at 1."""
    dq_rad_s = np.asarray(dq_rad_s, dtype=float)
    n = dq_rad_s.shape[1] if dq_rad_s.ndim == 2 else -1
    t, dq = _check_series(t_s, "dq_rad_s", dq_rad_s, n)
    _, ddq = _check_series(t_s, "ddq_rad_s2", ddq_rad_s2, n)
    axes = _figure(10, 6.4, 2)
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
        each = LineCollection([np.column_stack([t, ratio[:, j]]) for j in range(n)], colors="#7f9fbf",
                              linewidths=0.7, alpha=0.5, label="each joint")
        ax.add_collection(each)
        peak = ratio.max(axis=1)
        ax.plot(t, peak, color="#1a3d6d", lw=1.8, label=f"largest (peak {peak.max():.2f})")
        ax.axhline(1.0, color=LIMIT_COLOR, ls="--", lw=1.4, label=f"limit {np.max(limit):.4g} {unit}"
                   if np.ptp(limit) == 0 else "limit (per joint)")
        ax.set_ylim(0, max(1.1, 1.05 * peak.max()))
        _key(ax)
    return _finish(axes, title, marks)
