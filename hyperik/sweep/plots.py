"""The plots of a sweep (Agg canvas, no pyplot): each metric against each swept key, and heat maps when two
keys are swept.  Position errors are on a log scale (they are rounding, 1e-16 m and so).  A key that is not
numeric is drawn as evenly spaced labels.  A failed plan is a red cross; a case that raised or has not run has
no metrics and shows nowhere.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import matplotlib
import numpy as np
from matplotlib import patheffects
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure

from hyperik.report.png import figure, save_png
from hyperik.sweep.record import METRICS, Row, SweepResults
from hyperik.sweep.spec import value_text

PLOTS = "plots"
DPI = 110
FAIL_COLOR = "#c0392b"
MAX_LEGEND_GROUPS = 8
MAX_CELL_LABELS = 12

# metric -> (panel title, quantity on the axis, unit shown, factor from the stored SI value to the unit shown)
METRIC_AXES = {
    "min_clearance_m": ("min clearance along the path", "clearance", "mm", 1e3),
    "min_clearance_default_m": ("min clearance at the nodes, default psi and rho", "clearance", "mm", 1e3),
    "duration_s": ("duration of the motion", "duration", "s", 1.0),
    "max_position_error_m": ("max position error at the nodes", "position error", "m", 1.0),
    "solve_time_s": ("time solving the nodes (IK and clearance search)", "time", "s", 1.0),
}
LOG_METRICS = ("max_position_error_m",)


def _no_value(ax, metric: str) -> None:
    text = "no value in any case" + (" (free space)" if "clearance" in metric else "")
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center", fontsize=10, color="0.3",
            bbox={"boxstyle": "round,pad=0.6", "fc": "#f4f4f4", "ec": "0.6"})


def _positions(values: list) -> tuple[np.ndarray, list[str] | None]:
    """Where the key's values go on an axis: the numbers themselves, or 0..n-1 with labels."""
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        return np.array(values, dtype=float), None
    return np.arange(len(values), dtype=float), [value_text(v) for v in values]


def scaled_metric(row: Row, metric: str) -> float:
    """A case's metric in the unit shown (NaN where it has none)."""
    value = row.metric(metric)
    return math.nan if value is None else value * METRIC_AXES[metric][3]


def plot_against_key(results: SweepResults, index: int) -> Figure:
    """Every metric (and the share of plans that succeeded) against key ``index``: one line per combination
    of the other keys' values."""
    key = results.keys[index]
    values = results.key_values(index)
    where, labels = _positions(values)
    position = {value_text(v): x for v, x in zip(values, where)}
    groups: dict[tuple, list[Row]] = {}
    for row in results.rows:
        rest = tuple(value_text(v) for i, v in enumerate(row.values) if i != index)
        groups.setdefault(rest, []).append(row)
    others = [k for i, k in enumerate(results.keys) if i != index]
    fig = figure(13, 7.6, DPI)
    fig.set_layout_engine("constrained")
    axes = fig.subplots(2, 3).ravel()
    colors = matplotlib.colormaps["viridis"]
    legend = len(groups) <= MAX_LEGEND_GROUPS
    for ax, metric in zip(axes, METRICS):
        label, quantity, unit, _ = METRIC_AXES[metric]
        drawn = False
        for g, (rest, rows) in enumerate(sorted(groups.items())):
            xs = np.array([position[value_text(r.values[index])] for r in rows])
            ys = np.array([scaled_metric(r, metric) for r in rows])
            order = np.argsort(xs)
            color = colors(0.1 + 0.8 * g / max(len(groups) - 1, 1)) if len(groups) > 1 else "#1f77b4"
            name = ", ".join(f"{k}={v}" for k, v in zip(others, rest)) if legend else None
            if np.any(np.isfinite(ys)):
                drawn = True
                ax.plot(xs[order], ys[order], "o-", color=color, lw=1.4, ms=4, label=name)
            failed = np.array([r.success is False for r in rows])
            if np.any(failed & np.isfinite(ys)):
                ax.plot(xs[failed], ys[failed], "x", color=FAIL_COLOR, ms=9, mew=2)
        if not drawn:
            _no_value(ax, metric)
        elif metric in LOG_METRICS and all(
            v > 0 for v in (scaled_metric(r, metric) for r in results.rows) if math.isfinite(v)
        ):
            ax.set_yscale("log")
        ax.set_title(label, fontsize=10)
        ax.set_ylabel(f"{quantity} ({unit})", fontsize=9)
        _key_axis(ax, key, where, labels)
    ax = axes[len(METRICS)]
    share = []
    for v in values:
        text = value_text(v)
        rows = [r for r in results.rows if value_text(r.values[index]) == text and r.success is not None]
        share.append(100.0 * sum(r.success for r in rows) / len(rows) if rows else math.nan)
    width = 0.6 * (np.min(np.diff(np.sort(where))) if where.size > 1 else 1.0)
    bars = ax.bar(where, np.nan_to_num(share), width=width, color="#5cb97a", edgecolor="#17622f")
    for bar, s in zip(bars, share):
        if s < 100:
            bar.set_color("#e0625a")
    ax.set_ylim(0, 105)
    ax.set_title("plans that succeeded", fontsize=10)
    ax.set_ylabel("cases (%)", fontsize=9)
    _key_axis(ax, key, where, labels)
    if 1 < len(groups) <= MAX_LEGEND_GROUPS:
        handles, names = next((h for h in (a.get_legend_handles_labels() for a in axes) if h[0]), ([], []))
        if handles:
            fig.legend(handles, names, loc="outside lower center", ncols=min(len(handles), 4), fontsize=8,
                       frameon=False)
    fig.suptitle(f"Sweep of {key}: {results.mission_name}", fontweight="bold")
    return fig


