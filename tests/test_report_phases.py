"""The approach and the retreat in the report: told apart from the mission on the time plots (shaded and
named), in the 3-D still view and the interactive view (the tool's path in their colours) and in the
animation's status line (the phase named)."""

import re

import numpy as np
import pytest

from hyperik.report import read_plan
from hyperik.report.plan_files import PHASES
from hyperik.report.plots import PHASE_COLOURS, PHASE_SHADES, NodeMarks, plot_joints
from hyperik.report.stage import PATH_COLOUR, _path_pieces
from hyperik.report.viewer import viewer_data


@pytest.fixture(scope="module")
def stowed_plan(readme_main_job):
    """The truss mission's plan folder, as the README's main job writes it (conftest)."""
    return read_plan(readme_main_job / "results" / "truss-inspection-20dof")


def test_the_transfers_spans_are_where_the_trajectory_says(stowed_plan):
    traj = stowed_plan.trajectory
    spans = traj.transfer_spans()
    assert [name for name, _, _ in spans] == ["approach", "retreat"]
    index = traj.phase_index
    for name, t0, t1 in spans:
        rows = np.flatnonzero(index == PHASES.index(name))
        assert (t0, t1) == (traj.t_s[rows[0]], traj.t_s[rows[-1]])
    assert spans[0][1] == traj.t_s[0] and spans[1][2] == traj.t_s[-1]  # stowed at both ends


def test_time_plots_shade_and_name_the_approach_and_the_retreat():
    t = np.linspace(0.0, 10.0, 101)
    q = np.zeros((101, 4))
    marks = NodeMarks(np.array([3.0, 7.0]), ("0", "1"), spans=(("approach", 0.0, 3.0), ("retreat", 7.0, 10.0)))
    fig = plot_joints(t, q, marks)
    ax = fig.axes[0]
    shades = {tuple(np.round(p.get_facecolor()[:3], 3)) for p in ax.patches}
    for name in ("approach", "retreat"):
        want = tuple(np.round(np.array([int(PHASE_SHADES[name][i:i + 2], 16) for i in (1, 3, 5)]) / 255, 3))
        assert want in shades
    assert {"approach", "retreat"} <= {text.get_text() for text in ax.texts}
    plain = plot_joints(t, q, NodeMarks(np.array([3.0, 7.0]), ("0", "1")))
    assert not plain.axes[0].patches and "approach" not in {x.get_text() for x in plain.axes[0].texts}


def test_the_tool_path_is_cut_into_its_phases_and_joined():
    path = np.arange(30.0).reshape(10, 3)
    phase = np.array([0, 0, 0, 1, 1, 1, 1, 2, 2, 2])
    pieces = _path_pieces(path, phase)
    assert [colour for _, colour, _ in pieces] == [PHASE_COLOURS["approach"], PATH_COLOUR, PHASE_COLOURS["retreat"]]
    assert [name for _, _, name in pieces] == ["approach", "mission", "retreat"]
    assert np.array_equal(pieces[0][0], path[:4]) and np.array_equal(pieces[1][0], path[3:8])
    assert np.array_equal(pieces[2][0], path[7:])
    assert len(_path_pieces(path, np.ones(10, int))) == 1 and _path_pieces(path, None)[0][1] == PATH_COLOUR


def test_the_interactive_view_knows_each_frames_phase_and_colours_the_path(stowed_plan):
    data = viewer_data(stowed_plan)
    phases = data["frames"]["phase"]
    assert phases[0] == "approach" and phases[-1] == "retreat" and "mission" in phases
    colours = data["path_colour"]
    assert len(colours) == len(data["path"]) // 3
    assert colours[0] == PHASE_COLOURS["approach"] and colours[-1] == PHASE_COLOURS["retreat"]
    assert None in colours  # the mission's stretch keeps the plain grey


