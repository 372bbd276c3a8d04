"""Shared test data, and the plans several test modules read: planned once for the whole run (the first
worker of ``pytest -n`` that needs one plans it, the others read it), never changed by a test."""

import fcntl
import os
import pickle
import shutil
from pathlib import Path

import numpy as np
import pytest

from hyperik.kinematics.chain import Chain, forward_kinematics

ROOT = Path(__file__).resolve().parent.parent
MISSIONS = ROOT / "missions"
RESULTS = ROOT / "results"

# Table 2 of the paper: six nodes of the 12-DOF circle mission, degrees.
PAPER_TABLE2_DEG = np.array(
    [
        [83.54, 47.14, 17.40, -49.27, -19.00, -15.97, -72.16, 24.53, 52.14, -11.43, 71.36, 29.40],
        [79.76, 44.78, 17.23, -44.57, -23.08, -15.23, -71.78, 26.78, 51.75, -10.49, 71.48, 28.58],
        [72.10, 40.58, 18.44, -35.33, -32.40, -13.12, -71.43, 28.86, 51.05, -9.44, 71.65, 27.61],
        [66.82, 37.70, 23.44, -32.23, -38.05, -9.99, -72.04, 25.07, 50.99, -10.58, 71.50, 28.51],
        [65.83, 35.96, 33.36, -36.62, -36.71, -7.32, -73.20, 15.46, 51.61, -13.71, 70.98, 31.13],
        [66.16, 35.34, 39.39, -39.17, -35.27, -6.20, -73.60, 9.57, 51.97, -15.54, 70.67, 32.60],
    ]
)

# Section 5.2: the four nodes of the 20-DOF truss inspection (m, unit directions).
PAPER_TRUSS_NODES = [
    ((0.75, 0.20, 0.10), (0.0, 1 / np.sqrt(2), 1 / np.sqrt(2))),
    ((0.70, 0.15, 0.10), (0.0, 1.0, 0.0)),
    ((0.65, 0.25, 0.10), (0.0, 1.0, 0.0)),
    ((0.65, 0.35, 0.10), (0.0, 1.0, 0.0)),
]


