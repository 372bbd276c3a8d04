"""The benchmark scripts run with their own folder first on sys.path: none may shadow an installed module."""

import importlib.util
import sys
from pathlib import Path

BENCHMARKS = Path(__file__).resolve().parent.parent / "benchmarks"
# Modules hyperik's dependencies import (numba imports ``coverage`` when it is installed): a benchmark script of
# such a name broke every benchmark that imports hyperik.
KNOWN_TOP_LEVEL = {"coverage", "numba", "numpy", "scipy", "trimesh", "fcl", "toppra", "yaml", "typer", "rich"}


def test_no_benchmark_script_shadows_an_installed_or_known_module():
    saved = list(sys.path)
    try:
        sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != BENCHMARKS]
        for script in BENCHMARKS.glob("*.py"):
            assert script.stem not in KNOWN_TOP_LEVEL, script.name
            spec = importlib.util.find_spec(script.stem)
            assert spec is None or spec.origin is None or Path(spec.origin).parent == BENCHMARKS, script.name
    finally:
        sys.path[:] = saved


def test_the_compiled_backbone_loads_with_the_benchmarks_folder_first(tmp_path):
    import subprocess

    code = (
        f"import sys; sys.path.insert(0, {str(BENCHMARKS)!r}); import numpy as np; "
        "from hyperik.kinematics.backbone import solve_coefficients; "
        "print(solve_coefficients(np.array([0.3, 0.6, 0.1]), 1.0).shape[0])"
    )
    out = subprocess.run([sys.executable, "-c", code], check=False, capture_output=True, text=True, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert int(out.stdout.strip()) >= 1


def _benchmark_module(name: str):
    """A module of benchmarks/ (imported with that folder on sys.path, as the scripts run)."""
    if str(BENCHMARKS) not in sys.path:
        sys.path.insert(0, str(BENCHMARKS))
    return importlib.import_module(name)


def test_clutter_missions_validate_and_their_known_solutions_are_clear(tmp_path):
    import json

    import numpy as np

    from hyperik.kinematics.chain import forward_kinematics
    from hyperik.mission import load_mission
    from hyperik.planning.motion_check import MotionChecker
    from hyperik.planning.nodes import check_configurations, scene_of

    cm = _benchmark_module("clutter_missions")
    for index in range(4):  # one mission of each class
        g = cm.generate(index)
        assert g.cls == cm.CLASSES[index] and 16 <= g.chain.dof <= 40 and 2 <= len(g.q_known_rad) <= 4
        path = cm.write(g, tmp_path)
        mission = load_mission(path)
        check_configurations(mission)  # the start, where there is one, clear
        scene = scene_of(mission)  # the file's scene, as hyperik reads it
        margin = mission.environment.clearance_margin_m
        nodes, motions = cm.known_clearances(g, scene)
        assert nodes.min() >= margin + cm.NODE_EXTRA_M
        assert motions.min() >= margin + cm.MOTION_EXTRA_M
        assert np.abs(g.q_known_rad).max() <= mission.chain.joint_limit_rad
        pose = forward_kinematics(mission.chain, g.q_known_rad)
        for k, node in enumerate(mission.nodes):
            assert np.abs(pose.p_base_tip[k] - node.target.p_base_tip).max() < 1e-12
            assert np.abs(pose.k_base_tip[k] - node.target.k_base_tip).max() < 1e-12
        known = json.loads((tmp_path / f"{g.name}.known.json").read_text())
        assert np.array_equal(np.array(known["q_known_rad"]), g.q_known_rad)
        if mission.start_q_rad is not None:
            start, motion = cm.start_clearances(g, scene)
            assert start >= margin + cm.NODE_EXTRA_M and motion >= margin + cm.MOTION_EXTRA_M
        c = [o.known_clearance_m for o in g.obstacles]
        assert min(c) >= margin + cm.NODE_EXTRA_M
        if g.cls == "tight":
            tight = [o for o in g.obstacles if o.role == "tight"]
            assert len(tight) == 3 and all(o.known_clearance_m <= margin + cm.TIGHT_EXTRA_M for o in tight)
        if g.cls == "blocked-segment":  # both default modal arms clear, the straight motion between them not
            defaults = np.array(cm.default_arms(mission.chain, [n.target for n in mission.nodes]))
            checker = MotionChecker(mission.chain, scene, margin)
            assert checker.clearance(defaults).min() >= margin + cm.DEFAULT_EXTRA_M
            segments = [defaults[i : i + 2] for i in range(len(defaults) - 1)]
            assert any(checker.first_blocked(s) is not None for s in segments)
        if g.cls == "blocked-node":  # the default modal arm of the blocked node is not clear
            node = int(g.notes[0].split(":")[0].split()[1])
            before = [n.target for n in mission.nodes[:node]]
            q_ref = cm.default_arms(mission.chain, before)[-1] if node else None
            arms = cm.modal_family(mission.chain, mission.nodes[node].target, q_ref)
            assert scene.clearance_batch(arms).max() < margin
    assert cm.generate(1).q_known_rad.tobytes() == cm.generate(1).q_known_rad.tobytes()  # the seed decides


def test_check_plan_measures_primitives_and_mesh_parts_as_the_collision_model_does():
    import numpy as np
    import trimesh

    from hyperik.clearance.collision import CollisionScene
    from hyperik.clearance.environment import EnvironmentSpec, Pose, PrimitiveSpec
    from hyperik.clearance.scene import scene_mesh

    check_plan = _benchmark_module("check_plan")
    entries = [
        {"kind": "box", "size_m": [0.4, 0.3, 0.02], "origin_m": [0.5, 0.1, 0.0], "rpy_deg": [10, -20, 30]},
        {"kind": "sphere", "radius_m": 0.1, "origin_m": [0.2, -0.4, 0.3]},
        {"kind": "cylinder", "radius_m": 0.12, "length_m": 0.5, "origin_m": [-0.3, 0.2, 0.1],
         "rpy_deg": [80, 5, -40]},
    ]
    specs = tuple(
        PrimitiveSpec(
            e["kind"], tuple(e["size_m"]) if "size_m" in e else None, e.get("radius_m"), e.get("length_m"),
            Pose(e["origin_m"], tuple(np.radians(e.get("rpy_deg", [0, 0, 0])))),
        )
        for e in entries
    )
    radius = 1e-4  # a thin link: its clearance is the distance of its axis less the radius
    scene = CollisionScene(EnvironmentSpec(primitives=specs), radius)
    prims = check_plan.Primitives(entries)
    mesh = check_plan.SceneMesh(scene_mesh(EnvironmentSpec(primitives=specs)))
    whole = scene_mesh(EnvironmentSpec(primitives=specs))
    rng = np.random.default_rng(3)
    for _ in range(40):
        p = rng.uniform(-0.6, 0.8, 3)
        link = np.array([p, p + 1e-9 * np.ones(3)])
        expected = scene.clearance(link) + radius
        assert abs(prims.distance(p[None]) - expected) < 1e-6
        # the tessellated parts: their facets lie inside the solids, by at most a few tenths of a millimetre
        _, d, _ = trimesh.proximity.closest_point(whole, p[None])
        inside = any(part.contains(p[None])[0] for part in mesh.parts)
        assert abs(mesh.distance(p[None]) - (-d[0] if inside else d[0])) < 1e-12
        assert -1e-9 <= mesh.distance(p[None]) - expected < 1e-3


def test_the_clutter_benchmark_runs_both_solvers_on_one_blas_thread(tmp_path):
    """benchmarks/clutter.py sets one BLAS thread before numpy loads (its workers inherit it): with its own BLAS
    threads the SLSQP peer took both cores at --jobs 1 and tripled its node times at --jobs 2.  An explicit
    setting in the environment wins."""
    import os
    import subprocess

    code = (
        f"import sys; sys.path.insert(0, {str(BENCHMARKS)!r}); import clutter, os, numpy; "
        "print(os.environ['OPENBLAS_NUM_THREADS'], os.environ['OMP_NUM_THREADS'])"
    )
    threads = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
    env = {k: v for k, v in os.environ.items() if k not in threads}
    for extra, expected in (({}, "1 1"), ({"OPENBLAS_NUM_THREADS": "2"}, "2 1")):
        out = subprocess.run([sys.executable, "-c", code], check=False, capture_output=True, text=True,
                             cwd=tmp_path, env=env | extra)
        assert out.returncode == 0, out.stderr
        assert out.stdout.split("\n")[-2] == expected


def test_check_plan_multiplies_out_the_urdf_as_hyperik_poses_the_arm(tmp_path):
    # its forward kinematics is the URDF's product, not yourdfpy's scene graph, whose cached transforms gave a
    # tool direction 6.1e-9 rad off on one row of a 32-DOF plan (clutter-037): a coiled 32-DOF arm here
    import numpy as np
    import yourdfpy

    from hyperik.cli.main import main
    from hyperik.kinematics.chain import Chain, forward_kinematics

    check_plan = _benchmark_module("check_plan")
    urdf = tmp_path / "arm.urdf"
    assert main(["export-urdf", "-o", str(urdf), "--dof", "32", "--link-length", "0.0753"]) == 0
    robot = yourdfpy.URDF.load(str(urdf), load_meshes=False, build_collision_scene_graph=False)
    chain_urdf = check_plan.urdf_chain(robot)
    chain = Chain(32, 0.0753, np.radians(90.0))
    rng = np.random.default_rng(7)
    for q in [np.full(32, np.radians(75.0)), *rng.uniform(-1.5, 1.5, (20, 32))]:
        frames = check_plan.link_frames(chain_urdf, q)
        fk = forward_kinematics(chain, q)
        np.testing.assert_allclose(frames["tool"][:3, 3], fk.p_base_tip, atol=1e-13)
        np.testing.assert_allclose(frames["tool"][:3, 0], fk.k_base_tip, atol=1e-13)
        np.testing.assert_allclose(check_plan.link_points(frames, 32), fk.p_base_points, atol=1e-13)
