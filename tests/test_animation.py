import base64
import csv
import io
import itertools
import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import trimesh
from PIL import Image, ImageSequence
from scipy.spatial import cKDTree

from hyperik.cli.main import main
from hyperik.errors import InvalidInputError
from hyperik.kinematics.chain import Chain, forward_kinematics
from hyperik.report import build_report, read_plan
from hyperik.report.animation import (
    ANIMATION_GIF,
    ARM_COLOUR,
    CLASH_COLOUR,
    MAX_FRAMES,
    NEAR_COLOUR,
    clearance_colour,
    frame_duration_s,
    frame_rows,
    write_animation,
)

MISSIONS = Path(__file__).resolve().parents[1] / "missions"
GIF_MAGIC = b"GIF89a"


def write_plan_folder(folder: Path, chain: Chain, q_nodes, t_nodes, radius_m: float, scene=None,
                      margin_m: float | None = None, sample_hz: float = 50.0, name: str = "synthetic") -> Path:
    """A plan folder of a real arm: the node joint vectors joined by cubic blends, sampled at ``sample_hz``; the
    clearance is the distance from the arm's axis vertices to the scene's vertices less the radius (coarse, but
    it moves with the arm)."""
    folder.mkdir(parents=True, exist_ok=True)
    q_nodes, t_nodes = np.asarray(q_nodes, dtype=float), np.asarray(t_nodes, dtype=float)
    t = np.union1d(np.arange(0.0, t_nodes[-1], 1 / sample_hz), t_nodes)
    seg = np.clip(np.searchsorted(t_nodes, t, side="right") - 1, 0, len(t_nodes) - 2)
    tau = (t - t_nodes[seg]) / (t_nodes[seg + 1] - t_nodes[seg])
    blend = 3 * tau**2 - 2 * tau**3
    q = q_nodes[seg] + blend[:, None] * (q_nodes[seg + 1] - q_nodes[seg])
    dq = np.gradient(q, t, axis=0)
    ddq = np.gradient(dq, t, axis=0)
    pose = forward_kinematics(chain, q)
    if scene is not None:
        pts = pose.p_base_points
        dist = cKDTree(scene.vertices).query(pts.reshape(-1, 3))[0].reshape(pts.shape[:2])
        clearance = dist.min(axis=1) - radius_m
    else:
        clearance = np.full(t.size, np.inf)
    n = range(1, chain.dof + 1)
    with open(folder / "trajectory.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["t", *[f"q{i}" for i in n], *[f"dq{i}" for i in n], *[f"ddq{i}" for i in n],
                    "ee_x", "ee_y", "ee_z", "ee_kx", "ee_ky", "ee_kz", "clearance_m"])
        w.writerows(np.column_stack([t, q, dq, ddq, pose.p_base_tip, pose.k_base_tip, clearance]).tolist())
    rows = np.searchsorted(t, t_nodes)
    with open(folder / "nodes.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["node", "t", "inserted", "target_x", "target_y", "target_z", "target_kx", "target_ky",
                    "target_kz", *[f"q{i}" for i in n], "position_error_m", "direction_error_rad", "clearance_m",
                    "default_clearance_m"])
        for k, r in enumerate(rows):
            w.writerow([k, t[r], "false", *pose.p_base_tip[r], *pose.k_base_tip[r], *q[r], 0.0, 0.0,
                        clearance[r], clearance[r]])
    summary = {"mission": name, "dof": chain.dof, "link_length_m": chain.link_length_m, "link_radius_m": radius_m,
               "success": True, "clearance_margin_m": margin_m, "duration_s": float(t[-1]),
               "max_joint_velocity_rad_s": float(np.abs(dq).max()) * 1.25,
               "max_joint_acceleration_rad_s2": float(np.abs(ddq).max()) * 1.25}
    (folder / "summary.json").write_text(json.dumps(summary))
    (folder / "mission.yaml").write_text(f"name: {name}\nmanipulator:\n  dof: {chain.dof}\n")
    if scene is not None:
        scene.export(folder / "scene.stl", file_type="stl")
    return folder


def box_plan(folder: Path, seconds: float = 6.0) -> Path:
    """12 DOF, three random nodes, a box that the arm's fourth vertex passes through a quarter of the way."""
    chain = Chain(12, 1 / 6)
    q_nodes = np.radians(np.random.default_rng(3).uniform(-40, 40, (3, 12)))
    t_nodes = np.array([0.0, 0.5, 1.0]) * seconds
    quarter = forward_kinematics(chain, q_nodes[0] + 0.5 * (q_nodes[1] - q_nodes[0])).p_base_points[3]
    box = trimesh.creation.box(extents=[0.06] * 3)
    box.apply_translation(quarter)
    return write_plan_folder(folder, chain, q_nodes, t_nodes, 0.025, box, 0.01, name="box")