def test_the_animation_names_the_phase_in_its_status_line(stowed_plan, monkeypatch):
    from hyperik.report.animation import render_frames
    from hyperik.report.stage import Stage

    lines = []
    picture = Stage.picture

    def noted(self, artists, heading="", line="", colour="#262626"):
        lines.append(line)
        return picture(self, artists, heading, line, colour)

    monkeypatch.setattr(Stage, "picture", noted)
    traj = stowed_plan.trajectory
    middle = int(np.flatnonzero(traj.phase_index == 1)[0])
    list(render_frames(stowed_plan, np.array([0, middle, traj.samples - 1])))
    assert lines[0].startswith("approach    t = 0.00") and lines[2].startswith("retreat    t = ")
    assert lines[1].startswith("t = ")


def test_the_least_clearance_is_told_on_the_trajectorys_clock_with_its_phase(stowed_plan):
    """summary.json's worst_clearance gives the time from the trajectory's first row (where clearance.png
    draws it), not the time within its phase, and names the phase that time lies in."""
    worst = stowed_plan.summary["worst_clearance"]
    found = re.fullmatch(r"t = (\d+\.\d{3}) s \((approach|mission|retreat)\): (.+)", worst)
    assert found is not None, worst
    t_worst, phase = float(found.group(1)), found.group(2)
    traj = stowed_plan.trajectory
    # the phase of the rows around that time
    row = int(np.searchsorted(traj.t_s, t_worst))
    assert traj.phase[min(row, traj.samples - 1)] == phase
    # the dense least clearance lies between the rows: the rows within one row's time of it come within 1 mm
    # of it (the rows' own least may lie elsewhere, where the clearance comes almost as low)
    step_s = 1.0 / 20.0  # the mission's sample_hz
    near = np.abs(traj.t_s - t_worst) <= 1.5 * step_s
    least = stowed_plan.summary["min_clearance_m"]
    assert near.any() and least <= traj.clearance_m[near].min() + 1e-12 <= least + 1e-3, traj.clearance_m[near]
    assert least <= traj.clearance_m.min() + 1e-12
    # truss_20dof.yaml's least clearance is in the retreat, which starts after the approach and the mission
    start = {p["phase"]: p["start_s"] for p in stowed_plan.summary["phases"]}
    assert phase == "retreat" and t_worst > start["retreat"]


def test_the_worst_clearance_keeps_its_parts_and_moves_onto_a_later_clock():
    import json
    import pickle

    from hyperik.planning.path_check import WorstClearance

    worst = WorstClearance(6.95, "retreat", "link 10 against truss strut 15: clearance 11.99 mm")
    assert worst == "t = 6.950 s (retreat): link 10 against truss strut 15: clearance 11.99 mm"
    later = worst.later(20.135)
    assert later == "t = 27.085 s (retreat): link 10 against truss strut 15: clearance 11.99 mm"
    assert (later.t_s, later.phase) == (pytest.approx(27.085), "retreat")
    assert json.loads(json.dumps({"w": later})) == {"w": str(later)}  # written as its text
    again = pickle.loads(pickle.dumps(later))
    assert again == later and again.t_s == later.t_s and again.what == later.what


def _clearance_like_the_truss():
    """A clearance curve like truss_20dof.yaml's: at the own links' ceiling for most of the approach and the
    retreat, down to 12 mm in the retreat, with four nodes between."""
    t = np.linspace(0.0, 36.5, 731)
    c = 0.03 + 0.075 * np.clip(np.cos(2 * np.pi * t / 36.5) * 1.6, 0, 1) - 0.018 * np.exp(-((t - 27.1) / 0.8) ** 2)
    marks = NodeMarks(np.array([14.37, 17.18, 18.30, 20.14]), ("0", "1", "2", "3"),
                      spans=(("approach", 0.0, 14.35), ("retreat", 20.19, 36.5)))
    return t, np.minimum(c, 0.105), marks


def _boxes(fig, texts):
    renderer = fig.canvas.get_renderer()
    return [t.get_window_extent(renderer) for t in texts]


