"""The interactive 3-D view of report.html: the plan folder's data as JSON, drawn by a script in the page.

:func:`viewer_data` gathers what the view shows: the arm's axis points U1..UM, T at up to ``MAX_FRAMES``
trajectory samples and at every node (forward kinematics of trajectory.csv and nodes.csv), the tool path, the
node targets and directions, and the scene's triangles (subsampled to ``MAX_SCENE_FACES``).
:func:`viewer_html` is the page's section: a canvas, its controls, the data and the renderer
``assets/viewer.js`` (canvas 2-D, no library, no network), all inline.
"""

from __future__ import annotations

import json
import math
from functools import cache
from html import escape
from importlib import resources

import numpy as np

from hyperik.kinematics.chain import forward_kinematics
from hyperik.report import floating
from hyperik.report.animation import frame_rows
from hyperik.report.plan_files import PlanFiles
from hyperik.report.plots import PHASE_COLOURS
from hyperik.report.view3d import view_cube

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
    """The renderer, ``hyperik/report/assets/viewer.js``."""
    return resources.files("hyperik.report").joinpath("assets/viewer.js").read_text(encoding="utf-8")


def _flat(values: np.ndarray) -> list:
    """A float array as a flat list rounded to ``DECIMALS`` (JSON has no NaN: it must be finite)."""
    return np.round(np.asarray(values, dtype=float).reshape(-1), DECIMALS).tolist()


def _finite_or_none(x: float) -> float | None:
    return round(float(x), 7) if math.isfinite(x) else None


def _scene(plan: PlanFiles, centre: np.ndarray, half: float) -> dict | None:
    """The scene's triangles near the view (those with a corner inside 1.5 view cubes), evenly subsampled, as
    ``vertices`` (flat, m) and ``faces`` (flat vertex indices)."""
    if plan.scene is None:
        return None
    vertices = np.asarray(plan.scene.vertices, dtype=float)
    faces = np.asarray(plan.scene.faces, dtype=int)
    near = np.any(np.all(np.abs(vertices[faces] - centre) <= 1.5 * half, axis=2), axis=1)
    faces = faces[near]
    if len(faces) > MAX_SCENE_FACES:
        faces = faces[np.linspace(0, len(faces) - 1, MAX_SCENE_FACES).astype(int)]
    used, index = np.unique(faces, return_inverse=True)
    return {"vertices": _flat(vertices[used]), "faces": index.reshape(-1).astype(int).tolist()}


def viewer_data(plan: PlanFiles) -> dict:
    """What the 3-D view draws, as a JSON-ready dict (metres, seconds, the base frame, or the inertial frame
    where the base floats).

    ``frames``: ``t`` (F,), ``points`` (F lists of 3(M+1) coordinates, U1..UM then T) and ``clearance``
    (F,; None where infinite or unknown) at up to ``MAX_FRAMES`` trajectory samples, and where the base floats
    ``base`` (F lists of 12 coordinates: its origin and the tips of its x, y, z axes; else None); ``nodes``: per
    node its ``label``, ``t``, ``inserted``, ``target``, ``direction``, ``clearance``, ``points`` (None without a
    solution) and ``base``; ``path``: the tool path (flat); ``scene``: see :func:`_scene`; ``centre`` and ``half``: the
    view cube; ``radius`` and ``margin``: link radius and clearance margin (m); ``playback_speed``: simulated
    seconds per second of play.
    """
    chain, traj, nodes = plan.chain, plan.trajectory, plan.nodes
    points_per_arm = chain.n_ujoints + 1
    rows = frame_rows(traj.t_s, MAX_FRAMES) if traj.samples else np.zeros(0, dtype=int)
    arms = forward_kinematics(chain, traj.q_rad[rows]).p_base_points if rows.size else np.zeros((0, 1, 3))
    arms = floating.arms_in_view(plan, rows, arms)  # the inertial frame where the base floats
    solved = np.all(np.isfinite(nodes.q_rad), axis=1)
    node_arms = np.full((nodes.count, points_per_arm, 3), np.nan)
    if np.any(solved):
        node_arms[solved] = floating.arms_in_view(plan, floating.node_rows(plan)[solved],
                                                  forward_kinematics(chain, nodes.q_rad[solved]).p_base_points)
    path_rows = frame_rows(traj.t_s, MAX_PATH_POINTS) if traj.samples else rows
    path, (targets, directions) = floating.tool_path(plan), floating.node_targets(plan)
    centre, half = view_cube(chain, [arms, node_arms, targets, path],
                              None if plan.scene is None else np.asarray(plan.scene.vertices))
    base = floating.base_axes(plan, rows, 0.25 * half)
    node_base = floating.base_axes(plan, floating.node_rows(plan), 0.25 * half) if traj.samples else None
    duration = float(traj.t_s[-1] - traj.t_s[0]) if traj.samples else 0.0
    return {
        "name": plan.mission_name,
        "points_per_arm": points_per_arm,
        "radius": plan.number("link_radius_m") or 0.15 * chain.link_length_m,
        "margin": plan.number("clearance_margin_m"),
        "has_environment": plan.scene is not None or bool(np.any(np.isfinite(traj.clearance_m))),
        "centre": _flat(centre),
        "half": float(half),
        "playback_speed": max(1.0, duration / PLAYBACK_S),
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
                "points": _flat(node_arms[i]) if solved[i] else None,
            }
            for i in range(nodes.count)
        ],
        "path": _flat(path[path_rows]),
        "path_colour": [PHASE_COLOURS.get(traj.phase[r]) for r in path_rows],  # null: the mission's grey
        "scene": _scene(plan, centre, half),
    }


def data_json(data: dict) -> str:
    """``data`` as JSON that is safe inside a ``<script>`` element: every ``<`` is escaped."""
    return json.dumps(data, separators=(",", ":"), allow_nan=False).replace("<", "\\u003c")


def viewer_html(plan: PlanFiles) -> str:
    """The section of report.html with the interactive 3-D view of ``plan``, script and data inline."""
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