def random_reachable_targets(chain: Chain, count: int, seed: int, half_range_deg: float = 45.0):
    """(count, 3) end points and (count, 3) directions: forward kinematics of uniform random joints."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(-np.radians(half_range_deg), np.radians(half_range_deg), (count, chain.dof))
    pose = forward_kinematics(chain, q)
    return pose.p_base_tip, pose.k_base_tip


@pytest.fixture
def chain20() -> Chain:
    return Chain(20, 0.15)


def once_for_the_run(tmp_path_factory, worker_id: str, name: str, make):
    """``make()`` once for the whole test run: in one process, or by the first pytest-xdist worker that asks
    (the others wait for it and read its pickle, under the run's temporary root)."""
    if worker_id == "master":
        return make()
    root = tmp_path_factory.getbasetemp().parent
    made = root / f"{name}.pickle"
    with open(root / f"{name}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if made.is_file():
            return pickle.loads(made.read_bytes())
        value = make()
        made.write_bytes(pickle.dumps(value))
        return value


@pytest.fixture(scope="session")
def truss_mission_plan(tmp_path_factory, worker_id):
    """(mission, plan) of missions/truss_20dof.yaml, the truss inspection with its approach and retreat (the
    plan the tests of the approach, the retreat, the path check and the mesh compare with)."""

    def make():
        from hyperik.mission import load_mission
        from hyperik.planning.plan import plan_mission

        mission = load_mission(MISSIONS / "truss_20dof.yaml")
        plan = plan_mission(mission)
        assert plan.success, plan.reason
        return mission, plan

    return once_for_the_run(tmp_path_factory, worker_id, "truss_mission_plan", make)


def git(folder: Path, *args: str) -> str:
    """``git ARGS`` in ``folder`` (a throwaway identity for commits); its output."""
    import subprocess

    command = ["git", "-c", "user.name=t", "-c", "user.email=t@t", "-c", "commit.gpgsign=false", *args]
    return subprocess.run(command, cwd=folder, capture_output=True, text=True, check=True).stdout


def _last_digit_changed(path: Path) -> None:
    """One float of a committed file changed in its last digit, as another machine's plan would have it."""
    import re

    text = path.read_text()
    match = re.search(r'"duration_s": (\d+\.\d+)', text)
    digits = match.group(1)
    changed = digits[:-1] + str((int(digits[-1]) + 1) % 10)
    path.write_text(text[: match.start(1)] + changed + text[match.end(1):])


@pytest.fixture(scope="session")
def readme_main_job(tmp_path_factory, worker_id):
    """A clone of this checkout (its missions and results/, committed there with git where git exists) in
    which one committed float of the truss reference differs in its last digit, and the README's main job,
    ``hyperik plan missions/truss_20dof.yaml``, run in it as written (the default folder, the report).  Its
    plan folder is ``<clone>/results/truss-inspection-20dof``."""
    return once_for_the_run(tmp_path_factory, worker_id, "readme_main_job", lambda: _main_job(tmp_path_factory))


def _main_job(tmp_path_factory) -> Path:
    from hyperik.cli.main import main

    clone = tmp_path_factory.mktemp("clone")
    shutil.copytree(MISSIONS, clone / "missions")
    (clone / "results").mkdir()
    for name in (".gitignore", "regenerate.sh"):
        shutil.copy2(RESULTS / name, clone / "results" / name)
    shutil.copytree(RESULTS / "reference", clone / "results" / "reference")
    if shutil.which("git") is not None:
        git(clone, "init", "-q")
        _last_digit_changed(clone / "results" / "reference" / "truss-inspection-20dof" / "summary.json")
        git(clone, "add", "-A")
        git(clone, "commit", "-q", "-m", "a clone")
    cwd = Path.cwd()
    os.chdir(clone)
    try:
        code = main(["plan", "missions/truss_20dof.yaml"])
    finally:
        os.chdir(cwd)
    assert code == 0
    return clone


@pytest.fixture(scope="session")
def free_floating_plan(tmp_path_factory, worker_id):
    """(mission, plan, folder) of missions/truss_20dof_free.yaml, the truss inspection on a free-floating
    servicer, written with its report (no animation)."""

    def make():
        from hyperik.mission import load_mission
        from hyperik.planning.output import write_plan
        from hyperik.planning.plan import plan_mission

        source = MISSIONS / "truss_20dof_free.yaml"
        mission = load_mission(source)
        plan = plan_mission(mission)
        assert plan.success, plan.reason
        out = write_plan(plan, tmp_path_factory.mktemp("free") / "plan", source.read_text(encoding="utf-8"),
                         animation=False)
        return mission, plan, out

    return once_for_the_run(tmp_path_factory, worker_id, "free_floating_plan", make)


# The files that take the most processor time, heaviest first (measured: CPU seconds in their tests, serial,
# 2026-12-18): with pytest-xdist each file runs on one worker, and starting the long ones first keeps one
# worker from being left with them at the end while the other idles.
HEAVY_FIRST = ("test_sweep.py", "test_quiet_base.py", "test_plan.py", "test_report.py", "test_transfer.py",
               "test_cli_first_hour.py", "test_animation.py", "test_clearance_search.py",
               "test_free_floating_plan.py", "test_forked.py", "test_viewer.py")


def pytest_collection_modifyitems(session, config, items):
    rank = {name: i for i, name in enumerate(HEAVY_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))  # (stable: the rest keep their order)


# A fresh clone (CI) has no compiled kernels: each pytest-xdist worker would compile the ones its first tests
# call, both the largest (the IK's first pass) at once.  Instead, as a first plan does with its helper
# (hyperik.planning.compile), worker gw0 compiles the first pass and the clearance search's and motion check's
# kernels while gw1 compiles those of a scene of meshes and the base motion's, and each waits for the other's
# before its first test: no kernel is compiled twice.
COLD_COMPILE_ENV = "HYPERIK_TESTS_COLD_COMPILE"  # set by the controller: the folder of the workers' markers
COLD_COMPILE_WAIT_S = 600.0


def pytest_sessionstart(session):
    worker = os.environ.get("PYTEST_XDIST_WORKER")
    if worker is None:  # the controller (or a run without workers), before any worker starts
        from hyperik import jit

        if session.config.getoption("numprocesses", None) and not jit.kernels_cached():
            import tempfile

            os.environ[COLD_COMPILE_ENV] = tempfile.mkdtemp(prefix="hyperik-compile-")
        return
    folder = os.environ.get(COLD_COMPILE_ENV)
    if folder is None or worker not in ("gw0", "gw1"):
        return
    # Each worker's share (CPU s from an empty cache on this machine), then a wait for the other's: no test runs
    # before every kernel is in the cache, so that none is compiled by both.  gw0: the first pass (25) and then
    # the search and the motion check (11: their IK parts are the first pass's); gw1: the motion check of a
    # scene of meshes (a family of its own, 28) and the base motion (5.5).
    import time

    shares = {"gw0": (_compile_first_pass, _compile_search_and_motion_check),
              "gw1": (_compile_mesh_motion_check, _compile_base_motion)}
    try:
        for compile_share in shares[worker]:
            compile_share()
    finally:
        (Path(folder) / f"{worker}.done").touch()
    other = Path(folder) / ("gw1.done" if worker == "gw0" else "gw0.done")
    waited = time.monotonic()
    while not other.exists() and time.monotonic() - waited < COLD_COMPILE_WAIT_S:
        time.sleep(0.2)


def _truss_mission():
    from hyperik.mission import load_mission

    return load_mission(MISSIONS / "truss_20dof.yaml")


def _compile_first_pass() -> None:
    from hyperik.kinematics.solver import solve
    from hyperik.planning.nodes import easy_target

    mission = _truss_mission()
    solve(mission.chain, easy_target(mission.chain), mission.ik)


def _compile_search_and_motion_check() -> None:
    from hyperik.clearance.node import load_search_kernels
    from hyperik.planning.motion_check import MotionChecker
    from hyperik.planning.nodes import easy_target, scene_of

    mission = _truss_mission()
    scene = scene_of(mission)
    load_search_kernels(mission.chain, easy_target(mission.chain), scene, mission.ik, mission.search_settings())
    MotionChecker(mission.chain, scene, mission.environment.clearance_margin_m).load_kernels()


def _compile_mesh_motion_check() -> None:
    import tempfile

    import trimesh

    from hyperik.clearance.collision import CollisionScene
    from hyperik.clearance.environment import EnvironmentSpec, MeshSpec, Pose
    from hyperik.planning.motion_check import MotionChecker

    mission = _truss_mission()
    with tempfile.TemporaryDirectory() as folder:
        trimesh.creation.icosphere(subdivisions=1, radius=0.1).export(Path(folder) / "ball.stl")
        spec = MeshSpec(path=Path("ball.stl"), pose=Pose((0.8, 0.0, 0.0)))
        scene = CollisionScene(EnvironmentSpec(meshes=(spec,)), mission.link_radius_m, Path(folder))
        MotionChecker(mission.chain, scene, mission.environment.clearance_margin_m).load_kernels()


def _compile_base_motion() -> None:
    from hyperik.dynamics.base_motion import path_motion, straight_path
    from hyperik.mission import load_mission

    mission = load_mission(MISSIONS / "truss_20dof_free.yaml")
    path = straight_path(np.zeros(mission.chain.dof), np.full(mission.chain.dof, 0.1))
    path_motion(mission.chain, mission.mass.bodies, path, np.linspace(0.0, 1.0, 5))
    path_motion(mission.chain, mission.mass.bodies, path, np.linspace(0.0, 1.0, 5), steps_per_piece=4)
