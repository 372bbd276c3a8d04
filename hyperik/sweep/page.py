"""``sweep.html``, the sweep's self-contained page (the plan report's style, plots embedded as data URIs), and
its plots (Agg canvas, no pyplot): each metric against each swept key, heat maps when two keys are swept
(position errors on a log scale, a key that is not numeric as evenly spaced labels, a failed plan a red cross,
a case without metrics nowhere).  :func:`build_sweep_report` rebuilds the table, plots and page of a folder.
"""

from __future__ import annotations

import math
import re
from html import escape
from pathlib import Path

import matplotlib
import numpy as np
from matplotlib import patheffects
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure

from hyperik import __version__
from hyperik.atomic import atomic_write_bytes
from hyperik.report.html import CSS, data_uri_png, html_page
from hyperik.report.png import figure, save_png
from hyperik.sweep import record as rec
from hyperik.sweep.record import METRICS, STATUS_ERROR, STATUS_SUCCEEDED, Row, SweepResults, read_results
from hyperik.sweep.spec import value_text

PAGE = "sweep.html"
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


EXTRA_CSS = """
table.cases th { white-space: normal; max-width: 10em; vertical-align: bottom; }
td.reason { text-align: left; white-space: normal; max-width: 32em; }
tr.notrun td { color: #8a93a3; font-style: italic; }
"""


def _breakable(name: str) -> str:
    """A key or column name as HTML that may wrap after its dots and underscores."""
    return escape(name).replace(".", ".<wbr>").replace("_", "_<wbr>")


def _metric_cell(row: Row, metric: str) -> str:
    return "–" if row.metric(metric) is None else f"{scaled_metric(row, metric):.4g}"


def _case_rows(results: SweepResults) -> str:
    out = []
    for row in results.rows:
        bad = ' class="bad"' if row.status != STATUS_SUCCEEDED else ""
        cls = ' class="notrun"' if row.record is None else bad
        folder = (row.record or {}).get("folder")
        name = escape(row.case_id)
        if folder and (results.out_dir / folder / "report.html").is_file():
            name = f'<a href="{escape(f"{folder}/report.html")}">{name}</a>'
        success = "–" if row.success is None else ("yes" if row.success else "no")
        cells = [f'<td class="l">{name}</td>',
                 *(f"<td>{escape(value_text(v))}</td>" for v in row.values),
                 f"<td>{success}</td>", f'<td class="reason">{escape(row.reason)}</td>',
                 *(f"<td>{_metric_cell(row, m)}</td>" for m in METRICS)]
        out.append(f"<tr{cls}>" + "".join(cells) + "</tr>")
    return "\n".join(out)


def _banner(results: SweepResults) -> str:
    total = len(results.rows)
    ok = sum(r.status == STATUS_SUCCEEDED for r in results.rows)
    errors = sum(r.status == STATUS_ERROR for r in results.rows)
    not_run = sum(r.record is None for r in results.rows)
    failed = total - ok - errors - not_run
    if ok == total:
        return f'<div class="banner ok">&#10004; All {total} plans succeeded</div>'
    parts = [f"{n} {what}" for n, what in ((failed, "plans failed"), (errors, "cases raised an error"),
                                             (not_run, "cases have not run")) if n]
    return (f'<div class="banner fail">&#10008; {ok} of {total} plans succeeded'
            f'<span class="why">{escape(", ".join(parts))}</span></div>')


def render_sweep_page(results: SweepResults, images: dict[str, bytes]) -> str:
    """The whole page; ``images`` maps the plot file names (relative to the sweep folder) to PNG bytes."""
    d = results.definition
    title = escape(results.mission_name)
    sizes = " × ".join(f"{k} ({len(v)})" for k, v in zip(results.keys, d["values"]))
    sub = f"{len(results.rows)} cases: {sizes}; mission {d.get('mission', '')}"
    key_rows = "\n".join(
        f'<tr><td class="l">{escape(k)}</td><td class="l">{escape(", ".join(map(value_text, v)))}</td></tr>'
        for k, v in zip(results.keys, d["values"])
    )
    head = ('<th class="l">case</th>' + "".join(f"<th>{_breakable(k)}</th>" for k in results.keys)
            + '<th>success</th><th class="l">reason</th>'
            + "".join(f'<th title="sweep.csv: {m} (SI units)">{escape(METRIC_AXES[m][0])} ({METRIC_AXES[m][2]})</th>'
                      for m in METRICS))
    figures = "\n".join(
        f'<figure><img alt="{escape(name)}" src="{data_uri_png(data)}">'
        f"<figcaption>{escape(name)}</figcaption></figure>"
        for name, data in images.items()
    )
    return html_page(f"hyperik sweep: {title}", CSS + EXTRA_CSS, f"""<h1>Sweep: {title}</h1>
<p class="sub">{escape(sub)}</p>
{_banner(results)}
<h2>Swept keys</h2>
<table class="summary">
{key_rows}
</table>
<h2>Cases</h2>
<p class="sub">Each case's plan folder is <code>cases/&lt;case&gt;</code> (<code>.failed</code> when its plan
failed); the table is <code>sweep.csv</code>.</p>
<div class="scroll">
<table class="cases">
<thead><tr>{head}</tr></thead>
<tbody>
{_case_rows(results)}
</tbody>
</table>
</div>
<h2>Plots</h2>
{figures}
<h2>Mission file</h2>
<pre>{escape(str(d.get("mission_yaml", "")))}</pre>
<footer>Built by hyperik {escape(__version__)} from the files of the sweep folder.</footer>
""")


def build_sweep_report(out_dir: Path | str) -> list[Path]:
    """Rebuild ``sweep.csv``, the plots and ``sweep.html`` of the sweep folder ``out_dir`` from its
    definition and records; return the paths written."""
    out_dir = Path(out_dir)
    table = rec.write_table(out_dir)
    results = read_results(out_dir)
    images = draw_sweep_plots(results)
    page = out_dir / PAGE
    atomic_write_bytes(page, render_sweep_page(results, images).encode("utf-8"))
    return [table, *(out_dir / name for name in images), page]
