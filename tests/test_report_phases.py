"""The approach and the retreat in the report: told apart from the mission on the time plots (shaded and
named), in the 3-D still view and the interactive view (the tool's path in their colours) and in the
animation's status line (the phase named)."""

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
    assert [colour for _, colour in pieces] == [PHASE_COLOURS["approach"], PATH_COLOUR, PHASE_COLOURS["retreat"]]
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
