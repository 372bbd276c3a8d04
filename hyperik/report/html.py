"""``report.html``: one self-contained page (inline CSS and script, images as data URIs, no requests)."""

from __future__ import annotations

import base64
import math
from html import escape

import numpy as np

from hyperik.report.plan_files import MISSION_PHASE, PHASES, PlanFiles
from hyperik.report.viewer import CSS as VIEWER_CSS

SUMMARY_ORDER = (
    "mission", "success", "reason", "dof", "link_length_m", "link_radius_m", "nodes", "mission_nodes",
    "inserted_nodes", "duration_s", "timing_mode", "phases", "min_clearance_m", "min_clearance_nodes_m",
    "min_clearance_default_m", "clearance_margin_m", "worst_clearance", "max_position_error_m",
    "max_direction_error_rad", "max_velocity_ratio", "max_acceleration_ratio", "max_path_deviation_m",
    "max_joint_velocity_rad_s", "max_joint_acceleration_rad_s2", "seed", "version",
)

# Captions of the images, in the order they appear.
FIGURES = (
    ("snapshots.png", "The arm at the nodes, with the environment"),
    ("joints.png", "Joint angles"),
    ("end_effector.png", "End point and end direction"),
    ("clearance.png", "Clearance to the environment"),
    ("velocity.png", "Joint velocity and acceleration against their limits"),
    ("base_motion.png", "The free-floating base: attitude and position in the inertial frame"),
)

CSS = """
body { font-family: system-ui, -apple-system, "Segoe UI", Helvetica, Arial, sans-serif; margin: 0;
       background: #f5f6f8; color: #1d2330; }
main { max-width: 1180px; margin: 0 auto; padding: 24px 28px 48px; }
h1 { font-size: 1.7em; margin: 0 0 4px; } h2 { font-size: 1.25em; margin: 30px 0 10px; }
.sub { color: #5a6372; margin: 0 0 16px; }
.banner { padding: 14px 18px; border-radius: 8px; font-size: 1.15em; font-weight: 600; margin: 12px 0 20px; }
.banner.ok { background: #e3f5e8; color: #17622f; border: 2px solid #5cb97a; }
.banner.fail { background: #fde8e7; color: #8e1c17; border: 2px solid #e0625a; }
.banner .why { display: block; font-weight: 400; font-size: 0.9em; margin-top: 4px; overflow-wrap: anywhere; }
table { border-collapse: collapse; background: #fff; font-size: 0.88em; }
th, td { border: 1px solid #d9dde4; padding: 4px 8px; text-align: right; white-space: nowrap; }
th { background: #eef1f5; } td.l, th.l { text-align: left; }
table.nodes th { white-space: normal; max-width: 9em; vertical-align: bottom; }
table.nodes td.note { white-space: normal; min-width: 16em; max-width: 36em; }
table.summary { width: 100%; table-layout: fixed; }
table.summary td:first-child { width: 17em; text-align: left; color: #4a5263; }
table.summary td.l { white-space: normal; overflow-wrap: anywhere; }
table.phases { margin: 2px 0; table-layout: auto; }
table.summary table.phases th, table.summary table.phases td { overflow-wrap: normal; }
table.phases th { white-space: normal; vertical-align: bottom; }
table.summary table.phases td:first-child { width: auto; color: inherit; }
table.phases td.note { white-space: normal; text-align: left; }
tr.bad td { background: #fff1f0; } tr.inserted td { color: #6b7280; font-style: italic; }
.scroll { overflow-x: auto; max-width: 100%; }
.scroll th:first-child, .scroll td:first-child { position: sticky; left: 0; z-index: 1;
       box-shadow: inset -1px 0 0 #b9c0cc; }
.scroll td:first-child { background: #fff; } .scroll th:first-child { background: #eef1f5; }
.scroll tr.bad td:first-child { background: #fff1f0; }
figure { margin: 0 0 22px; background: #fff; padding: 10px; border: 1px solid #d9dde4; border-radius: 6px; }
figure img, figure video { max-width: 100%; height: auto; display: block; margin: 0 auto; }
figcaption { color: #5a6372; font-size: 0.9em; margin-top: 6px; text-align: center; }
pre { background: #1f2430; color: #e6e6e6; padding: 14px; border-radius: 6px; overflow-x: auto;
      font-size: 0.85em; line-height: 1.35; }
details summary { cursor: pointer; color: #2b6cb0; margin: 10px 0; }
footer { color: #8a93a3; font-size: 0.8em; margin-top: 36px; }
"""


