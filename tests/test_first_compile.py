"""The first compile on both cores (hyperik.planning.compile, hyperik.jit's helper) and the kernels a process
loads once (hyperik.planning.nodes)."""

import subprocess
import sys
import time
from pathlib import Path

from hyperik import jit
from hyperik.mission import load_mission
from hyperik.planning import compile as first_compile
from hyperik.planning import nodes
from hyperik.planning.motion_check import MotionChecker
from hyperik.planning.nodes import NodeSolver

MISSIONS = Path(__file__).resolve().parent.parent / "missions"


def test_a_helper_starts_only_for_a_cold_cache_a_searched_plan_and_two_cores(monkeypatch):
    started = []
    monkeypatch.setattr(jit, "start_helper", started.append)
    monkeypatch.setattr(first_compile.os, "cpu_count", lambda: 1)
    truss, circle = load_mission(MISSIONS / "truss_20dof.yaml"), load_mission(MISSIONS / "circle_12dof.yaml")
    assert not first_compile.begin(truss, cold=True) and started == []  # one core: nothing to share
    monkeypatch.setattr(first_compile.os, "cpu_count", lambda: 2)
    assert not first_compile.begin(truss, cold=False) and not first_compile.begin(circle, cold=True)
    assert started == []
    assert first_compile.begin(truss, cold=True)
    assert started == [[sys.executable, "-m", "hyperik.planning.compile", str(truss.source_path)]]


def test_while_a_helper_compiles_the_plan_compiles_the_motion_check_then_waits(monkeypatch):
    mission = load_mission(MISSIONS / "truss_20dof.yaml")
    monkeypatch.setattr(nodes, "_KERNELS_LOADED", set())
    calls = []
    monkeypatch.setattr(nodes, "helper_running", lambda: True)
    monkeypatch.setattr(nodes, "wait_for_helper", lambda: calls.append("wait"))
    monkeypatch.setattr(MotionChecker, "load_kernels", lambda self: calls.append("motion check"))
    NodeSolver(mission).load_kernels()
    assert calls == ["motion check", "wait"]
    calls.clear()
    monkeypatch.setattr(nodes, "_KERNELS_LOADED", set())
    monkeypatch.setattr(nodes, "helper_running", lambda: False)
    NodeSolver(mission).load_kernels()
    assert calls == ["wait"]  # no helper: the node's kernels alone


def test_the_motion_checks_kernels_load_without_counting_checks():
    mission = load_mission(MISSIONS / "truss_20dof.yaml")
    checker = MotionChecker(mission.chain, nodes.scene_of(mission), mission.environment.clearance_margin_m)
    checker.load_kernels()
    assert checker.checks == 0


def test_the_helper_solves_the_easy_target_of_the_missions_arm():
    out = subprocess.run([sys.executable, "-m", "hyperik.planning.compile", str(MISSIONS / "circle_12dof.yaml")],
                         check=False, capture_output=True, text=True, timeout=900)
    assert out.returncode == 0 and out.stdout == "", out.stderr


def test_waiting_for_the_helper_counts_as_compiling():
    jit.start_helper([sys.executable, "-c", "import time; time.sleep(0.5)"])
    compiled, work, wall = jit.compile_time_s(), jit.work_clock(), time.perf_counter()
    jit.wait_for_helper()
    waited = time.perf_counter() - wall
    assert waited >= 0.3 and jit.compile_time_s() - compiled >= waited - 1e-3
    assert jit.work_clock() - work < 0.05  # the work clock stood still
    jit.wait_for_helper()  # no helper left: returns at once


def test_a_process_loads_the_kernels_of_a_kind_of_plan_once(monkeypatch):
    mission = load_mission(MISSIONS / "circle_12dof.yaml")
    monkeypatch.setattr(nodes, "_KERNELS_LOADED", set())
    solves = []
    real = nodes.solve
    monkeypatch.setattr(nodes, "solve", lambda *a, **k: solves.append(1) or real(*a, **k))
    NodeSolver(mission).load_kernels()
    NodeSolver(mission).load_kernels()  # a sweep worker's next case: nothing more to load
    assert solves == [1]
