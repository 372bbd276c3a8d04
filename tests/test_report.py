import base64
import csv
import json
import re
import shutil
import subprocess

import matplotlib.image
import numpy as np
import pytest
import trimesh

from hyperik.cli.main import main
from hyperik.errors import InvalidInputError
from hyperik.kinematics.chain import Chain, forward_kinematics
from hyperik.report import build_report, read_plan
from hyperik.report.html import format_value
from hyperik.report.plan_files import read_scene
from hyperik.report.plots import NodeMarks, plot_clearance, plot_joints
from hyperik.report.png import encode_png, png_bytes
from hyperik.report.snapshots import NodeViews, node_views, plot_snapshots
from hyperik.report.stage import VIEW_TOP, StageContent, build_stage

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
IMAGES = ("joints.png", "end_effector.png", "clearance.png", "velocity.png", "snapshots.png")
DOF, LINK_M, RADIUS_M, MARGIN_M = 12, 1 / 6, 0.025, 0.01
BOX_CENTRE_M, BOX_SIDE_M = np.array([0.45, -0.35, 0.3]), 0.2

MISSION_YAML = """# synthetic mission <script>alert(1)</script> see https://example.org/x
name: box-test
manipulator:
  dof: 12
  link_length_m: 0.16666666666666666
  joint_limit_deg: 90
"""


def box_clearance_m(points: np.ndarray) -> np.ndarray:
    """(S,) distance from the arm axis vertices (S, P, 3) to the box, less the link radius (a coarse clearance)."""
    d = np.abs(points - BOX_CENTRE_M) - BOX_SIDE_M / 2
    outside = np.linalg.norm(np.maximum(d, 0), axis=-1)
    inside = np.minimum(d.max(axis=-1), 0)
    return (outside + inside).min(axis=-1) - RADIUS_M


def write_csv(path, header, rows):
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        w.writerows(rows)