def format_value(key: str, value) -> str:
    """A summary value as text with the unit its key names (``_m``, ``_rad``, ``_s``, ``_rad_s``, ...)."""
    if value is None:
        return "n/a"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if not isinstance(value, float):
        return str(value)
    if math.isnan(value):
        return "n/a"
    if math.isinf(value):
        return "∞" if value > 0 else "−∞"
    number = f"{value:.6g}"
    if key.endswith("_rad_s2"):
        return f"{number} rad/s² ({math.degrees(value):.4g}°/s²)"
    if key.endswith("_rad_s"):
        return f"{number} rad/s ({math.degrees(value):.4g}°/s)"
    if key.endswith("_rad"):
        return f"{number} rad ({math.degrees(value):.4g}°)"
    if key.endswith("_m"):
        return f"{number} m ({value * 1e3:.4g} mm)" if abs(value) < 1 else f"{number} m"
    if key.endswith("_s"):
        return f"{number} s"
    return number


def _nested(key: str, value) -> str:
    """A summary value, perhaps a mapping or a list, as one line of text."""
    if isinstance(value, dict):
        return ", ".join(f"{k}: {_nested(str(k), v)}" for k, v in value.items()) or "–"
    if isinstance(value, list):
        return "[" + ", ".join(_nested(key, v) for v in value) + "]"
    return format_value(key, value)


def _cell(value: float, scale: float = 1.0, fmt: str = ".4g") -> str:
    if value is None or not np.isfinite(value):
        return "∞" if value is not None and np.isinf(value) and value > 0 else "–"
    return format(value * scale, fmt)


PHASE_COLUMNS = ("phase", "rows", "t of the rows (s)", "duration (s)", "planner", "seed", "path length (rad)",
                 "before shortening (rad)", "waypoints", "note")
# The summary keys of a transfer shown in their own columns of the phases table (the rest go to its note).
_TRANSFER_CELLS = ("planner", "seed", "path_length_rad", "raw_path_length_rad", "waypoints")


def _phase_table(summary: dict) -> str:
    """summary.json's ``phases`` (rows and times) and each transfer's block (``approach``, ``retreat``) as one
    table, a row per phase; "" where the summary has neither."""
    parts = {entry.get("phase"): entry for entry in summary.get("phases") or [] if isinstance(entry, dict)}
    names = list(parts) + [name for name in PHASES if isinstance(summary.get(name), dict) and name not in parts]
    names.sort(key=lambda name: PHASES.index(name) if name in PHASES else len(PHASES))
    if not names:
        return ""
    body = []
    for name in names:
        part, transfer = parts.get(name, {}), summary.get(name) if name != MISSION_PHASE else None
        transfer = transfer if isinstance(transfer, dict) else {}
        first, last = part.get("first_row"), part.get("last_row")
        start, end = part.get("start_s"), part.get("end_s")
        duration = transfer.get("duration_s", end - start if _numbers(start, end) else None)
        note = [str(value) if key == "reason" else f"{key}: {_nested(key, value)}"
                for key, value in transfer.items()
                if key not in (*_TRANSFER_CELLS, "duration_s", "found") and value is not None]
        if transfer.get("found") is False:
            note.insert(0, "not found")
        times = f"{_cell(start, fmt='.3f')}–{_cell(end, fmt='.3f')}" if _numbers(start, end) else "–"
        cells = [f"{first}–{last}" if _numbers(first, last) else "–", times, _cell(duration, fmt=".3f"), *[_transfer_cell(key, transfer.get(key)) for key in _TRANSFER_CELLS]]
        bad = ' class="bad"' if transfer.get("found") is False else ""
        body.append(f'<tr{bad}><td class="l">{escape(str(name))}</td>' + "".join(f"<td>{escape(c)}</td>" for c in cells)
                    + f'<td class="note">{escape("; ".join(note))}</td></tr>')
    head = "".join(f'<th class="l">{escape(c)}</th>' if c in ("phase", "note") else f"<th>{escape(c)}</th>"
                   for c in PHASE_COLUMNS)
    return (f'<div class="scroll"><table class="phases"><thead><tr>{head}</tr></thead><tbody>{"".join(body)}'
            "</tbody></table></div>")