def test_the_phase_names_stand_above_the_plot_off_the_curve_and_the_node_names():
    from hyperik.report.plots import plot_clearance

    t, c, marks = _clearance_like_the_truss()
    fig = plot_clearance(t, c, 0.01, marks, c[np.searchsorted(t, marks.t_s)], None, 0.105)
    fig.canvas.draw()
    ax = fig.axes[0]
    plot_box = ax.get_window_extent(fig.canvas.get_renderer())
    names = [x for x in ax.texts if x.get_text() in PHASE_COLOURS]
    labels = [x for x in ax.texts if x.get_text() in marks.labels]
    assert sorted(x.get_text() for x in names) == ["approach", "retreat"] and len(labels) == 4
    name_boxes, label_boxes = _boxes(fig, names), _boxes(fig, labels)
    for box in name_boxes:
        assert box.y0 >= plot_box.y1 - 0.5, (box, plot_box)  # above the plot, where no curve is drawn
        assert fig.bbox.contains(box.x0, box.y0) and fig.bbox.contains(box.x1, box.y1)
        assert not any(box.overlaps(other) for other in label_boxes), box
    title = ax.title.get_window_extent(fig.canvas.get_renderer())
    assert not any(box.overlaps(title) for box in name_boxes + label_boxes)


def test_the_clearance_plot_draws_and_explains_the_own_links_ceiling():
    from matplotlib.text import Annotation

    from hyperik.report.plots import plot_clearance

    t, c, marks = _clearance_like_the_truss()
    fig = plot_clearance(t, c, 0.01, marks, None, None, 0.105)
    fig.canvas.draw()
    ax = fig.axes[0]
    (ceiling,) = [ln for ln in ax.lines if ln.get_label().startswith("ceiling")]
    assert ceiling.get_ydata()[0] == pytest.approx(105.0)
    # every labelled line has its entry in the key beside the plot, and the key's texts fit the picture
    keyed = {x.get_text(): x for x in fig.texts}
    for line in ax.lines:
        if not line.get_label().startswith("_"):
            assert line.get_label() in keyed, line.get_label()
    for box in _boxes(fig, list(fig.texts)):
        assert fig.bbox.contains(box.x0, box.y0) and fig.bbox.contains(box.x1, box.y1), box
    (note,) = [x for x in fig.texts if x.get_text().startswith("Ceiling")]
    assert "105 mm" in note.get_text() and "own links" in note.get_text()
    assert not note.get_window_extent(fig.canvas.get_renderer()).overlaps(ax.xaxis.label.get_window_extent())
    (least,) = [x for x in ax.texts if isinstance(x, Annotation)]
    assert least.get_text().endswith("in the retreat") and "t = 27.10 s" in least.get_text()
    # a curve that never reaches the ceiling gets neither line nor note (the plot keeps its scale)
    low = plot_clearance(t, 0.5 * c, 0.01, marks, None, None, 0.105)
    assert not [ln for ln in low.axes[0].lines if ln.get_label().startswith("ceiling")]
    assert not [x for x in low.texts if x.get_text().startswith("Ceiling")]


def test_the_flat_clearance_of_the_truss_plan_is_the_own_links_ceiling(stowed_plan):
    """clearance.png's plateau is what its note says: links two apart across a straight link."""
    from hyperik.clearance.capsules import own_links_ceiling_m, self_clearances
    from hyperik.kinematics.chain import forward_kinematics

    ceiling = own_links_ceiling_m(stowed_plan.chain.link_length_m, stowed_plan.number("link_radius_m"))
    assert ceiling == pytest.approx(0.105)
    clearance = stowed_plan.trajectory.clearance_m
    assert clearance.max() <= ceiling + 1e-12
    flat = np.flatnonzero(clearance >= ceiling - 1e-9)
    assert flat.size > 100  # seconds of the approach and the retreat
    points = forward_kinematics(stowed_plan.chain, stowed_plan.trajectory.q_rad[flat]).p_base_points
    m = points.shape[1] - 1
    two_apart = np.array([(i, i + 2) for i in range(m - 2)], dtype=np.int64)
    own = self_clearances(np.ascontiguousarray(points), two_apart, stowed_plan.number("link_radius_m"))
    np.testing.assert_allclose(own.min(axis=1), ceiling, atol=1e-9)


