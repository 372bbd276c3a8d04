"""What a new user meets in the first hour: the help, Ctrl-C, the summary line, validating a sweep file and a
checkout that running the README leaves clean (issue 14)."""

import csv
import io
import json
import os
import re
import shutil
import signal
import sys
import threading
from pathlib import Path

import numpy as np
import pytest
from conftest import git

from hyperik.cli.main import main

ROOT = Path(__file__).resolve().parent.parent
MISSIONS = ROOT / "missions"
RESULTS = ROOT / "results"
COMMANDS = ("plan", "validate", "report", "sweep", "solve", "fk", "export-urdf")


def run(capsys, *args):
    code = main(list(args))
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.mark.parametrize("command", ["", *COMMANDS])
def test_help_shows_flags_as_flags(capsys, command):
    code, out, _ = run(capsys, *([command] if command else []), "--help")
    assert code == 0
    assert "<bool>" not in out and "BOOL" not in out
    if command == "plan":
        for flag in ("--quiet", "--no-report", "--no-animation"):
            assert re.search(rf"^\s+{flag}\s{{2,}}\S", out, re.MULTILINE), out  # the flag, then its help at once


def test_a_flag_takes_no_value(tmp_path, capsys):
    code, _, err = run(capsys, "plan", str(MISSIONS / "circle_12dof.yaml"), "--quiet", "true")
    assert code == 2 and "unexpected extra argument" in err.lower()


def test_validate_recognises_a_sweep_file_and_checks_its_cases(tmp_path, capsys):
    sweep = MISSIONS / "sweep_truss.yaml"
    code, out, err = run(capsys, "validate", str(sweep))
    assert code == 0 and err == ""
    assert out.strip() == (f"{sweep}: a valid sweep file: 12 cases of truss-inspection-20dof "
                           f"(manipulator.link_radius_m, environment.truss.bay_size_m); run it with: "
                           f"hyperik sweep {sweep}")
    bad = tmp_path / "bad_sweep.yaml"
    bad.write_text(f"mission: {MISSIONS / 'truss_20dof.yaml'}\nsweep:\n  manipulator.dof: [20, 21]\n")
    code, out, err = run(capsys, "validate", str(bad))
    assert code == 2 and "1 of 2 sweep cases are not valid missions" in err and "manipulator.dof" in err
    assert "Traceback" not in err


def test_the_summary_line_says_the_motion_and_the_planning_time(tmp_path, capsys):
    code, out, err = run(capsys, "plan", str(MISSIONS / "circle_12dof.yaml"), "--out", str(tmp_path / "c"),
                         "--no-animation")
    assert code == 0 and out == ""  # (every message on stderr)
    line = err.splitlines()[-2]
    assert re.fullmatch(r"circle-12dof: 6 nodes \(0 inserted\), a motion of 10\.00 s; planned in \d+\.\d\d s"
                        r"( \(and \d+ s compiling the kernels, once\))?, files and report in \d+\.\d\d s; "
                        r"no environment, max tool deviation \d+\.\d\d mm", line), line
    times = json.loads((tmp_path / "c" / "run_times.json").read_text())
    assert set(times) == {"planning_s", "compile_s", "solve_time_s", "stage_times_s", "node_solve_times_s",
                          "transfer_planning_s", "report_s", "report_cpu_s"}
    assert times["transfer_planning_s"] == {}  # the circle mission has no start or end
    assert len(times["node_solve_times_s"]) == 6 and times["report_s"] > 0
    cpu = times["report_cpu_s"]  # (drawn in the report's child where the process forks, else here)
    assert cpu["this_process_s"] >= 0 and cpu["children_s"] >= 0 and cpu["this_process_s"] + cpu["children_s"] > 0
    assert times["stage_times_s"]["kernels_s"] > 0  # loading the kernels, not a node's solve