def _numbers(*values) -> bool:
    return all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)


def _transfer_cell(key: str, value) -> str:
    if value is None:
        return "–"
    if key.endswith("_rad") and _numbers(value):
        return _cell(value, fmt=".3f")
    return str(value)


def _summary_rows(plan: PlanFiles) -> str:
    summary = plan.summary
    phases = _phase_table(summary)
    shown = {"phases", *PHASES} - {MISSION_PHASE} if phases else set()  # in the phases table
    keys = [k for k in SUMMARY_ORDER if k in summary] + sorted(k for k in summary if k not in SUMMARY_ORDER)
    margin = plan.number("clearance_margin_m")
    rows = []
    for key in keys:
        if key in shown:
            if key == "phases":
                rows.append(f'<tr><td>phases</td><td class="l">{phases}</td></tr>')
            continue
        value = summary[key]
        number = isinstance(value, (int, float))
        bad = ((key in ("max_velocity_ratio", "max_acceleration_ratio") and number and value > 1.0)
               or (key == "min_clearance_m" and number and margin is not None and value < margin)
               or (key == "success" and value is not True))
        cls = ' class="bad"' if bad else ""
        rows.append(f"<tr{cls}><td>{escape(key)}</td><td class=\"l\">{escape(_nested(key, value))}</td></tr>")
    return "\n".join(rows)


def _group_list(values: np.ndarray, scale: float) -> str:
    return ", ".join(_cell(v, scale, ".3g") for v in values) if values.size else "–"


def _node_rows(plan: PlanFiles) -> str:
    nodes = plan.nodes
    margin = plan.number("clearance_margin_m")
    rows = []
    for i in range(nodes.count):
        near = margin is not None and np.isfinite(nodes.clearance_m[i]) and nodes.clearance_m[i] < margin
        flags = (("inserted", nodes.inserted[i]), ("bad", near), ("bad", not nodes.solved[i]))
        classes = [name for name, on in flags if on]
        cls = f' class="{" ".join(classes)}"' if classes else ""
        cells = [
            escape(nodes.label[i]),
            _cell(nodes.t_s[i], fmt=".6g"),
            "yes" if nodes.inserted[i] else "",
            ", ".join(_cell(v, fmt=".4f") for v in nodes.p_target[i]),
            ", ".join(_cell(v, fmt=".3f") for v in nodes.k_target[i]),
            _cell(nodes.position_error_m[i], 1e3, ".3g"),
            _cell(nodes.direction_error_rad[i], 180 / math.pi, ".3g"),
            _cell(nodes.clearance_m[i], 1e3, ".4g"),
            _cell(nodes.default_clearance_m[i], 1e3, ".4g"),
            escape(_group_list(nodes.psi_rad[i], 180 / math.pi)),
            escape(_group_list(nodes.rho[i], 1.0)),
        ]
        rows.append(f"<tr{cls}>" + "".join(f"<td>{c}</td>" for c in cells)
                    + f'<td class="l note">{escape(nodes.reason[i] or nodes.note[i])}</td></tr>')
    return "\n".join(rows)


def data_uri_png(data: bytes) -> str:
    return "data:image/png;base64," + base64.b64encode(data).decode("ascii")


# An animation larger than this is linked by its relative address (works from the plan folder), not embedded.
MAX_EMBEDDED_ANIMATION_BYTES = 4_000_000