@pytest.fixture(scope="module")
def node_stage(stowed_plan):
    from hyperik.report.stage import plan_stage

    return plan_stage(stowed_plan, [])  # the snapshots' still view: the arm at the nodes


def test_the_snapshots_view_holds_the_whole_truss_both_bays(stowed_plan, node_stage):
    from hyperik.report.stage import VIEW_TOP
    from hyperik.report.view3d import on_screen

    lo, hi = node_stage.box.bounds_m
    scene_lo, scene_hi = stowed_plan.scene.bounds
    assert np.all(lo <= scene_lo) and np.all(scene_hi <= hi), (node_stage.box, stowed_plan.scene.bounds)
    assert scene_hi[0] > 1.35  # bays: [2, 1, 1] of 0.5 m from x = 0.35 m
    assert node_stage.box.cropped.startswith("the approach and retreat run beyond the view")
    assert "scene spans" not in node_stage.box.cropped  # the scene is whole
    # every vertex of the truss falls inside the panel's view, below its heading
    px = on_screen(node_stage.ax, stowed_plan.scene.vertices)
    width, height = node_stage.fig.bbox.width, node_stage.fig.bbox.height
    assert px.min() >= 0 and px[:, 0].max() <= width and px[:, 1].max() <= VIEW_TOP * height


def test_the_snapshots_view_fills_its_panel_and_draws_the_arm_large(stowed_plan, node_stage):
    from hyperik.report.snapshots import node_views
    from hyperik.report.stage import FIT_MARGIN_PX, VIEW_TOP
    from hyperik.report.view3d import on_screen

    lo, hi = node_stage.box.bounds_m
    corners = np.array(np.meshgrid(*zip(lo, hi))).reshape(3, -1).T
    px = on_screen(node_stage.ax, corners)
    size = px.max(axis=0) - px.min(axis=0)
    width, height = node_stage.fig.bbox.width, node_stage.fig.bbox.height * VIEW_TOP
    side, below, above = FIT_MARGIN_PX
    # the box's projection reaches the margins on its limiting side (one scale on the three axes)
    assert max(size[0] / (width - 2 * side), size[1] / (height - below - above)) == pytest.approx(1.0, abs=0.01)
    # the arm at the nodes spans a third of the panel's width (0.355; on main before this view, about 0.2)
    arms = on_screen(node_stage.ax, node_views(stowed_plan).arms_m.reshape(-1, 3))
    assert np.ptp(arms[:, 0]) > 0.3 * width, np.ptp(arms[:, 0]) / width
    # the arm is drawn about as thick as its envelope: 45 mm at the panel's scale
    pt_per_m = np.ptp(arms[:, 0]) / np.ptp(node_views(stowed_plan).arms_m[..., :2] @ [np.sin(np.radians(58)),
                                                                                      np.cos(np.radians(58))])
    assert node_stage.arm_width_pt == pytest.approx(0.045 * pt_per_m * 72 / 100, rel=0.25)


def _overlaps(a, b) -> bool:
    return min(a[2], b[2]) > max(a[0], b[0]) and min(a[3], b[3]) > max(a[1], b[1])


def test_the_node_labels_overlap_neither_each_other_nor_a_star(stowed_plan, node_stage):
    from hyperik.report.snapshots import node_views
    from hyperik.report.stage import LABEL_GAP_PX
    from hyperik.report.view3d import on_screen

    boxes = node_stage.label_boxes_px
    assert len(boxes) == stowed_plan.nodes.count == 4
    assert not any(_overlaps(a, b) for i, a in enumerate(boxes) for b in boxes[i + 1:]), boxes
    stars = on_screen(node_stage.ax, node_views(stowed_plan).p_target)
    reach = node_stage.star_radius_px + LABEL_GAP_PX - 0.5
    assert node_stage.star_radius_px > 6.0  # the stars' real size (110 pt^2: 7.3 px)
    for box in boxes:
        for star in stars:
            assert not _overlaps(box, [*(star - reach), *(star + reach)]), (box, star)


