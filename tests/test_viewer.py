import html as html_lib
import json
import re
import shutil
import subprocess

import matplotlib.image
import numpy as np
import pytest
from test_animation import box_plan, truss_plan

from hyperik.kinematics.chain import forward_kinematics
from hyperik.report import build_report, read_plan
from hyperik.report.viewer import MAX_FRAMES, MAX_SCENE_FACES, data_json, viewer_data, viewer_html


def _browser():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        if shutil.which(name):
            return shutil.which(name)
    return None


def page_data(page: str) -> dict:
    block = re.search(r'<script type="application/json" id="viewer-data">(.*?)</script>', page, re.DOTALL)
    assert block is not None
    return json.loads(block.group(1))


@pytest.fixture(scope="module")
def truss_report(tmp_path_factory):
    """The synthetic truss plan (20 DOF, 1601 samples, 7680 scene faces) with its report, without animation."""
    folder = truss_plan(tmp_path_factory.mktemp("viewer") / "truss")
    build_report(folder, animation=False)
    return folder, (folder / "report.html").read_text(encoding="utf-8")


def test_viewer_data_is_forward_kinematics_of_the_plan(truss_report):
    folder, page = truss_report
    plan = read_plan(folder)
    data = page_data(page)
    assert data == json.loads(data_json(viewer_data(plan)))
    frames = data["frames"]
    assert len(frames["t"]) == MAX_FRAMES == len(frames["points"]) == len(frames["clearance"])
    rows = np.searchsorted(plan.trajectory.t_s, np.array(frames["t"]) - 1e-6)
    np.testing.assert_allclose(plan.trajectory.t_s[rows], frames["t"], atol=1e-5)
    arms = forward_kinematics(plan.chain, plan.trajectory.q_rad[rows]).p_base_points
    np.testing.assert_allclose(np.array(frames["points"]).reshape(arms.shape), arms, atol=6e-6)
    np.testing.assert_allclose(frames["clearance"], plan.trajectory.clearance_m[rows], atol=1e-6)
    assert [n["label"] for n in data["nodes"]] == list(plan.nodes.label)
    node_arms = forward_kinematics(plan.chain, plan.nodes.q_rad).p_base_points
    np.testing.assert_allclose(np.array([n["points"] for n in data["nodes"]]).reshape(node_arms.shape), node_arms,
                               atol=6e-6)
    scene = data["scene"]
    faces = np.array(scene["faces"]).reshape(-1, 3)
    vertices = np.array(scene["vertices"]).reshape(-1, 3)
    assert 1000 < len(faces) <= MAX_SCENE_FACES and faces.max() == len(vertices) - 1
    # every triangle shown is a triangle of scene.stl
    stl = {tuple(np.round(np.sort(t, axis=0).ravel(), 4)) for t in plan.scene.vertices[plan.scene.faces]}
    shown = [tuple(np.round(np.sort(t, axis=0).ravel(), 4)) for t in vertices[faces[:50]]]
    assert all(t in stl for t in shown)


def test_viewer_is_inline_and_offline(truss_report):
    _, page = truss_report
    assert "<canvas" in page and 'id="viewer-canvas"' in page
    assert not re.search(r"<script[^>]*\ssrc\s*=", page, re.IGNORECASE)
    assert not re.search(r"""(?:src|href)\s*=\s*["']?\s*(?:https?:)?//""", page, re.IGNORECASE)
    assert not re.search(r"\b(?:fetch|XMLHttpRequest|import\s*\()", page)
    scripts = re.findall(r"<script[^>]*>(.*?)</script>", page, re.DOTALL)
    assert len(scripts) == 2 and "</" not in scripts[0]


def test_data_json_escapes_markup(tmp_path):
    folder = box_plan(tmp_path / "box")
    nodes = (folder / "nodes.csv").read_text().splitlines()
    nodes[1] = "</script><b>x" + nodes[1][1:]
    (folder / "nodes.csv").write_text("\n".join(nodes) + "\n")
    section = viewer_html(read_plan(folder))
    block = section.split('id="viewer-data">')[1].split("</script>")[0]
    assert "<" not in block
    assert json.loads(block)["nodes"][0]["label"] == "</script><b>x"