def test_without_a_terminal_a_plan_logs_its_start_the_compile_and_its_end(tmp_path, capsys, monkeypatch):
    """Issue 22: redirected to a file, a plan said nothing until it ended, not even that it was compiling for
    a minute.  Now (stderr not a terminal, as under capsys) a line when it starts, one when the kernels start
    compiling, and the summary line, each written when it happens."""
    import numba

    from hyperik import jit
    from hyperik.planning import plan as planning

    real = planning.plan_mission
    seen = {}

    def plan_mission(mission, *args, **kwargs):
        seen["before"] = capsys.readouterr().err  # what a log file holds when the planning starts
        monkeypatch.setattr(jit._CLOCK, "compiled", False)  # as in a process that has compiled nothing yet
        numba.njit(lambda x: x + 1)(1)  # the first compile of the process (not cached)
        seen["compiling"] = capsys.readouterr().err
        return real(mission, *args, **kwargs)

    monkeypatch.setattr(planning, "plan_mission", plan_mission)
    out = tmp_path / "c"
    code, _, err = run(capsys, "plan", str(MISSIONS / "circle_12dof.yaml"), "--out", str(out), "--no-report")
    assert code == 0
    assert seen["before"] == f"hyperik: planning circle-12dof (6 nodes, 12 DOF) into {out}\n"
    assert seen["compiling"].startswith("hyperik: compiling the kernels for this machine") and "about" in seen["compiling"]
    summary, where = err.splitlines()
    assert summary.startswith("circle-12dof: 6 nodes (0 inserted), a motion of 10.00 s; planned in ")
    assert where == f"results in {out}"
    # --quiet: not a word, the compile notice included
    monkeypatch.setattr(jit._CLOCK, "first_callbacks", [])
    code, _, err = run(capsys, "plan", str(MISSIONS / "circle_12dof.yaml"), "--out", str(out), "--no-report",
                       "--quiet")
    assert code == 0 and err == "" and seen["compiling"] == ""


def _in_a_callback(frame) -> bool:
    """Whether ``frame`` runs inside a weakref callback, a ``__del__``, a callback of llvmlite's C code (numba
    loading its kernels) or a hook that ``os.fork`` calls (logging's, around a fork of the sampling planner or
    the retreat), where Python drops an exception with "Exception ignored"."""
    while frame is not None:
        name = frame.f_code.co_filename
        if "weakref" in name or "llvmlite" in name or frame.f_code.co_name == "__del__":
            return True
        if name.endswith("logging/__init__.py") and frame.f_code.co_name in ("_acquireLock", "_releaseLock"):
            return True
        frame = frame.f_back
    return False


def test_ctrl_c_while_planning_says_so_and_writes_nothing(tmp_path, capsys, monkeypatch):
    """A real SIGINT amid the planning, raised as in a terminal (a process started in the background may have
    inherited SIGINT ignored); sent again if it landed in a callback, where Python would drop it (or did:
    ``sys.unraisablehook``)."""
    from hyperik.mission import load_mission
    from hyperik.planning.nodes import NodeSolver

    NodeSolver(load_mission(MISSIONS / "truss_20dof.yaml")).load_kernels()  # every kernel loaded
    out = tmp_path / "truss"
    state = {"raised": False, "done": threading.Event(), "planning": threading.Event()}
    solve = NodeSolver.solve

    def planning_starts(self, *args, **kwargs):  # the nodes: Python around compiled kernels, as most of a plan
        state["planning"].set()
        return solve(self, *args, **kwargs)

    def ctrl_c(signum, frame):
        if not state["raised"] and not _in_a_callback(frame):
            state["raised"] = True
            raise KeyboardInterrupt

    def press() -> None:
        state["planning"].wait(60)
        while not state["done"].wait(0.05) and not state["raised"]:
            os.kill(os.getpid(), signal.SIGINT)

    def dropped(unraisable) -> None:  # an interrupt Python dropped where it could not raise it: press again
        if isinstance(unraisable.exc_value, KeyboardInterrupt):
            state["raised"] = False
        else:
            sys.__unraisablehook__(unraisable)

    monkeypatch.setattr(NodeSolver, "solve", planning_starts)
    monkeypatch.setattr(sys, "unraisablehook", dropped)
    previous = signal.signal(signal.SIGINT, ctrl_c)
    presser = threading.Thread(target=press)
    presser.start()
    try:
        code, _, err = run(capsys, "plan", str(MISSIONS / "truss_20dof.yaml"), "--out", str(out))
    finally:
        state["done"].set()
        presser.join()
        signal.signal(signal.SIGINT, previous)
    assert code == 130, (code, state["raised"], err)  # (what the command said, where a press was lost)
    # (in the planning, or when it is fast, in the writing of the files)
    assert re.fullmatch(r"hyperik: planning truss-inspection-20dof \(4 nodes, 20 DOF\) into .*\n"
                        r"hyperik: interrupted; the plan (was not finished|'s files were not written) and "
                        r"nothing was written\n", err), err
    assert list(tmp_path.iterdir()) == []