def make_plan(folder, environment=True, success=True, summary_extra=None):
    """A plan folder of a real 12-DOF arm: three joint vectors joined by cubic blends, sampled at 20 Hz."""
    folder.mkdir(parents=True, exist_ok=True)
    chain = Chain(DOF, LINK_M)
    rng = np.random.default_rng(7)
    q_nodes = np.radians(rng.uniform(-40, 40, (3, DOF)))
    t_nodes = np.array([0.0, 3.0, 6.0])
    t = np.linspace(0, 6, 121)
    seg = np.minimum((t // 3).astype(int), 1)
    tau = (t - t_nodes[seg]) / 3
    blend = 3 * tau**2 - 2 * tau**3
    q = q_nodes[seg] + blend[:, None] * (q_nodes[seg + 1] - q_nodes[seg])
    dq = np.gradient(q, t, axis=0)
    ddq = np.gradient(dq, t, axis=0)
    pose = forward_kinematics(chain, q)
    clearance = box_clearance_m(pose.p_base_points) if environment else np.full(t.size, np.inf)
    n = range(1, DOF + 1)
    write_csv(folder / "trajectory.csv",
              ["t", *[f"q{i}" for i in n], *[f"dq{i}" for i in n], *[f"ddq{i}" for i in n],
               "ee_x", "ee_y", "ee_z", "ee_kx", "ee_ky", "ee_kz", "clearance_m"],
              np.column_stack([t, q, dq, ddq, pose.p_base_tip, pose.k_base_tip, clearance]).tolist())
    # The mission's three nodes and one the planner inserted at t = 1.5 s (row 30).
    rows_at = [0, 30, 60, 120]
    inserted = [False, True, False, False]
    header = ["node", "t", "inserted", "target_x", "target_y", "target_z", "target_kx", "target_ky", "target_kz",
              *[f"q{i}" for i in n], "position_error_m", "direction_error_rad", "clearance_m",
              "default_clearance_m", "psi_1", "psi_2", "psi_3", "rho_1", "rho_2", "rho_3"]
    rows = []
    for k, (r, ins) in enumerate(zip(rows_at, inserted)):
        psi = [f"{0.1 * k:.3f}", f"{-0.2 * k:.3f}", ""]  # the last group's arm angle is not defined
        rho = ["1.7", "1.6", ""]
        rows.append([k, t[r], "true" if ins else "false", *pose.p_base_tip[r], *pose.k_base_tip[r], *q[r],
                     1e-12 * (k + 1), 2e-12 * (k + 1), clearance[r], clearance[r] - 0.004 if environment else "inf",
                     *psi, *rho])
    write_csv(folder / "nodes.csv", header, rows)
    finite = clearance[np.isfinite(clearance)]
    summary = {
        "mission": "box-test", "dof": DOF, "link_length_m": LINK_M, "link_radius_m": RADIUS_M, "nodes": 4,
        "success": success, "reason": None if success else "node 2: no solution within limits <q7>",
        "duration_s": 6.0, "timing_mode": "schedule",
        "min_clearance_m": float(finite.min()) if finite.size else None,
        "min_clearance_default_m": float(finite.min()) - 0.004 if finite.size else None,
        "clearance_margin_m": MARGIN_M if environment else None,
        "max_position_error_m": 4e-12, "max_direction_error_rad": 8e-12,
        "max_velocity_ratio": 0.8125, "max_acceleration_ratio": 0.4375, "max_path_deviation_m": None,
        "seed": 3, "version": "0.1.0",
        "max_joint_velocity_rad_s": float(np.abs(dq).max() / 0.8125),
        "max_joint_acceleration_rad_s2": float(np.abs(ddq).max() / 0.4375),
    }
    summary.update(summary_extra or {})
    (folder / "summary.json").write_text(json.dumps(summary, indent=2))
    (folder / "mission.yaml").write_text(MISSION_YAML)
    if environment:
        box = trimesh.creation.box(extents=[BOX_SIDE_M] * 3)
        box.apply_translation(BOX_CENTRE_M)
        box.export(folder / "scene.stl", file_type="stl")
    return folder


def assert_real_image(path_or_array, min_colours=8):
    img = matplotlib.image.imread(path_or_array) if not isinstance(path_or_array, np.ndarray) else path_or_array
    rgb = img[..., :3].reshape(-1, 3)
    assert rgb.std(axis=0).max() > 0.03, "image is blank"
    code = np.round(rgb * 255).astype(np.int64) @ np.array([65536, 256, 1])
    assert np.unique(code).size >= min_colours, "image is one colour"


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    folder = make_plan(tmp_path_factory.mktemp("plan") / "box")
    paths = build_report(folder)
    return folder, paths, (folder / "report.html").read_text(encoding="utf-8")


def test_every_file_is_written_and_is_a_real_image(built):
    folder, paths, _ = built
    movie = "animation.mp4" if shutil.which("ffmpeg") else "animation.gif"
    assert sorted(p.name for p in paths) == sorted([*IMAGES, movie, "report.html"])
    assert all(p.parent == folder for p in paths)
    for name in IMAGES:
        data = (folder / name).read_bytes()
        assert data.startswith(PNG_MAGIC), name
        assert 5_000 < len(data) < 300_000, (name, len(data))
        assert_real_image(folder / name)
    assert not [p for p in folder.iterdir() if p.name.endswith(".tmp")]


def test_html_is_self_contained_and_embeds_every_image(built):
    folder, _, html = built
    assert not re.search(r"""(?:src|href)\s*=\s*["']?\s*(?:https?:)?//""", html, re.IGNORECASE)
    assert not re.search(r"url\(\s*['\"]?\s*(?:https?:)?//", html, re.IGNORECASE)
    assert not re.search(r"<script[^>]*\ssrc\s*=", html, re.IGNORECASE) and "<link" not in html.lower()
    srcs = re.findall(r'<img[^>]*\ssrc="([^"]+)"', html)
    assert len(srcs) == len(IMAGES) + (0 if shutil.which("ffmpeg") else 1)  # the GIF animation
    for name in IMAGES:
        uri = "data:image/png;base64," + base64.b64encode((folder / name).read_bytes()).decode()
        assert uri in srcs, name


def test_html_has_the_summary_the_nodes_and_the_escaped_mission(built):
    folder, _, html = built
    plan = read_plan(folder)
    assert "Mission: box-test" in html
    assert 'class="banner ok"' in html and "Plan succeeded" in html
    for key in ("duration_s", "max_velocity_ratio", "min_clearance_m", "link_length_m", "seed"):
        assert f"<td>{key}</td>" in html
        assert format_value(key, plan.summary[key]) in html
    assert "6 s" in html and "0.8125" in html and "n/a" in html  # null path deviation
    body = html.split('<table class="nodes">')[1].split("</table>")[0].split("<tbody>")[1]
    rows = re.findall(r"<tr[^>]*>(.*?)</tr>", body, re.DOTALL)
    assert len(rows) == 4
    cells = [re.findall(r"<td>(.*?)</td>", r) for r in rows]
    assert [c[0] for c in cells] == ["0", "1", "2", "3"]
    assert [c[1] for c in cells] == ["0", "1.5", "3", "6"]
    assert [c[2] for c in cells] == ["", "yes", "", ""]
    assert body.count('class="inserted"') == 1
    targets = np.array([[float(x) for x in c[3].split(",")] for c in cells])
    np.testing.assert_allclose(targets, plan.nodes.p_target, atol=1e-4)
    clearance_mm = [float(c[7]) for c in cells]
    np.testing.assert_allclose(clearance_mm, plan.nodes.clearance_m * 1e3, rtol=1e-3)
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in html
    assert "link_length_m: 0.16666666666666666" in html


def _triangles(vertices: np.ndarray, faces: np.ndarray) -> set:
    return {tuple(np.sort(t, axis=0).ravel()) for t in np.asarray(vertices)[np.asarray(faces)]}


@pytest.mark.parametrize("ascii_stl", [False, True])
def test_scene_stl_is_read_as_trimesh_reads_it(tmp_path, ascii_stl):
    mesh = trimesh.creation.icosphere(subdivisions=2, radius=0.3)
    mesh.apply_translation([0.4, -0.1, 0.2])
    path = tmp_path / "scene.stl"
    path.write_bytes(trimesh.exchange.stl.export_stl_ascii(mesh).encode() if ascii_stl else mesh.export(file_type="stl"))
    scene = read_scene(path)
    again = trimesh.load(path, force="mesh")
    assert len(scene.faces) == len(again.faces) == 320 and len(scene.vertices) == len(again.vertices) == 162
    assert _triangles(scene.vertices, scene.faces) == _triangles(again.vertices, again.faces)
    np.testing.assert_allclose(scene.bounds, again.bounds)


def test_plan_files_are_read_back_as_written(built):
    folder, _, _ = built
    plan = read_plan(folder)
    assert plan.chain == Chain(DOF, LINK_M)
    assert plan.trajectory.samples == 121 and plan.nodes.count == 4
    assert plan.nodes.inserted.tolist() == [False, True, False, False]
    assert np.isnan(plan.nodes.psi_rad[:, 2]).all() and np.isfinite(plan.nodes.psi_rad[:, :2]).all()
    assert plan.joint_limit_rad == pytest.approx(np.pi / 2)
    assert plan.scene is not None and len(plan.scene.faces) == 12


def test_failed_plan_without_environment_or_trajectory(tmp_path):
    folder = make_plan(tmp_path / "failed", environment=False, success=False)
    (folder / "trajectory.csv").unlink()  # a failed plan may stop before timing
    build_report(folder)
    html = (folder / "report.html").read_text()
    assert 'class="banner fail"' in html
    assert "node 2: no solution within limits &lt;q7&gt;" in html
    for name in IMAGES:
        assert_real_image(folder / name)
    assert read_plan(folder).scene is None


def test_clearance_without_environment_says_so(tmp_path):
    folder = make_plan(tmp_path / "free", environment=False)
    build_report(folder)
    assert_real_image(folder / "clearance.png")
    plan = read_plan(folder)
    fig = plot_clearance(plan.trajectory.t_s, plan.trajectory.clearance_m, None, None, plan.nodes.clearance_m)
    assert any("No environment" in t.get_text() for t in fig.axes[0].texts)
    assert not fig.axes[0].lines  # nothing plotted
    with_env = make_plan(tmp_path / "env")
    plan = read_plan(with_env)
    fig = plot_clearance(plan.trajectory.t_s, plan.trajectory.clearance_m, MARGIN_M)
    assert not any("No environment" in t.get_text() for t in fig.axes[0].texts)
    margin = [ln for ln in fig.axes[0].lines if ln.get_label().startswith("margin")]
    assert len(margin) == 1 and margin[0].get_ydata()[0] == pytest.approx(MARGIN_M * 1e3)
    curve = fig.axes[0].lines[0]
    np.testing.assert_allclose(curve.get_ydata(), plan.trajectory.clearance_m * 1e3)


@pytest.mark.parametrize("at", [0.1, 0.5, 0.9])
def test_the_least_clearance_note_sits_below_the_curve_and_off_the_node_lines(at):
    from matplotlib.text import Annotation

    t = np.linspace(0.0, 10.0, 201)
    c = 0.03 + 0.02 * ((t - 10 * at) / 10) ** 2  # least at t = 10 at
    marks = NodeMarks(np.array([0.0, 10 * at, 10.0]), ("0", "1", "2"))
    fig = plot_clearance(t, c, MARGIN_M, marks, c[[0, round(200 * at), -1]])
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    (note,) = [a for a in fig.axes[0].texts if isinstance(a, Annotation)]
    box = note.get_window_extent(renderer)
    ax = fig.axes[0]
    least_px = ax.transData.transform((10 * at, 1e3 * c.min()))
    assert box.y1 < least_px[1]  # below the least clearance, so below the whole curve
    for t_node in marks.t_s:
        x_px = ax.transData.transform((t_node, 0.0))[0]
        assert not box.x0 <= x_px <= box.x1, (t_node, box)
    assert ax.get_window_extent(renderer).contains(box.x0, box.y0) and ax.get_window_extent(renderer).contains(
        box.x1, box.y1)  # inside the plot


@pytest.mark.parametrize(
    ("change", "expected"),
    [
        (lambda f: (f / "summary.json").unlink(), r"summary\.json: missing"),
        (lambda f: (f / "nodes.csv").unlink(), r"nodes\.csv: missing"),
        (lambda f: (f / "trajectory.csv").unlink(), r"trajectory\.csv: missing"),
        (lambda f: (f / "mission.yaml").unlink(), r"mission\.yaml: missing"),
        (lambda f: (f / "summary.json").write_text("{not json"), r"summary\.json: not valid JSON"),
        (lambda f: (f / "summary.json").write_text("[1, 2]"), r"summary\.json: expected a JSON object"),
        (lambda f: (f / "summary.json").write_text('{"dof": 13, "link_length_m": 0.1}'), r"summary\.json: dof"),
        (lambda f: (f / "summary.json").write_text('{"dof": 12}'), r"summary\.json: missing key 'link_length_m'"),
        (lambda f: _edit(f / "trajectory.csv", 5, 3, "abc"), r"trajectory\.csv: line 5: q3: not a number"),
        (lambda f: _edit(f / "trajectory.csv", 4, 0, "-1"), r"trajectory\.csv: line 4: time t goes backwards"),
        (lambda f: _edit(f / "nodes.csv", 3, 2, "maybe"), r"nodes\.csv: line 3: inserted"),
        (lambda f: _drop_column(f / "trajectory.csv", "ee_z"), r"trajectory\.csv: missing column 'ee_z'"),
        (lambda f: _drop_column(f / "nodes.csv", "q12"), r"nodes\.csv: expected columns q1\.\.q12"),
        (lambda f: (f / "scene.stl").write_bytes(b"not a mesh"), r"scene\.stl: holds no triangles"),
    ],
)
def test_bad_files_name_the_file_and_the_problem(tmp_path, change, expected):
    folder = make_plan(tmp_path / "bad")
    change(folder)
    with pytest.raises(InvalidInputError, match=expected):
        build_report(folder)
    assert not (folder / "report.html").exists()


def _edit(path, line, col, value):
    rows = list(csv.reader(path.read_text().splitlines()))
    rows[line - 1][col] = value
    write_csv(path, rows[0], rows[1:])


def _drop_column(path, name):
    rows = list(csv.reader(path.read_text().splitlines()))
    j = rows[0].index(name)
    write_csv(path, [c for i, c in enumerate(rows[0]) if i != j], [[c for i, c in enumerate(r) if i != j]
                                                                     for r in rows[1:]])


def test_cli_report_rebuilds_the_files(tmp_path, capsys):
    folder = make_plan(tmp_path / "cli")
    assert main(["report", str(folder)]) == 0
    first = {name: (folder / name).read_bytes() for name in (*IMAGES, "report.html")}
    for name in first:
        (folder / name).unlink()
    assert main(["report", str(folder)]) == 0
    out = capsys.readouterr().out
    for name, data in first.items():
        assert (folder / name).read_bytes().startswith(data[:8])
        assert str(folder / name) in out


def test_cli_report_bad_folder_exits_2(tmp_path, capsys):
    assert main(["report", str(tmp_path / "nowhere")]) == 2
    assert "not a directory" in capsys.readouterr().err
    folder = make_plan(tmp_path / "nosummary")
    (folder / "summary.json").unlink()
    assert main(["report", str(folder)]) == 2
    err = capsys.readouterr().err
    assert "summary.json" in err and "Traceback" not in err


def _png_header(data):
    """(width, height, colour type) from the IHDR chunk: colour type 3 is a palette, 2/6 true colour."""
    return int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big"), data[25]


def test_png_size_guard_uses_a_palette_then_lowers_the_resolution():
    t = np.linspace(0, 1, 250)
    q = np.random.default_rng(0).normal(size=(250, 12))  # noise lines compress badly
    fig = plot_joints(t, q)
    full = png_bytes(fig, max_bytes=10**9)
    width, height, colour = _png_header(full)
    assert colour in (2, 6) and width == 1100  # 10 in at 110 dpi
    palette = png_bytes(fig, max_bytes=len(full) - 1)
    assert len(palette) < len(full) and _png_header(palette) == (width, height, 3)
    tiny = png_bytes(fig, max_bytes=len(palette) // 2)
    assert len(tiny) <= len(palette) // 2
    assert tiny.startswith(PNG_MAGIC) and _png_header(tiny)[0] < width


def test_plot_functions_check_shapes():
    with pytest.raises(InvalidInputError, match="q_rad"):
        plot_joints(np.arange(5.0), np.zeros((4, 12)))
    with pytest.raises(InvalidInputError, match="p_target"):
        NodeViews(np.zeros((2, 7, 3)), np.zeros((2, 3)), np.zeros((3, 3)), np.zeros((2, 3)), ("0", "1"),
                  np.zeros(2), np.zeros(2, bool), np.zeros(2))
    with pytest.raises(InvalidInputError, match="labels"):
        NodeViews(np.zeros((2, 7, 3)), np.zeros((2, 3)), np.zeros((2, 3)), np.zeros((2, 3)), ("0",),
                  np.zeros(2), np.zeros(2, bool), np.zeros(2))
    with pytest.raises(InvalidInputError, match="labels"):
        NodeMarks(np.arange(3.0), ("a", "b"))


def test_snapshots_of_a_large_scene_stay_small(tmp_path):
    chain = Chain(20, 0.15)
    q = np.radians(np.random.default_rng(1).uniform(-30, 30, (14, 20)))
    sphere = trimesh.creation.icosphere(subdivisions=5, radius=0.4)  # 20480 faces
    sphere.apply_translation([1.0, 0.5, 0.0])
    views = views_of(chain, q, 0.0225)
    stage = build_stage(StageContent(chain, views.arms_m, p_target=views.p_target, labels=views.labels,
                                     scene_vertices_m=sphere.vertices, scene_faces=sphere.faces,
                                     link_radius_m=0.0225))
    picture = plot_snapshots(views, stage)
    data = encode_png(picture.rgb)
    assert len(data) < 300_000
    path = tmp_path / "s.png"
    path.write_bytes(data)
    assert_real_image(path)
    assert "12 of 14 nodes" in picture.title


def views_of(chain: Chain, q_rad: np.ndarray, radius_m: float, margin_m: float | None = None) -> NodeViews:
    """The nodes of joint vectors ``q_rad`` (K, n) as the snapshots show them: each targets its own tool pose,
    at t = 0, 1, 2, ... s, with its clearance unknown."""
    pose = forward_kinematics(chain, q_rad)
    k = len(q_rad)
    return NodeViews(pose.p_base_points, np.zeros((k, 3)), pose.p_base_tip, pose.k_base_tip,
                     tuple(str(i) for i in range(k)), np.arange(float(k)), np.zeros(k, bool), np.full(k, np.nan),
                     margin_m)


def _browser():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        if shutil.which(name):
            return shutil.which(name)
    return None


@pytest.mark.skipif(_browser() is None, reason="no chromium, chromium-browser or google-chrome on PATH")
def test_report_renders_in_headless_chromium(built, tmp_path):
    folder, _, _ = built
    shot = tmp_path / "shot.png"
    cmd = [_browser(), "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
           "--disable-background-networking", "--disable-component-update", "--disable-sync",
           f"--user-data-dir={tmp_path / 'profile'}", f"--screenshot={shot}", "--window-size=1200,2000",
           (folder / "report.html").as_uri()]
    proc = subprocess.run(cmd, check=False, capture_output=True, text=True, timeout=120)
    assert shot.exists(), f"no screenshot (exit {proc.returncode}): {proc.stderr[-2000:]}"
    img = matplotlib.image.imread(shot)
    assert img.shape[:2] == (2000, 1200)
    assert_real_image(img, min_colours=50)


def _layout_in_chromium(folder, probe_script: str, tmp_path, width_px: int = 1400) -> dict:
    """The JSON a probe script leaves in the body's data-layout attribute, once report.html of ``folder`` with
    the script added has loaded in headless Chromium in a window ``width_px`` x 1200 px."""
    probe = folder / "probe.html"
    probe.write_text((folder / "report.html").read_text().replace("</body>", probe_script + "</body>"))
    cmd = [_browser(), "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
           "--disable-background-networking", "--disable-component-update", "--disable-sync",
           f"--user-data-dir={tmp_path / 'profile'}", f"--window-size={width_px},1200", "--dump-dom", probe.as_uri()]
    proc = subprocess.run(cmd, check=False, capture_output=True, text=True, timeout=120)
    found = re.search(r'data-layout="([^"]*)"', proc.stdout)
    assert found is not None, proc.stderr[-2000:]
    return json.loads(found.group(1).replace("&quot;", '"').replace("&amp;", "&"))


LAYOUT_PROBE = """<script>
window.addEventListener("load", function () {
  var main = document.querySelector("main").getBoundingClientRect();
  var out = {viewport: window.innerWidth, page: document.documentElement.scrollWidth, mainRight: main.right,
             summaryRight: document.querySelector("table.summary").getBoundingClientRect().right,
             hiddenCells: [], boxes: []};
  document.querySelectorAll("table.summary td").forEach(function (td) {
    if (td.scrollWidth > td.clientWidth + 1) { out.hiddenCells.push(td.textContent.slice(0, 40)); }
  });
  document.querySelectorAll(".scroll").forEach(function (box) {
    var table = box.querySelector("table"), wide = box.scrollWidth > box.clientWidth;
    box.scrollLeft = box.scrollWidth;
    var cell = box.querySelector("tbody tr td"), b = box.getBoundingClientRect();
    out.boxes.push({cls: table.className, right: b.right, wide: wide, scrolled: box.scrollLeft,
                    firstLeft: cell.getBoundingClientRect().left - b.left});
  });
  document.body.setAttribute("data-layout", JSON.stringify(out));
});
</script>"""


@pytest.mark.skipif(_browser() is None, reason="no chromium, chromium-browser or google-chrome on PATH")
def test_report_fits_a_1400_px_window_and_wide_tables_keep_their_first_column(tmp_path):
    from test_animation import truss_plan

    folder = truss_plan(tmp_path / "truss")
    summary = json.loads((folder / "summary.json").read_text())
    summary["worst_clearance"] = "t = 5.767 s: link 10 against truss strut 25: clearance 28.74 mm; " * 4
    summary["optimizer_seeds_tried"] = list(range(60))
    (folder / "summary.json").write_text(json.dumps(summary))
    rows = list(csv.reader((folder / "nodes.csv").read_text().splitlines()))
    rows[0].append("reason")
    for row in rows[1:]:
        row.append("")
    rows[2][-1] = ("rho: no rho adjustment brings rho_1 into [sqrt 2, 2] L (nearest: 3.2206 L); try: move the "
                   "target nearer the base or turn its direction, or give another rho target")
    write_csv(folder / "nodes.csv", rows[0], rows[1:])
    build_report(folder, animation=False)
    layout = _layout_in_chromium(folder, LAYOUT_PROBE, tmp_path)
    assert layout["viewport"] == 1400
    assert layout["page"] <= layout["viewport"], layout  # no sideways scroll of the page
    assert layout["summaryRight"] <= layout["mainRight"] + 0.5, layout  # the summary fits the page ...
    assert layout["hiddenCells"] == [], layout  # ... and wraps its long values rather than hiding them
    boxes = {b["cls"]: b for b in layout["boxes"]}
    assert boxes["nodes"]["wide"] and boxes["nodes"]["scrolled"] > 0, layout  # the node table scrolls in its box
    for box in boxes.values():
        assert box["right"] <= layout["mainRight"] + 0.5, box
        assert abs(box["firstLeft"]) <= 1.0, box  # scrolled to its end, a table keeps its first column in view


def test_joint_lines_can_be_told_apart():
    from matplotlib.colors import to_rgb

    t = np.linspace(0, 1, 50)
    q = np.random.default_rng(2).uniform(-1, 1, (50, 20))
    fig = plot_joints(t, q, joint_limit_rad=np.pi / 2)
    lines = [ln for ln in fig.axes[0].lines if ln.get_label().startswith("q")]
    assert [ln.get_label() for ln in lines] == [f"q{j}" for j in range(1, 21)]
    colours = [to_rgb(ln.get_color()) for ln in lines]
    styles = [ln.get_linestyle() for ln in lines]
    # the two joints of a U-joint share its colour and differ by the line; the ten U-joints' colours differ
    assert all(colours[2 * u] == colours[2 * u + 1] for u in range(10))
    assert styles[0::2] == ["-"] * 10 and styles[1::2] == ["--"] * 10
    own = np.array(colours[0::2])
    gaps = np.linalg.norm(own[:, None] - own[None], axis=2)[np.triu_indices(10, 1)]
    assert gaps.min() > 0.15, gaps.min()
    # the key beside the plot names every joint
    assert {f"q{j}" for j in range(1, 21)} <= {text.get_text() for text in fig.texts}
    # forty joints: two panels of ten U-joints each
    fig = plot_joints(t, np.random.default_rng(2).uniform(-1, 1, (50, 40)))
    assert [len([ln for ln in ax.lines if ln.get_label().startswith("q")]) for ax in fig.axes] == [20, 20]


def test_many_joints_get_a_colour_bar_of_whole_joint_numbers():
    t = np.linspace(0, 1, 20)
    fig = plot_joints(t, np.zeros((20, 120)))
    bar = fig.axes[-1]
    fig.canvas.draw()
    ticks = [tick for tick in bar.get_yticks() if 1 <= tick <= 120]
    assert len(ticks) >= 3 and all(float(tick).is_integer() for tick in ticks), ticks
    assert all(label.get_text().lstrip("−-").isdigit() for label in bar.get_yticklabels() if label.get_text())


def test_snapshots_are_large_and_show_the_truss_and_every_axis_label(tmp_path):
    from test_animation import truss_plan

    from hyperik.report.stage import plan_stage

    plan = read_plan(truss_plan(tmp_path / "truss"))
    stage = plan_stage(plan, np.arange(plan.trajectory.samples)[::40])
    picture = plot_snapshots(node_views(plan), stage)
    height, width, _ = picture.rgb.shape
    assert width >= 1200 and height >= 800  # four panels 640 px wide (their empty rows cut) and the heading
    # the truss is drawn opaque enough to see: many pixels of its steel grey, darker than the axes' panes
    rgb = picture.rgb.reshape(-1, 3).astype(float) / 255
    grey = (np.ptp(rgb, axis=1) < 0.2) & (rgb.mean(axis=1) < 0.75) & (rgb[:, 2] > rgb[:, 0])
    assert grey.mean() > 0.01, grey.mean()
    # every tick label and axis label of the 3-D view lies inside its panel, below the panel's heading
    renderer = stage.fig.canvas.get_renderer()
    view = stage.fig.bbox.width, stage.fig.bbox.height * VIEW_TOP
    axes = (stage.ax.xaxis, stage.ax.yaxis, stage.ax.zaxis)
    drawn = [axis._update_ticks() for axis in axes]  # the ticks each axis draws (those within its limits) ...
    stage.fig.canvas.draw()  # ... where its draw puts them
    for axis, ticks in zip(axes, drawn, strict=True):
        texts = [axis.label] + [tick.label1 for tick in ticks if tick.label1.get_text()]
        assert len(texts) >= 3
        boxes = [text.get_window_extent(renderer) for text in texts]
        for text, box in zip(texts, boxes, strict=True):
            assert 0 <= box.x0 and box.x1 <= view[0] and 0 <= box.y0 and box.y1 <= view[1], (text, box)
        assert not any(boxes[0].overlaps(box) for box in boxes[1:]), (axis.label, boxes)  # off its ticks


TRANSFERS = {
    "phases": [{"phase": "approach", "first_row": 0, "last_row": 336, "start_s": 0.0, "end_s": 14.35},
               {"phase": "mission", "first_row": 337, "last_row": 455, "start_s": 14.3676, "end_s": 20.135},
               {"phase": "retreat", "first_row": 456, "last_row": 840, "start_s": 20.185, "end_s": 36.5015}],
    "approach": {"found": True, "planner": "guided", "seed": 0, "duration_s": 14.3676, "path_length_rad": 4.5592,
                 "raw_path_length_rad": 7.0493, "waypoints": 8, "reason": None},
    "retreat": {"found": False, "planner": "rrtconnect", "seed": 0, "duration_s": None, "path_length_rad": None,
                "raw_path_length_rad": None, "waypoints": 0, "reason": "no clear path within 10 s",
                "blocked_joints_deg": [1.5, -2.0]},
}


def _phase_rows(html: str) -> tuple[list[str], list[list[str]]]:
    table = html.split('<table class="phases">')[1].split("</table>")[0]
    head = re.findall(r"<th[^>]*>(.*?)</th>", table)
    rows = [re.findall(r"<td[^>]*>(.*?)</td>", row) for row in re.findall(r"<tr[^>]*>(.*?)</tr>",
                                                                           table.split("<tbody>")[1])]
    return head, rows


def test_the_summary_shows_the_phases_as_a_table_a_row_each(tmp_path):
    from dataclasses import replace

    from hyperik.report.html import render_report

    plan = read_plan(make_plan(tmp_path / "box"))
    html = render_report(replace(plan, summary={**plan.summary, **TRANSFERS}), {})
    head, rows = _phase_rows(html)
    assert [row[0] for row in rows] == ["approach", "mission", "retreat"]
    assert all(len(row) == len(head) for row in rows)
    column = {name: [row[i] for row in rows] for i, name in enumerate(head)}
    assert column["rows"] == ["0–336", "337–455", "456–840"]
    assert column["t of the rows (s)"] == ["0.000–14.350", "14.368–20.135", "20.185–36.502"]
    assert column["duration (s)"] == ["14.368", "5.767", "–"]  # the transfer's own; the mission's from its rows
    assert column["planner"] == ["guided", "–", "rrtconnect"] and column["waypoints"] == ["8", "–", "0"]
    assert column["path length (rad)"][0] == "4.559"
    assert column["note"][0] == "" and column["note"][2].startswith("not found; no clear path within 10 s")
    assert "blocked_joints_deg" in column["note"][2]
    assert html.count('<tr class="bad"><td class="l">retreat') == 1
    # the phases and the transfers are not shown again as flattened dicts
    summary = html.split('<table class="summary">')[1].split('<table class="phases">')[0]
    assert "<td>approach</td>" not in html and "<td>retreat</td>" not in html
    assert "{" not in summary and "phase: approach" not in html and "first_row" not in html
    # a plan with no phases and no transfers has no such table
    assert '<table class="phases">' not in render_report(plan, {})


@pytest.mark.skipif(_browser() is None, reason="no chromium, chromium-browser or google-chrome on PATH")
@pytest.mark.parametrize("width_px", [1400, 1100])
def test_the_phases_table_reads_as_a_table_in_chromium(tmp_path, width_px):
    folder = make_plan(tmp_path / "box", summary_extra=TRANSFERS)
    build_report(folder, animation=False)
    script = """<script>
window.addEventListener("load", function () {
  var table = document.querySelector("table.summary table.phases"), main = document.querySelector("main");
  var box = table.parentElement;
  function split(cell) {  // the words of a cell broken over two lines (such a word has two boxes)
    var text = cell.firstChild, out = [], at = 0;
    if (!text) { return out; }
    cell.textContent.split(" ").forEach(function (word) {
      var range = document.createRange();
      range.setStart(text, at); range.setEnd(text, at + word.length); at += word.length + 1;
      if (range.getClientRects().length > 1) { out.push(word); }
    });
    return out;
  }
  var rows = Array.prototype.map.call(table.querySelectorAll(":scope > tbody > tr"), function (tr) {
    return Array.prototype.map.call(tr.children, function (td) {
      var r = td.getBoundingClientRect();
      return {text: td.textContent, top: r.top, left: r.left, hidden: td.scrollWidth > td.clientWidth + 1,
              split: split(td)};
    });
  });
  var heads = Array.prototype.map.call(table.querySelectorAll(":scope > thead th"), function (th) {
    return {left: th.getBoundingClientRect().left, split: split(th)}; });
  document.body.setAttribute("data-layout", JSON.stringify({rows: rows, heads: heads,
    right: box.getBoundingClientRect().right, mainRight: main.getBoundingClientRect().right,
    scrolls: box.scrollWidth > box.clientWidth, page: document.documentElement.scrollWidth,
    viewport: window.innerWidth}));
});
</script>"""
    layout = _layout_in_chromium(folder, script, tmp_path, width_px)
    rows = layout["rows"]
    assert [row[0]["text"] for row in rows] == ["approach", "mission", "retreat"]
    tops = [row[0]["top"] for row in rows]
    assert tops == sorted(tops) and len(set(tops)) == 3  # one below the other: rows, not one line
    for row in rows:
        assert [round(cell["left"]) for cell in row] == [round(h["left"]) for h in layout["heads"]]  # in columns
        assert not any(cell["hidden"] for cell in row), row
        assert not [cell["split"] for cell in row if cell["split"]], row  # no cell breaks a word
    assert layout["right"] <= layout["mainRight"] + 0.5, layout  # the table's box fits the page ...
    assert layout["page"] <= layout["viewport"], layout  # ... which does not scroll sideways
    if width_px >= 1400:
        assert not layout["scrolls"], layout  # whole in a window of 1400 px; narrower, it scrolls in its box
    assert not [h["split"] for h in layout["heads"] if h["split"]], layout["heads"]  # no heading breaks a word


def test_the_report_tables_and_marks_refuse_arrays_of_the_wrong_shape():
    """The report's frozen tables check their shapes where they are made, naming the field."""
    from hyperik.errors import InvalidInputError
    from hyperik.report.plan_files import TrajectoryTable
    from hyperik.report.plots import NodeMarks
    from hyperik.report.view3d import ViewBox

    s, n = 4, 6
    good = {"t_s": np.arange(s, dtype=float), "q_rad": np.zeros((s, n)), "dq_rad_s": np.zeros((s, n)),
            "ddq_rad_s2": np.zeros((s, n)), "p_base_tip": np.zeros((s, 3)), "k_base_tip": np.zeros((s, 3)),
            "clearance_m": np.zeros(s)}
    assert TrajectoryTable(**good).phase == ("mission",) * s
    with pytest.raises(InvalidInputError, match="dq_rad_s"):
        TrajectoryTable(**(good | {"dq_rad_s": np.zeros((s, n - 1))}))
    with pytest.raises(InvalidInputError, match="phase"):
        TrajectoryTable(**good, phase=("mission",) * (s - 1))
    with pytest.raises(InvalidInputError, match="finite"):
        NodeMarks(np.array([0.0, np.nan]))
    with pytest.raises(InvalidInputError, match="inserted"):
        NodeMarks(np.array([0.0, 1.0]), inserted=np.array([True]))
    with pytest.raises(InvalidInputError, match="half_m"):
        ViewBox(np.zeros(3), np.array([1.0, 0.0, 1.0]))


def test_the_node_table_scene_mesh_and_stage_content_refuse_arrays_of_the_wrong_shape():
    """NodeTable, SceneMesh and StageContent check their shapes where they are made, naming the field."""
    from hyperik.errors import InvalidInputError
    from hyperik.kinematics.chain import Chain
    from hyperik.report.plan_files import NodeTable, SceneMesh
    from hyperik.report.stage import StageContent

    k, n, g = 3, 4, 2
    good = {"label": ("n0", "n1", "n2"), "p_target": np.zeros((k, 3)), "k_target": np.zeros((k, 3)),
            "q_rad": np.zeros((k, n)), "psi_rad": np.zeros((k, g)), "rho": np.zeros((k, g)),
            "inserted": np.zeros(k, bool), "reason": ("",) * k, "note": ("",) * k, "p_inertial_target": None,
            "k_inertial_target": None}
    good |= {name: np.zeros(k) for name in ("t_s", "position_error_m", "direction_error_rad", "clearance_m",
                                             "default_clearance_m")}
    assert NodeTable(**good).count == k
    for name, bad in (("k_target", np.zeros((k, 2))), ("clearance_m", np.zeros(k + 1)), ("note", ("",)),
                      ("rho", np.zeros((k - 1, g))), ("p_inertial_target", np.zeros((k, 4)))):
        with pytest.raises(InvalidInputError, match=name):
            NodeTable(**(good | {name: bad}))
    SceneMesh(np.zeros((4, 3)), np.zeros((2, 3), int))
    with pytest.raises(InvalidInputError, match="faces"):
        SceneMesh(np.zeros((4, 3)), np.zeros((2, 4), int))
    chain = Chain(8, 0.1)
    arms = np.zeros((2, 5, 3))
    assert StageContent(chain, arms, p_target=np.zeros((k, 3))).inserted.shape == (k,)
    with pytest.raises(InvalidInputError, match="inserted"):
        StageContent(chain, arms, p_target=np.zeros((k, 3)), inserted=np.zeros(k - 1, bool))
    with pytest.raises(InvalidInputError, match="path_phase"):
        StageContent(chain, arms, p_path=np.zeros((5, 3)), path_phase=np.zeros(4, int))
    with pytest.raises(InvalidInputError, match="arms_m"):
        StageContent(chain, np.zeros((5, 3)))