def chromium(page_uri: str, tmp_path, *args: str) -> subprocess.CompletedProcess:
    cmd = [_browser(), "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
           "--disable-background-networking", "--disable-component-update", "--disable-sync",
           f"--user-data-dir={tmp_path / 'profile'}", "--enable-logging=stderr", "--v=0",
           "--window-size=1200,2400", *args, page_uri]
    return subprocess.run(cmd, check=False, capture_output=True, text=True, timeout=60)


def canvas_attributes(dom: str) -> dict:
    tag = re.search(r"<canvas[^>]*id=\"viewer-canvas\"[^>]*>", dom)
    assert tag is not None, "no canvas in the DOM"
    return {k: html_lib.unescape(v) for k, v in re.findall(r'data-([a-z]+)="([^"]*)"', tag.group(0))}


def console_errors(stderr: str) -> list[str]:
    return [line for line in stderr.splitlines()
            if "Uncaught" in line or ("CONSOLE" in line and ("error" in line.lower()))]


@pytest.mark.skipif(_browser() is None, reason="no chromium, chromium-browser or google-chrome on PATH")
def test_viewer_draws_in_headless_chromium_without_errors(truss_report, tmp_path):
    folder, _ = truss_report
    uri = (folder / "report.html").as_uri()
    proc = chromium(uri, tmp_path, "--dump-dom")
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert not console_errors(proc.stderr), console_errors(proc.stderr)
    errors = re.search(r'<pre id="viewer-errors"([^>]*)>(.*?)</pre>', proc.stdout, re.DOTALL)
    assert errors is not None and errors.group(2).strip() == "", errors.group(2)
    attrs = canvas_attributes(proc.stdout)
    assert int(attrs["drawn"]) > 1000  # triangles, path segments, links, joints, targets
    assert float(attrs["ink"]) > 0.02
    assert attrs["state"] == "frame 0"
    left, top, width, height = (int(v) for v in attrs["rect"].split(","))
    assert width > 600 and height > 400
    # the four node labels are drawn, none covering another, all on the canvas
    boxes = [tuple(int(v) for v in box.split(",")) for box in attrs["labels"].split(";")]
    assert len(boxes) == 4
    for i, a in enumerate(boxes):
        assert 0 <= a[0] and a[2] <= width and 0 <= a[1] and a[3] <= height, a
        for b in boxes[i + 1:]:
            assert min(a[2], b[2]) <= max(a[0], b[0]) or min(a[3], b[3]) <= max(a[1], b[1]), (a, b)

    shots = {}
    for name, address in (("start", uri), ("node3", uri + "#node=3")):
        shot = tmp_path / f"{name}.png"
        proc = chromium(address, tmp_path, f"--screenshot={shot}")
        assert shot.exists(), proc.stderr[-2000:]
        assert not console_errors(proc.stderr), console_errors(proc.stderr)
        img = matplotlib.image.imread(shot)[..., :3]
        assert img.shape[:2] == (2400, 1200)
        shots[name] = img[top + 2: top + height - 2, left + 2: left + width - 2]
    region = shots["start"]
    assert region.reshape(-1, 3).std(axis=0).max() > 0.05, "the 3-D view is blank"
    blue = np.abs(region - np.array([0x2B, 0x6C, 0xB0]) / 255).sum(axis=2) < 0.1
    assert np.count_nonzero(blue) > 500, "no arm (its blue) in the 3-D view"
    changed = np.any(np.abs(shots["start"] - shots["node3"]) > 0.1, axis=2)
    assert np.count_nonzero(changed) > 500, "the view does not follow the chosen node"

    dom = chromium(uri + "#node=3", tmp_path, "--dump-dom").stdout
    assert canvas_attributes(dom)["state"] == "node 3"