def test_an_interrupt_that_numba_wraps_is_an_interrupt(capsys):
    import typer

    from hyperik.cli.app import interrupted_says

    with pytest.raises(typer.Exit) as stop, interrupted_says("nothing was written"):
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as exc:  # what numba raises when Ctrl-C lands in one of its callbacks
            raise SystemError("<function _numba_unpickle> returned a result with an exception set") from exc
    assert stop.value.exit_code == 130
    assert capsys.readouterr().err == "hyperik: interrupted; nothing was written\n"
    with pytest.raises(SystemError), interrupted_says("nothing was written"):
        raise SystemError("a real one")


@pytest.mark.parametrize("where", ["here", "child"])
def test_ctrl_c_while_writing_keeps_the_earlier_result(tmp_path, capsys, monkeypatch, where):
    """Interrupted while the report is built: in this process, or while it waits for the report's child."""
    out = tmp_path / "circle"
    assert run(capsys, "plan", str(MISSIONS / "circle_12dof.yaml"), "--out", str(out), "--no-report")[0] == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    if where == "here":
        monkeypatch.setattr("hyperik.report.ahead.start", lambda: None)
        monkeypatch.setattr("hyperik.report.build_report", interrupted)
    else:
        monkeypatch.setattr("hyperik.report.ahead.ReportAhead.build", interrupted)
        monkeypatch.setattr("hyperik.forked.can_fork", lambda with_threads=False: True)
    code, _, err = run(capsys, "plan", str(MISSIONS / "circle_12dof.yaml"), "--out", str(out))
    assert code == 130
    assert err == (f"hyperik: planning circle-12dof (6 nodes, 12 DOF) into {out}\n"
                   f"hyperik: interrupted; the plan's files were not written and {out} is as it was\n")
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert [p.name for p in tmp_path.iterdir()] == ["circle"]  # no temporary folder left


def test_ctrl_c_in_report_leaves_the_folder_as_it_was(tmp_path, capsys, monkeypatch):
    out = tmp_path / "circle"
    assert run(capsys, "plan", str(MISSIONS / "circle_12dof.yaml"), "--out", str(out), "--no-animation")[0] == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}

    def interrupted(*args, **kwargs):  # the frames are drawn by now, nothing written yet
        raise KeyboardInterrupt

    monkeypatch.setattr("hyperik.report.build.save_animation", interrupted)
    code, _, err = run(capsys, "report", str(out))
    assert code == 130 and err == f"hyperik: interrupted; nothing was changed in {out}\n"
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert [p.name for p in tmp_path.iterdir()] == ["circle"]


def test_ctrl_c_in_a_batch_solve_writes_nothing(tmp_path, capsys, monkeypatch):
    targets, solutions = tmp_path / "t.csv", tmp_path / "s.csv"
    targets.write_text("x,y,z,kx,ky,kz\n0.75,0.2,0.1,0,1,1\n")
    solutions.write_text("earlier")

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr("hyperik.kinematics.batch.solve_batch", interrupted)  # (the command imports it)
    code, _, err = run(capsys, "solve", "--dof", "20", "--link-length", "0.15", "--targets", str(targets),
                       "--out", str(solutions))
    assert code == 130 and err == f"hyperik: interrupted; nothing was written to {solutions}\n"
    assert solutions.read_text() == "earlier"


# ------------------------------------------------------------------------------ the README leaves it clean

REFERENCE = RESULTS / "reference"  # the committed reference outputs, where no plan writes by default
KEPT = ["mission.yaml", "nodes.csv", "report.html", "summary.json", "trajectory.csv"]  # what is committed of one
HAS_GIT = shutil.which("git") is not None


def _table(text: str) -> tuple[list[str], np.ndarray, list[list[str]]]:
    rows = list(csv.reader(io.StringIO(text)))
    numbers = np.array([[_number(c) for c in r] for r in rows[1:]])
    words = [[c for c in r if np.isnan(_number(c)) and c not in ("", "nan")] for r in rows[1:]]
    return rows[0], numbers, words


def _number(cell: str) -> float:
    try:
        return float(cell)
    except ValueError:
        return float("nan")


