"""``sweep.html``: the sweep's self-contained page (the plan report's style, plots embedded as data URIs), and
:func:`build_sweep_report`, which rebuilds the table, the plots and the page of a sweep folder from its files.
"""

from __future__ import annotations

from html import escape
from pathlib import Path

from hyperik import __version__
from hyperik.atomic import atomic_write_bytes
from hyperik.report.html import CSS, data_uri_png, html_page
from hyperik.sweep import record as rec
from hyperik.sweep.plots import METRIC_AXES, draw_sweep_plots, scaled_metric
from hyperik.sweep.record import METRICS, STATUS_ERROR, STATUS_SUCCEEDED, Row, SweepResults, read_results
from hyperik.sweep.spec import value_text

PAGE = "sweep.html"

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