def truss_plan(folder: Path) -> Path:
    """The truss mission's arm and truss, its four nodes solved with the default arm shape, 32 s at 50 Hz."""
    from hyperik.clearance.scene import scene_mesh
    from hyperik.kinematics.solver import solve
    from hyperik.mission import load_mission

    mission = load_mission(MISSIONS / "truss_20dof.yaml")
    mesh = scene_mesh(mission.environment, mission.source_path.parent)
    q_nodes = [solve(mission.chain, node.target).q_rad for node in mission.nodes]
    return write_plan_folder(folder, mission.chain, q_nodes, [0.0, 8.0, 16.0, 32.0], mission.link_radius_m, mesh,
                             mission.environment.clearance_margin_m, name=mission.name)


def gif_frames(path: Path) -> list[np.ndarray]:
    with Image.open(path) as img:
        return [np.asarray(f.convert("RGB"), dtype=np.int16) for f in ImageSequence.Iterator(img)]


def test_frame_rows_are_even_in_time_and_bounded():
    t = np.linspace(0.0, 20.0, 1001) ** 1.5 / 20.0**0.5  # uneven samples
    rows = frame_rows(t)
    assert rows.size <= MAX_FRAMES and rows.size > MAX_FRAMES - 5
    assert rows[0] == 0 and rows[-1] == t.size - 1 and np.all(np.diff(rows) > 0)
    gaps = np.diff(t[rows])
    assert gaps.max() < 1.6 * gaps.mean()
    np.testing.assert_array_equal(frame_rows(t[:50]), np.arange(50))
    with pytest.raises(InvalidInputError, match="t_s"):
        frame_rows(np.zeros(0))


def test_frame_duration_plays_real_time_within_bounds():
    assert frame_duration_s(10.0, 100) == pytest.approx(0.1)
    assert 120 * frame_duration_s(60.0, 120) == pytest.approx(15.0, abs=1.2)  # compressed to about 15 s
    assert 120 * frame_duration_s(1.0, 120) == pytest.approx(4.0, abs=1.2)  # stretched to about 4 s
    assert frame_duration_s(0.0, 1) >= 0.02


def test_clearance_colour():
    assert clearance_colour(np.inf, 0.01) == ARM_COLOUR
    assert clearance_colour(0.05, 0.01) == ARM_COLOUR
    assert clearance_colour(0.015, 0.01) == NEAR_COLOUR
    assert clearance_colour(0.005, 0.01) == CLASH_COLOUR
    assert clearance_colour(-0.001, None) == CLASH_COLOUR


@pytest.fixture(scope="module")
def box_report(tmp_path_factory):
    """A box plan folder with its report built (and so its animation, MP4 where ffmpeg exists)."""
    folder = box_plan(tmp_path_factory.mktemp("box") / "box")
    return folder, build_report(folder)


def test_gif_is_written_moves_and_shows_the_clearance_colour(box_report, tmp_path):
    folder, _ = box_report
    if not (folder / ANIMATION_GIF).exists():  # the report made an MP4: make the GIF in a copy of the folder
        folder = shutil.copytree(folder, tmp_path / "gif")
        write_animation(read_plan(folder), "gif")
    plan = read_plan(folder)
    path = folder / ANIMATION_GIF
    assert not (folder / "animation.mp4").exists()
    data = path.read_bytes()
    assert data.startswith(GIF_MAGIC) and len(data) < 3_000_000
    frames = gif_frames(path)
    assert 60 <= len(frames) <= MAX_FRAMES
    first = frames[0]
    assert first.reshape(-1, 3).std(axis=0).max() > 20, "blank frame"
    changed = [np.count_nonzero(np.any(a != b, axis=2)) for a, b in itertools.pairwise(frames)]
    assert min(changed) > 0, "two frames in a row are the same: the arm does not move"
    assert np.count_nonzero(np.any(frames[0] != frames[-1], axis=2)) > 2000
    # The arm's pixels take its clearance colour: the frame with the least clearance has the most red.
    rows = frame_rows(plan.trajectory.t_s)
    clearance = plan.trajectory.clearance_m[rows]
    red = np.array([0xC5, 0x30, 0x30])
    redness = [np.count_nonzero(np.abs(f - red).sum(axis=2) < 40) for f in frames]
    below, clear = clearance < 0.01, clearance > 0.02
    assert np.count_nonzero(below) >= 3 and np.count_nonzero(clear) >= 3
    assert min(np.array(redness)[below]) > 5 * max(np.array(redness)[clear]) + 50