def _same_json(a, b) -> bool:
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(_same_json(a[k], b[k]) for k in a)
    if isinstance(a, list):
        return isinstance(b, list) and len(a) == len(b) and all(map(_same_json, a, b))
    if isinstance(a, float) and isinstance(b, float):
        return a == pytest.approx(b, rel=1e-9, abs=1e-12)
    return a == b


def test_the_readme_main_job_gives_the_committed_reference(readme_main_job):
    """What the README's main job writes (results/truss-inspection-20dof) is the committed reference
    (results/reference/truss-inspection-20dof): nothing in it may depend on the machine's speed.  Numbers are
    compared to 1e-9, the page without its images, so that another processor's last bits do not count."""
    committed = REFERENCE / "truss-inspection-20dof"
    assert sorted(p.name for p in committed.iterdir() if p.name in KEPT) == KEPT
    out = readme_main_job / "results" / "truss-inspection-20dof"
    written = sorted(p.name for p in out.iterdir())
    assert set(KEPT) <= set(written) and "run_times.json" in written
    for name in KEPT:
        mine, theirs = (out / name).read_text(), (committed / name).read_text()
        if name.endswith(".csv"):
            (head_a, num_a, words_a), (head_b, num_b, words_b) = _table(mine), _table(theirs)
            assert head_a == head_b and words_a == words_b, name
            np.testing.assert_allclose(num_a, num_b, rtol=1e-9, atol=1e-12, equal_nan=True, err_msg=name)
        elif name.endswith(".json"):
            assert _same_json(json.loads(mine), json.loads(theirs)), name
        elif name.endswith(".html"):
            images = re.compile(r"data:[a-z/]+;base64,[A-Za-z0-9+/=]+")
            assert images.sub("IMAGE", mine) == images.sub("IMAGE", theirs), name
        else:
            assert mine == theirs, name
    summary = json.loads((out / "summary.json").read_text())
    assert not [key for key in summary if key.endswith(("time_s", "times_s"))]


@pytest.mark.skipif(not HAS_GIT, reason="git is not installed")
def test_the_readme_main_job_leaves_a_clone_clean_whatever_the_last_digits(readme_main_job):
    """Issue 21: in a fresh clone on another machine the plan differed from the committed results from the 10th
    digit, and four files showed as modified.  The plan now writes where git ignores (results/<name>/), and
    the committed reference (here with a float changed in its last digit) lies where no plan writes."""
    assert git(readme_main_job, "status", "--porcelain", "--untracked-files=all") == ""
    assert (readme_main_job / "results" / "truss-inspection-20dof" / "report.html").is_file()  # it did write


@pytest.mark.skipif(not HAS_GIT or not (ROOT / ".git").exists(), reason="not a git checkout")
def test_git_ignores_what_a_run_adds_to_results():
    import subprocess

    added = ["results/sweeps/truss-inspection-20dof_link_radius_m/sweep.csv",
             "results/sweeps/sweep_truss/cases/001/nodes.csv",
             "results/truss-inspection-20dof/run_times.json", "results/truss-inspection-20dof/nodes.csv",
             "results/circle-12dof.failed/failure.txt", "results/reference/truss-inspection-20dof/joints.png",
             "results/reference/truss-inspection-20dof/run_times.json"]
    proc = subprocess.run(["git", "check-ignore", *added], cwd=ROOT, capture_output=True, text=True, check=False)
    assert proc.stdout.split() == added
    kept = [f"results/reference/truss-inspection-20dof/{name}" for name in KEPT] + ["results/regenerate.sh"]
    proc = subprocess.run(["git", "check-ignore", *kept], cwd=ROOT, capture_output=True, text=True, check=False)
    assert proc.stdout == ""
    sweep_file = (MISSIONS / "sweep_truss.yaml").read_text()
    assert not re.search(r"^out:", sweep_file, re.MULTILINE)  # so it goes to results/sweeps/sweep_truss
    # where no plan writes by default: the reference of every example mission
    for mission in MISSIONS.glob("*.yaml"):
        text = mission.read_text()
        if not re.search(r"^sweep:", text, re.MULTILINE):
            name = re.search(r"^name: (\S+)", text, re.MULTILINE).group(1)
            assert sorted(p.name for p in (REFERENCE / name).iterdir() if p.name in KEPT) == KEPT, name