def animation_html(name: str, data: bytes) -> str:
    """The animation file ``name`` (``*.gif`` or ``*.mp4``) as a figure, embedded as a data URI when it has at
    most ``MAX_EMBEDDED_ANIMATION_BYTES``, else by its relative file name."""
    video = name.lower().endswith(".mp4")
    mime = "video/mp4" if video else "image/gif"
    src = (f"data:{mime};base64," + base64.b64encode(data).decode("ascii")
           if len(data) <= MAX_EMBEDDED_ANIMATION_BYTES else escape(name))
    body = (f'<video src="{src}" autoplay loop muted playsinline controls></video>' if video
            else f'<img class="animation" alt="The arm moving along the trajectory" src="{src}">')
    caption = f"The motion over the whole trajectory ({escape(name)})"
    return f"<figure>{body}<figcaption>{caption}</figcaption></figure>"


def render_report(plan: PlanFiles, images: dict[str, bytes], animation: tuple[str, bytes] | None = None,
                  viewer: str = "") -> str:
    """The whole page for ``plan``: ``images`` the PNG files' bytes by name, ``animation`` the animation's
    file name and bytes (None: none), ``viewer`` the 3-D view's section (empty: none)."""
    summary, nodes = plan.summary, plan.nodes
    reason = summary.get("reason")
    if summary.get("success") is True:
        banner = '<div class="banner ok">&#10004; Plan succeeded</div>'
    else:
        why = escape(str(reason)) if reason not in (None, "") else "no reason recorded"
        banner = f'<div class="banner fail">&#10008; Plan failed<span class="why">{why}</span></div>'
    sub = (f"{summary['dof']}-DOF arm, link length {format_value('link_length_m', summary['link_length_m'])}, "
           f"{nodes.count} nodes, {plan.trajectory.samples} trajectory samples")
    figures = "\n".join(
        f'<figure><img alt="{escape(caption)}" src="{data_uri_png(images[name])}">'
        f"<figcaption>{escape(caption)} ({escape(name)})</figcaption></figure>"
        for name, caption in FIGURES if name in images
    )
    joint_head = '<th class="l">node</th>' + "".join(f"<th>q{j + 1}</th>" for j in range(nodes.q_rad.shape[1]))
    joint_body = "\n".join(
        f'<tr><td class="l">{escape(nodes.label[i])}</td>'
        + "".join(f"<td>{_cell(v, 180 / math.pi, '.2f')}</td>" for v in nodes.q_rad[i]) + "</tr>"
        for i in range(nodes.count)
    )
    motion = ""
    if viewer:
        motion += f"<h2>3-D view</h2>\n{viewer}\n"
    if animation is not None:
        motion += f"<h2>Animation</h2>\n{animation_html(*animation)}\n"
    title = escape(plan.mission_name)
    version = escape(str(summary.get("version", "")))
    return html_page(f"hyperik plan: {title}", CSS + (VIEWER_CSS if viewer else ""), f"""<h1>Mission: {title}</h1>
<p class="sub">{escape(sub)}</p>
{banner}
<h2>Summary</h2>
<table class="summary">
{_summary_rows(plan)}
</table>
{motion}<h2>Nodes</h2>
<div class="scroll">
<table class="nodes">
<thead><tr><th class="l">node</th><th>t (s)</th><th>inserted</th><th>target x, y, z (m)</th>
<th>target direction kx, ky, kz</th><th>position error (mm)</th><th>direction error (deg)</th><th>clearance (mm)</th><th>default clearance (mm)</th><th>psi (deg)</th>
<th>rho (L)</th><th class="l">note</th></tr></thead>
<tbody>
{_node_rows(plan)}
</tbody>
</table>
</div>
<details><summary>Joint angles at the nodes (deg)</summary>
<div class="scroll"><table class="joints"><thead><tr>{joint_head}</tr></thead><tbody>
{joint_body}
</tbody></table></div>
</details>
<h2>Plots</h2>
{figures}
<h2>Mission file</h2>
<pre>{escape(plan.mission_yaml)}</pre>
<footer>Built by hyperik {version} from the files of the plan folder.</footer>
""")


def html_page(title: str, css: str, body: str) -> str:
    """A self-contained page (the report's, the sweep's): ``title`` (escaped), style ``css``, ``body``."""
    return f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>{title}</title>
<style>{css}</style>
</head>
<body>
<main>
{body}</main>
</body>
</html>
"""