def test_every_curve_and_mark_of_the_snapshots_is_in_their_key(stowed_plan, node_stage):
    from matplotlib.colors import to_hex

    from hyperik.report.snapshots import node_views, plot_snapshots

    picture = plot_snapshots(node_views(stowed_plan), node_stage)
    keyed = {(to_hex(k.style["color"]), k.style.get("marker", "None")) for k in picture.keys}
    labels = [k.label for k in picture.keys]
    assert len(set(labels)) == len(labels)
    # the still view's curves (the tool path by phase), its stars, and what each panel adds
    drawn = [(to_hex(line.get_color()), str(line.get_marker())) for line in node_stage.ax.lines]
    assert {c for c, _ in drawn} >= {PHASE_COLOURS["approach"], PHASE_COLOURS["retreat"]}
    for colour, marker in drawn:
        assert (colour, marker) in keyed, (colour, marker, keyed)
    assert {"node target (numbered)", "tool point", "tool direction", "base", "arm, clear"} <= set(labels)
    # the key is drawn: the strip above the panels has the transfers' colours, which only its samples use
    strip = 255.0 - picture.rgb[:picture.strip_px].reshape(-1, 3)  # each pixel's departure from white
    for name in ("approach", "retreat"):
        ink = 255.0 - np.array([int(PHASE_COLOURS[name][i:i + 2], 16) for i in (1, 3, 5)])
        share = strip @ ink / (ink @ ink)  # how much of the colour a pixel holds (anti-aliased, on white)
        off = np.linalg.norm(strip - share[:, None] * ink, axis=1)
        assert np.count_nonzero((share > 0.4) & (off < 12)) > 10, name


def test_a_scene_much_larger_than_the_arm_is_cropped_and_the_picture_says_so():
    from hyperik.kinematics.chain import Chain
    from hyperik.report.view3d import view_box

    chain = Chain(20, 0.15)
    arm = np.array([[0.0, 0.0, 0.0], [1.2, 0.3, 0.2]])
    station = np.array([[-20.0, -5.0, -3.0], [30.0, 5.0, 3.0]])  # a 50 m structure around it
    box = view_box(chain, [arm], station)
    lo, hi = box.bounds_m
    assert np.all(hi - lo < 3.0)  # the arm's surroundings, not the station
    assert box.cropped.startswith("view cropped to the arm's surroundings")
    assert "x -20.00 to 30.00 m" in box.cropped and "z -3.00 to 3.00 m" in box.cropped
    near = view_box(chain, [arm], np.array([[0.3, -0.2, -0.2], [1.4, 0.5, 0.4]]))
    assert near.cropped == "" and np.all(near.bounds_m[1] >= [1.4, 0.5, 0.4])


def test_the_clearance_plot_marks_the_least_clearance_the_summary_gives(stowed_plan):
    """clearance.png marked the least of the rows (12.0 mm at t = 21.95 s) where summary.json's worst_clearance
    gave the dense check's (11.9 mm at t = 23.48 s): two places for one least clearance.  It marks the
    summary's now, on the same clock."""
    from matplotlib.text import Annotation

    from hyperik.report.build import _least
    from hyperik.report.plots import NodeMarks, plot_clearance

    t_least, c_least = _least(stowed_plan)
    assert stowed_plan.summary["worst_clearance"].startswith(f"t = {t_least:.3f} s (retreat): ")
    assert c_least == stowed_plan.number("min_clearance_m") <= stowed_plan.trajectory.clearance_m.min()
    traj = stowed_plan.trajectory
    marks = NodeMarks(stowed_plan.nodes.t_s, stowed_plan.nodes.label, spans=traj.transfer_spans())
    fig = plot_clearance(traj.t_s, traj.clearance_m, 0.01, marks, least=(t_least, c_least))
    (least,) = [x for x in fig.axes[0].texts if isinstance(x, Annotation)]
    assert least.get_text() == f"min {1e3 * c_least:.1f} mm\nat t = {t_least:.2f} s\nin the retreat"
    assert least.xy == (t_least, 1e3 * c_least)
