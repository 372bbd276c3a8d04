"""The interactive 3-D view of report.html: the plan's data as JSON (:func:`viewer_data`), drawn in the page
by ``assets/viewer.js`` (canvas 2-D, no library, no network), all inline (:func:`viewer_html`)."""

from __future__ import annotations

import json
import math
from functools import cache
from html import escape
from importlib import resources

import numpy as np

from hyperik.report import floating
from hyperik.report.animation import frame_rows
from hyperik.report.plan_files import PlanFiles
from hyperik.report.plots import PHASE_COLOURS
from hyperik.report.view3d import near_faces, view_box

MAX_FRAMES = 600
MAX_PATH_POINTS = 1000
MAX_SCENE_FACES = 3000
DECIMALS = 5  # 10 micrometres
PLAYBACK_S = 15.0  # a longer motion plays faster so that it lasts about this long

CSS = """
#viewer .bar { display: flex; flex-wrap: wrap; gap: 8px; align-items: center; margin: 6px 0;
               font-size: 0.9em; }
#viewer canvas { width: 100%; height: 560px; display: block; background: #fbfcfd; border: 1px solid #d9dde4;
                 border-radius: 6px; touch-action: none; cursor: grab; }
#viewer input[type=range] { flex: 1 1 300px; }
#viewer button { font: inherit; padding: 2px 9px; border: 1px solid #b9c0cc; border-radius: 4px;
                 background: #fff; cursor: pointer; }
#viewer button.on { background: #2b6cb0; color: #fff; border-color: #2b6cb0; }
#viewer-nodes { display: flex; flex-wrap: wrap; gap: 4px; }
#viewer .hint { color: #5a6372; font-size: 0.85em; }
#viewer-errors { color: #8e1c17; background: #fde8e7; }
"""


@cache
def viewer_script() -> str:
    return resources.files("hyperik.report").joinpath("assets/viewer.js").read_text(encoding="utf-8")


def _flat(values: np.ndarray) -> list:
    """A float array (finite: JSON has no NaN) as a flat list rounded to ``DECIMALS``."""
    return np.round(np.asarray(values, dtype=float).reshape(-1), DECIMALS).tolist()


def _finite_or_none(x: float) -> float | None:
    return round(float(x), 7) if math.isfinite(x) else None


def _scene(plan: PlanFiles, centre: np.ndarray, half: float) -> dict | None:
    """The scene's triangles with a corner inside 1.5 view cubes, evenly subsampled, as ``vertices`` (flat, m)
    and ``faces`` (flat vertex indices)."""
    if plan.scene is None:
        return None
    vertices = plan.scene.vertices
    faces = near_faces(vertices, plan.scene.faces, centre, 1.5 * half, MAX_SCENE_FACES)
    used, index = np.unique(faces, return_inverse=True)
    return {"vertices": _flat(vertices[used]), "faces": index.reshape(-1).astype(int).tolist()}


def viewer_data(plan: PlanFiles) -> dict:
    """What the 3-D view draws, a JSON-ready dict (m, s; the inertial frame where the base floats): ``frames``
    at up to ``MAX_FRAMES`` samples (``points``: 3(M+1) coordinates U1..UM, T each; ``clearance`` None where
    infinite; ``base`` its origin and axes' tips where it floats), ``nodes``, the tool ``path`` (flat), the
    ``scene``, the view cube (``centre``, ``half``) and ``playback_speed`` (simulated s per s of play)."""
    chain, traj, nodes = plan.chain, plan.trajectory, plan.nodes
    rows = frame_rows(traj.t_s, MAX_FRAMES) if traj.samples else np.zeros(0, dtype=int)
    arms = floating.arms_at(plan, rows, traj.q_rad[rows]) if rows.size else np.zeros((0, 1, 3))
    node_arms = floating.node_arms(plan)
    path_rows = frame_rows(traj.t_s, MAX_PATH_POINTS) if traj.samples else rows
    path, (targets, directions) = floating.tool_path(plan), floating.node_targets(plan)
    box = view_box(chain, [arms, node_arms, targets, path], plan.scene and plan.scene.vertices)
    centre, half = box.centre, box.half
    floats = floating.floats(plan)
    base = floating.base_marks(plan, rows, 0.25 * half) if floats else None
    node_rows = floating.node_rows(plan)
    node_base = floating.base_marks(plan, node_rows, 0.25 * half) if floats and traj.samples else None
    return {
        "name": plan.mission_name,
        "points_per_arm": chain.n_ujoints + 1,
        "radius": plan.number("link_radius_m") or 0.15 * chain.link_length_m,
        "margin": plan.number("clearance_margin_m"),
        "has_environment": plan.scene is not None or bool(np.any(np.isfinite(traj.clearance_m))),
        "centre": _flat(centre),
        "half": float(half),
        "playback_speed": max(1.0, traj.duration_s / PLAYBACK_S),
        "frames": {
            "t": _flat(traj.t_s[rows]),
            "points": [_flat(a) for a in arms],
            "clearance": [_finite_or_none(c) for c in traj.clearance_m[rows]],
            "phase": [traj.phase[r] for r in rows],
            "base": None if base is None else [_flat(b) for b in base],
        },
        "nodes": [
            {
                "label": nodes.label[i],
                "t": float(nodes.t_s[i]),
                "inserted": bool(nodes.inserted[i]),
                "target": _flat(targets[i]),
                "direction": _flat(directions[i]),
                "base": None if node_base is None else _flat(node_base[i]),
                "clearance": _finite_or_none(nodes.clearance_m[i]),
                "points": _flat(node_arms[i]) if nodes.solved[i] else None,
            }
            for i in range(nodes.count)
        ],
        "path": _flat(path[path_rows]),
        "path_colour": [PHASE_COLOURS.get(traj.phase[r]) for r in path_rows],  # null: the mission's grey
        "scene": _scene(plan, centre, half),
    }


def data_json(data: dict) -> str:
    """``data`` as JSON safe inside a ``<script>`` element (every ``<`` escaped)."""
    return json.dumps(data, separators=(",", ":"), allow_nan=False).replace("<", "\\u003c")


def viewer_html(plan: PlanFiles) -> str:
    data = viewer_data(plan)
    scene_toggle = ('<label><input type="checkbox" id="viewer-scene" checked> environment</label>'
                    if data["scene"] is not None else "")
    return f"""<section id="viewer">
<div class="bar"><button type="button" id="viewer-play">Play</button>
<input type="range" id="viewer-time" min="0" max="0" value="0" step="1" aria-label="time">
<span id="viewer-label"></span></div>
<canvas id="viewer-canvas" aria-label="3-D view of the arm, {escape(plan.mission_name)}"></canvas>
<div class="bar"><span>nodes:</span><span id="viewer-nodes"></span>
<button type="button" id="viewer-reset">Reset view</button>{scene_toggle}
<span class="hint">drag: rotate, shift-drag: pan, wheel: zoom, double-click: reset;
* an inserted node</span></div>
<pre id="viewer-errors" hidden></pre>
<script type="application/json" id="viewer-data">{data_json(data)}</script>
<script>
{viewer_script()}
</script>
</section>"""