def test_truss_plan_animation_is_small(tmp_path):
    folder = truss_plan(tmp_path / "truss")
    plan = read_plan(folder)
    path = write_animation(plan, "gif")
    assert len(path.read_bytes()) < 3_000_000
    frames = gif_frames(path)
    assert len(frames) == MAX_FRAMES
    assert np.count_nonzero(np.any(frames[0] != frames[len(frames) // 2], axis=2)) > 2000


@pytest.mark.skipif(shutil.which("ffmpeg") is None, reason="no ffmpeg on PATH: the MP4 path cannot run")
def test_mp4_where_ffmpeg_exists(tmp_path):
    folder = box_plan(tmp_path / "box")
    path = write_animation(read_plan(folder), "mp4")
    data = path.read_bytes()
    assert path.name == "animation.mp4" and data[4:8] == b"ftyp" and len(data) > 10_000


def test_build_report_embeds_the_animation(box_report):
    folder, paths = box_report
    movies = [p for p in paths if p.name.startswith("animation.")]
    assert len(movies) == 1 and movies[0].exists()
    html = (folder / "report.html").read_text(encoding="utf-8")
    mime = "image/gif" if movies[0].suffix == ".gif" else "video/mp4"
    assert f"data:{mime};base64," + base64.b64encode(movies[0].read_bytes()).decode() in html
    assert "<h2>Animation</h2>" in html


def test_no_animation_flag_of_plan_and_report(tmp_path):
    out = tmp_path / "circle"
    assert main(["plan", str(MISSIONS / "circle_12dof.yaml"), "--out", str(out), "--quiet", "--no-animation"]) == 0
    assert (out / "report.html").exists() and not list(out.glob("animation.*"))
    assert main(["report", str(out), "--no-animation"]) == 0
    assert not list(out.glob("animation.*"))
    assert main(["report", str(out)]) == 0
    movie = next(out.glob("animation.*"))
    if movie.suffix == ".gif":
        with Image.open(io.BytesIO(movie.read_bytes())) as img:
            assert img.n_frames > 10
    assert "<h2>Animation</h2>" in (out / "report.html").read_text(encoding="utf-8")


def _disjoint(a, b) -> bool:
    return min(a[2], b[2]) <= max(a[0], b[0]) or min(a[3], b[3]) <= max(a[1], b[1])


def test_labels_of_points_close_together_do_not_cover_each_other_or_the_points():
    from hyperik.report.view3d import place_labels

    rng = np.random.default_rng(5)
    anchors = np.vstack([300.0 + rng.uniform(-4, 4, (10, 2)), [[420.0, 260.0]]])  # ten crowded, one alone
    sizes = np.full((11, 2), (12.0, 11.0))
    corners, away = place_labels(anchors, sizes, anchors, 6.0, (0.0, 0.0, 640.0, 560.0))
    boxes = np.column_stack([corners, corners + sizes])
    marks = np.column_stack([anchors - 6.0, anchors + 6.0])
    apart = boxes + [-2.9, -2.9, 2.9, 2.9]  # two labels keep 3 px apart
    for i, a in enumerate(boxes):
        assert all(_disjoint(a, b) for b in apart[i + 1:]), boxes
        assert all(_disjoint(a, m) for m in marks), (a, marks)
        assert 0 <= a[0] and a[2] <= 640 and 0 <= a[1] and a[3] <= 560
    assert away[:10].any() and not away[10]  # some crowded ones stand off (with leaders), the lone one does not


def test_the_animations_node_labels_do_not_overlap(tmp_path):
    from matplotlib.text import Text

    from hyperik.report.stage import plan_stage

    plan = read_plan(truss_plan(tmp_path / "truss"))
    stage = plan_stage(plan, frame_rows(plan.trajectory.t_s))
    renderer = stage.fig.canvas.get_renderer()
    labels = [t for t in stage.fig.findobj(Text) if t.get_text() in plan.nodes.label]
    assert sorted(t.get_text() for t in labels) == sorted(plan.nodes.label)
    boxes = [tuple(t.get_window_extent(renderer).extents) for t in labels]
    assert all(_disjoint(a, b) for i, a in enumerate(boxes) for b in boxes[i + 1:]), boxes


def test_no_moving_part_hides_a_node_label(tmp_path):
    from matplotlib.lines import Line2D
    from matplotlib.text import Text
    from matplotlib.transforms import IdentityTransform

    from hyperik.report.stage import plan_stage

    plan = read_plan(truss_plan(tmp_path / "truss"))
    stage = plan_stage(plan, frame_rows(plan.trajectory.t_s))
    renderer = stage.fig.canvas.get_renderer()
    label = next(t for t in stage.fig.findobj(Text) if t.get_text() == plan.nodes.label[1])
    x0, y0, x1, y1 = label.get_window_extent(renderer).extents
    height = stage.fig.canvas.get_width_height()[1]
    cy = 0.5 * (y0 + y1)
    bar = stage.fig.add_artist(Line2D([x0 - 20, x1 + 20], [cy, cy], lw=30, color="#00ff00",
                                      transform=IdentityTransform(), animated=True))  # wider than the label
    box = np.s_[round(height - y1): round(height - y0), round(x0): round(x1)]
    plain = np.asarray(stage.picture([]))[box].astype(int)
    covered = np.asarray(stage.picture([bar]))[box].astype(int)
    bar.remove()
    dark = plain.max(axis=2) < 160  # the label's glyphs (grey 0.15, anti-aliased)
    assert dark.sum() > 5
    assert np.array_equal(covered[dark], plain[dark])  # the glyphs drawn over the bar, as they are
    green = (covered[..., 1] > 200) & (covered[..., 0] < 60)
    assert green.sum() > 0.3 * green.size  # and the bar is there around them