def _key_axis(ax, key: str, where: np.ndarray, labels: list[str] | None) -> None:
    """The swept key's axis: a tick at each value swept (its text as given), where there are few enough to
    read; else, for numbers, matplotlib's own ticks."""
    ax.set_xlabel(key, fontsize=9)
    if labels is None and len(where) <= MAX_CELL_LABELS:
        labels = [f"{x:g}" for x in where]
    if labels is not None:
        ax.set_xticks(where, labels, rotation=30 if max(len(s) for s in labels) > 6 else 0, fontsize=8)
    ax.grid(alpha=0.3)
    ax.tick_params(labelsize=8)


def plot_heatmaps(results: SweepResults) -> Figure:
    """Two swept keys: each metric as a heat map over their grid (rows: the first key, columns: the second);
    a failed plan's cell is crossed, a case without a value is blank."""
    if len(results.keys) != 2:
        raise ValueError("heat maps need exactly two swept keys")
    rows_v, cols_v = results.key_values(0), results.key_values(1)
    r_at = {value_text(v): i for i, v in enumerate(rows_v)}
    c_at = {value_text(v): j for j, v in enumerate(cols_v)}
    grid = {m: np.full((len(rows_v), len(cols_v)), np.nan) for m in (*METRICS, "success")}
    for row in results.rows:
        i, j = r_at[value_text(row.values[0])], c_at[value_text(row.values[1])]
        for m in METRICS:
            grid[m][i, j] = scaled_metric(row, m)
        grid["success"][i, j] = math.nan if row.success is None else float(row.success)
    fig = figure(14, 8.4, DPI)
    fig.set_layout_engine("constrained")
    axes = fig.subplots(2, 3).ravel()
    label_cells = len(rows_v) <= MAX_CELL_LABELS and len(cols_v) <= MAX_CELL_LABELS
    for ax, m in zip(axes, (*METRICS, "success")):
        data = grid[m]
        if m == "success":
            title, bar_label, cmap = "plan succeeded (1) or failed (0)", "succeeded", "RdYlGn"
        else:
            title, quantity, unit, _ = METRIC_AXES[m]
            bar_label, cmap = f"{quantity} ({unit})", "viridis"
        ax.set_title(title, fontsize=10)
        if not np.any(np.isfinite(data)):
            _no_value(ax, m)
        else:
            finite = data[np.isfinite(data)]
            lo, hi = (0.0, 1.0) if m == "success" else (float(finite.min()), float(finite.max()))
            if hi <= lo:  # one value everywhere: a plain colour, not a scale of rounding noise
                pad = 0.01 * abs(lo) or 1.0
                lo, hi = lo - pad, hi + pad
            if m in LOG_METRICS and lo > 0:
                image = ax.imshow(data, cmap=cmap, norm=LogNorm(lo, hi), origin="lower", aspect="auto")
            else:
                image = ax.imshow(data, cmap=cmap, vmin=lo, vmax=hi, origin="lower", aspect="auto")
            fig.colorbar(image, ax=ax, label=bar_label, shrink=0.9)
            if label_cells:
                for (i, j), v in np.ndenumerate(data):
                    if np.isfinite(v):
                        ax.text(j, i, f"{v:.3g}", ha="center", va="center", fontsize=7, color="w",
                                path_effects=[patheffects.withStroke(linewidth=2, foreground="0.15")])
        fi, fj = np.nonzero(grid["success"] == 0.0)
        ax.plot(fj, fi, "x", color=FAIL_COLOR, ms=12, mew=2.5, linestyle="none")
        ax.set_xticks(range(len(cols_v)), [value_text(v) for v in cols_v], fontsize=8,
                      rotation=30 if any(len(value_text(v)) > 6 for v in cols_v) else 0)
        ax.set_yticks(range(len(rows_v)), [value_text(v) for v in rows_v], fontsize=8)
        ax.set_xlabel(results.keys[1], fontsize=9)
        ax.set_ylabel(results.keys[0], fontsize=9)
    fig.suptitle(f"Sweep of {results.keys[0]} and {results.keys[1]}: {results.mission_name}",
                 fontweight="bold")
    return fig


def draw_sweep_plots(results: SweepResults) -> dict[str, bytes]:
    """Write every plot of the sweep into ``<sweep folder>/plots``; return the PNG bytes by file name
    (``plots/vs_<key>.png`` per key, ``plots/heatmap.png`` for two keys), in page order."""
    folder = Path(results.out_dir) / PLOTS
    figures: dict[str, Figure] = {}
    if len(results.keys) == 2:
        figures["heatmap.png"] = plot_heatmaps(results)
    for index, key in enumerate(results.keys):
        name = re.sub(r"[^A-Za-z0-9._-]+", "_", key).strip("_")
        figures[f"vs_{name}.png"] = plot_against_key(results, index)
    return {f"{PLOTS}/{name}": save_png(fig, folder / name) for name, fig in figures.items()}
