"""The approach and the retreat in the report: told apart from the mission on the time plots (shaded and
named), in the 3-D still view and the interactive view (the tool's path in their colours) and in the
animation's status line (the phase named)."""

import re
from pathlib import Path

import numpy as np
import pytest

from hyperik.cli.main import main
from hyperik.report import read_plan
from hyperik.report.plan_files import PHASES
from hyperik.report.plots import PHASE_COLOURS, PHASE_SHADES, NodeMarks, plot_joints
from hyperik.report.stage import PATH_COLOUR, _path_pieces
from hyperik.report.viewer import viewer_data

TRUSS = Path(__file__).resolve().parent.parent / "missions" / "truss_20dof.yaml"


@pytest.fixture(scope="module")
def stowed_plan(tmp_path_factory):
    out = tmp_path_factory.mktemp("phases") / "truss"
    assert main(["plan", str(TRUSS), "--out", str(out), "--quiet", "--no-report"]) == 0
    return read_plan(out)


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
    # the dense least clearance lies between the rows: at most one row's time from the rows' own least
    least_row = int(np.argmin(traj.clearance_m))
    step_s = 1.0 / 20.0  # the mission's sample_hz
    assert abs(traj.t_s[least_row] - t_worst) <= 1.5 * step_s, (traj.t_s[least_row], t_worst)
    assert stowed_plan.summary["min_clearance_m"] <= traj.clearance_m[least_row] + 1e-12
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
