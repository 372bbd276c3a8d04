import csv
import json
import os
import shutil
import stat
from pathlib import Path

import numpy as np
import pytest

from hyperik.cli.main import main
from hyperik.kinematics.chain import Chain, forward_kinematics
from hyperik.mission import MissionError, load_mission, load_mission_dict
from hyperik.planning.nodes import check_configurations
from hyperik.planning.output import write_plan
from hyperik.planning.plan import plan_mission

MISSIONS = Path(__file__).resolve().parent.parent / "missions"


def circle_dict(**overrides):
    d = {
        "name": "circle-test",
        "seed": 0,
        "manipulator": {"dof": 12, "link_length_m": 1 / 6, "link_radius_m": 0.02, "joint_limit_deg": 90,
                        "max_joint_velocity_deg_s": 10, "max_joint_acceleration_deg_s2": 20},
        "ik": {"rho_default": 1.7, "psi_default_deg": 0},
        "trajectory": {"kind": "circle", "center_m": [0.3, 0.3, 0.5], "radius_m": 0.15, "start_angle_deg": 0,
                       "sweep_deg": 90, "segments": 5, "duration_s": 10, "spacing": "cubic",
                       "direction": [0.483, -0.085, 0.872]},
        "timing": {"mode": "toppra", "sample_hz": 50},
    }
    for key, value in overrides.items():
        section, _, name = key.partition(".")
        if name:
            d[section][name] = value
        else:
            d[section] = value
    return d


def read_csv(path):
    """The numeric columns of a CSV file (the trajectory's phase column left out)."""
    lines = path.read_text().splitlines()
    header = lines[0].split(",")
    keep = [j for j, name in enumerate(header) if name != "phase"]
    rows = [ln.split(",") for ln in lines[1:]]
    data = np.array([[float(r[j]) if r[j] else np.nan for j in keep] for r in rows])
    return [header[j] for j in keep], data


def test_toppra_plan_is_exact_at_nodes_and_within_the_limits(tmp_path):
    mission = load_mission_dict(circle_dict(), str(tmp_path / "m.yaml"))
    plan = plan_mission(mission)
    assert plan.success, plan.reason
    out = write_plan(plan, tmp_path / "out", "name: circle-test\n", with_report=False)
    header, traj = read_csv(out / "trajectory.csv")
    n = 12
    assert header[: 1 + 3 * n] == ["t", *[f"q{i}" for i in range(1, n + 1)], *[f"dq{i}" for i in range(1, n + 1)],
                                   *[f"ddq{i}" for i in range(1, n + 1)]]
    t, q, dq = traj[:, 0], traj[:, 1 : n + 1], traj[:, n + 1 : 2 * n + 1]
    ee = traj[:, 3 * n + 1 : 3 * n + 7]
    pose = forward_kinematics(Chain(12, 1 / 6), q)
    np.testing.assert_allclose(pose.p_base_tip, ee[:, :3], atol=1e-12)
    np.testing.assert_allclose(pose.k_base_tip, ee[:, 3:], atol=1e-12)
    # a row at each node time, on the target
    with (out / "nodes.csv").open() as fh:
        nodes = list(csv.DictReader(fh))
    assert len(nodes) == 6
    for row in nodes:
        i = int(np.argmin(np.abs(t - float(row["t"]))))
        assert abs(t[i] - float(row["t"])) < 1e-12
        target = np.array([float(row[c]) for c in ("target_x", "target_y", "target_z")])
        assert np.linalg.norm(pose.p_base_tip[i] - target) < 1e-9
    # finite differences of the table stay within 1% of the limits
    vmax, amax = np.radians(10), np.radians(20)
    fd_v = np.diff(q, axis=0) / np.diff(t)[:, None]
    assert np.max(np.abs(fd_v)) <= 1.01 * vmax
    tm = 0.5 * (t[1:] + t[:-1])
    fd_a = np.diff(fd_v, axis=0) / np.diff(tm)[:, None]
    assert np.max(np.abs(fd_a)) <= 1.01 * amax
    assert np.max(np.abs(dq)) <= 1.01 * vmax
    summary = json.loads((out / "summary.json").read_text())
    assert summary["success"] is True and summary["timing_mode"] == "toppra"
    assert summary["max_velocity_ratio"] <= 1.01 and summary["max_acceleration_ratio"] <= 1.01
    assert summary["max_position_error_m"] <= 1e-9
    for key in ("mission", "dof", "link_length_m", "nodes", "duration_s", "min_clearance_m",
                "min_clearance_default_m", "max_direction_error_rad", "max_path_deviation_m", "seed", "version"):
        assert key in summary
    # how long it took is not the plan's result: it is in run_times.json alone
    assert "solve_time_s" not in summary and "stage_times_s" not in summary
    times = json.loads((out / "run_times.json").read_text())
    assert times["solve_time_s"] == pytest.approx(sum(times["node_solve_times_s"]))
    assert "solve_time_s" not in (out / "nodes.csv").read_text().splitlines()[0]


def test_schedule_mode_keeps_the_node_times_and_reports_broken_limits(tmp_path):
    fast = circle_dict(**{"trajectory.duration_s": 0.5, "timing": {"mode": "schedule", "sample_hz": 100}})
    mission = load_mission_dict(fast, str(tmp_path / "m.yaml"))
    plan = plan_mission(mission)
    assert plan.success
    node_t = plan.trajectory.t_s[plan.trajectory.node_rows]
    np.testing.assert_allclose(node_t, mission.times_s)
    assert plan.trajectory.max_velocity_ratio > 1.0  # 0.5 s for the quarter circle is far too fast


def test_path_deviation_limit_inserts_nodes_until_it_holds(tmp_path):
    free = load_mission_dict(circle_dict(), str(tmp_path / "a.yaml"))
    loose = plan_mission(free)
    limit = 0.25 * loose.max_path_deviation_m
    tight = load_mission_dict(
        circle_dict(**{"trajectory.max_path_deviation_m": limit}), str(tmp_path / "b.yaml")
    )
    plan = plan_mission(tight)
    assert plan.success, plan.reason
    assert plan.max_path_deviation_m <= limit
    assert sum(n.inserted for n in plan.nodes) >= 1
    for node in plan.nodes:
        assert node.result.success and node.result.position_error_m <= 1e-9


def test_failed_plan_never_touches_an_earlier_result(tmp_path, capsys):
    good = tmp_path / "good.yaml"
    shutil.copy(MISSIONS / "circle_12dof.yaml", good)
    out = tmp_path / "out"
    assert main(["plan", str(good), "--out", str(out), "--quiet", "--no-report"]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    bad = tmp_path / "bad.yaml"
    # valid, but no solution within 5 deg joints: the plan itself fails
    bad.write_text(good.read_text().replace("joint_limit_deg: 90", "joint_limit_deg: 5"))
    code = main(["plan", str(bad), "--out", str(out), "--quiet", "--no-report"])
    err = capsys.readouterr().err
    assert code == 1 and "plan failed" in err and "node" in err
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    failed = tmp_path / "out.failed"
    assert (failed / "failure.txt").exists() and (failed / "summary.json").exists()
    assert json.loads((failed / "summary.json").read_text())["success"] is False
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".out")]  # no temporary folders left


def test_a_node_inside_a_strut_is_refused_by_validate_and_plan_naming_the_node_and_the_strut(tmp_path, capsys):
    """Issue 22: ``validate`` called a mission valid whose node lies inside a strut, and ``plan`` failed after
    9 s with some 1,900 characters numbered by inserted nodes.  Now both refuse it at once (exit 2), naming
    the node's field, the strut and what to try; the plan's own node check says the same in one line."""
    import yaml

    data = yaml.safe_load((MISSIONS / "truss_20dof.yaml").read_text())
    data["trajectory"]["nodes"][1]["position_m"] = [0.85, -0.1, 0.1]  # inside the bay's corner post
    bad = tmp_path / "m.yaml"
    bad.write_text(yaml.safe_dump(data))
    for command in (["validate", str(bad)], ["plan", str(bad), "--out", str(tmp_path / "o")]):
        assert main(command) == 2
        err = capsys.readouterr().err
        assert f"{bad}: trajectory.nodes[1].position_m: node 1 (0.85, -0.1, 0.1 m): the tool point lies inside " \
               "truss strut 17" in err, err
        assert "try: move the target at least" in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()
    data["trajectory"]["nodes"][1]["position_m"] = [0.83, -0.1, 0.1]  # 10 mm from the post: within the margin
    with pytest.raises(MissionError, match=r"nodes\[1\].position_m: .*tool point is 10.0 mm from truss strut 17, "
                                           r"nearer than the link radius and the margin \(32.5 mm\).*at least 22.5 mm"):
        check_configurations(load_mission_dict(data, "m.yaml"))
    data["trajectory"]["nodes"][1]["position_m"] = [0.80, -0.1, 0.1]
    check_configurations(load_mission_dict(data, "m.yaml"))  # 40 mm from it: nothing to say


def test_validate_and_invalid_mission_exit_codes(tmp_path, capsys):
    assert main(["validate", str(MISSIONS / "truss_20dof.yaml")]) == 0
    assert "valid" in capsys.readouterr().out
    bad = tmp_path / "x.yaml"
    bad.write_text((MISSIONS / "circle_12dof.yaml").read_text().replace("dof: 12", "dof: 13"))
    assert main(["validate", str(bad)]) == 2
    err = capsys.readouterr().err
    assert str(bad) in err and "manipulator.dof" in err and "Traceback" not in err
    assert main(["plan", str(bad), "--out", str(tmp_path / "o")]) == 2
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("name", ["circle_12dof.yaml"])
def test_example_mission_plans(tmp_path, name):
    mission = load_mission(MISSIONS / name)
    plan = plan_mission(mission)
    assert plan.success, plan.reason
    assert all(n.result.position_error_m <= 1e-9 for n in plan.nodes)


def test_plan_folder_and_files_have_ordinary_permissions(tmp_path):
    # atomic writes go through mkdtemp/mkstemp, which create private (0700/0600) entries
    from hyperik.atomic import atomic_directory, atomic_write_text

    old = os.umask(0o022)
    try:
        with atomic_directory(tmp_path / "d") as tmp:
            (tmp / "a.txt").write_text("x")
        atomic_write_text(tmp_path / "f.txt", "y")
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "d").stat().st_mode) == 0o755
    assert stat.S_IMODE((tmp_path / "f.txt").stat().st_mode) == 0o644


def test_truss_plan_keeps_its_margin_and_agrees_with_an_independent_distance(tmp_path, truss_mission_plan):
    import trimesh
    from mesh_distance import mesh_distance_along_segment

    mission, plan = truss_mission_plan
    margin = mission.environment.clearance_margin_m
    assert plan.min_clearance_dense_m >= margin
    # with the default psi and rho the arm is not clear: the search is what keeps it off the truss
    assert min(n.default_clearance_m for n in plan.nodes) < margin
    assert all(n.clearance_m >= margin for n in plan.nodes)
    # the node stage splits into the plain IK solves and the clearance search
    st = plan.stage_times_s
    assert 0 < st["nodes_ik_s"] < st["nodes_s"]
    assert st["nodes_search_s"] == pytest.approx(st["nodes_s"] - st["nodes_ik_s"])
    assert all(0 < n.ik_time_s < n.solve_time_s for n in plan.nodes)
    out = write_plan(plan, tmp_path / "truss", (MISSIONS / "truss_20dof.yaml").read_text(), with_report=False)
    header, table = read_csv(out / "trajectory.csv")
    n, r = mission.chain.dof, mission.link_radius_m
    assert np.min(table[:, header.index("clearance_m")]) >= margin
    mesh = trimesh.load(out / "scene.stl")
    rows = np.unique(np.r_[np.linspace(0, len(table) - 1, 6).astype(int),
                           np.argmin(table[:, header.index("clearance_m")])])
    for i in rows:
        pts = forward_kinematics(mission.chain, table[i, 1 : n + 1]).p_base_points
        env = min(mesh_distance_along_segment(mesh, pts[j], pts[j + 1]) for j in range(len(pts) - 1)) - r
        u = np.linspace(0, 1, 301)[:, None]
        samples = [pts[j] + u * (pts[j + 1] - pts[j]) for j in range(len(pts) - 1)]  # every 0.5 mm
        self_ = min(
            float(np.min(np.linalg.norm(samples[a][:, None] - samples[b][None], axis=2))) - 2 * r
            for a in range(len(samples)) for b in range(a + 2, len(samples))
        )
        assert self_ >= 0.0  # non-adjacent links stay two radii apart
        assert abs(min(env, self_) - table[i, header.index("clearance_m")]) < 1e-3


def test_regression_failed_plan_with_more_nodes_than_its_last_trajectory_is_written(tmp_path):
    # A node insertion that failed left the plan with one node more than its last timed trajectory, and
    # writing nodes.csv crashed with an IndexError instead of reporting the failure.
    import dataclasses

    mission = load_mission_dict(circle_dict(), str(tmp_path / "m.yaml"))
    plan = plan_mission(mission)
    failed = dataclasses.replace(plan, nodes=plan.nodes + (plan.nodes[-1],), success=False, reason="test")
    out = write_plan(failed, tmp_path / "out", "name: x\n", with_report=False)
    assert out.name == "out.failed"
    with (out / "nodes.csv").open() as fh:
        assert len(list(csv.DictReader(fh))) == len(plan.nodes) + 1


def test_a_failed_search_is_planned_again_with_the_next_seeds(monkeypatch, truss_mission_plan):
    import dataclasses

    import hyperik.planning.plan as plan_module

    mission, planned = truss_mission_plan
    base = mission.optimize.seed
    real = plan_module._plan_once
    seeds, plans = [], []

    def first_seed_fails(m, progress, search_seed, base_start):  # (the first seed's plan, the truss's, failing)
        seeds.append(search_seed)
        if search_seed == base:
            return dataclasses.replace(planned, success=False, reason="made to fail"), None
        plans.append(real(m, progress, search_seed, base_start))
        return plans[-1]

    monkeypatch.setattr(plan_module, "_plan_once", first_seed_fails)
    plan = plan_module.plan_mission(mission)
    assert plan.success and seeds == [base, base + 1]
    assert plan.optimizer_seed == base + 1 and plan.optimizer_seeds_tried == (base, base + 1)
    # the retry is the plan of the next seed (its search seeded so: its nodes differ from the first seed's)
    assert plan.nodes is plans[0][0].nodes
    assert any(not np.array_equal(a.result.q_rad, b.result.q_rad) for a, b in zip(plan.nodes, planned.nodes))
    # without a search there is nothing to retry
    free = load_mission_dict(circle_dict(), "free.yaml")
    seeds.clear()
    assert plan_module.plan_mission(free).optimizer_seeds_tried == ()
    assert seeds == [None]


def test_truss_given_as_a_mesh_in_millimetres_plans_like_the_truss(tmp_path, truss_mission_plan):
    """The truss mission with its struts as an STL (closed cylinders and balls that overlap, in mm): the same
    least clearance as the analytic truss, within the tessellation; summary.json counts the triangles."""
    import yaml

    from hyperik.clearance.scene import truss_mesh

    data = yaml.safe_load((MISSIONS / "truss_20dof.yaml").read_text())
    analytic, reference = truss_mission_plan
    mesh = truss_mesh(analytic.environment.truss, sections=96, node_subdivisions=3)
    mesh.apply_scale(1000.0).export(tmp_path / "truss_mm.stl")
    del data["environment"]["truss"]
    data["environment"]["mesh"] = {"path": "truss_mm.stl", "unit": "mm"}
    (tmp_path / "mission.yaml").write_text(yaml.safe_dump(data))
    mission = load_mission(tmp_path / "mission.yaml")
    plan = plan_mission(mission)
    assert plan.success, plan.reason
    # a 96-gon's sides lie 0.54 um inside the circle: the mesh's clearance is at most that much larger
    assert abs(plan.min_clearance_dense_m - reference.min_clearance_dense_m) < 1e-3
    out = write_plan(plan, tmp_path / "out", (tmp_path / "mission.yaml").read_text(), with_report=False)
    record = json.loads((out / "summary.json").read_text())["meshes"]
    # the four longerons of two bays meet end to end at the middle nodes: their caps there (96 triangles
    # each, one each way round) cancel
    kept = len(mesh.faces) - 4 * 2 * 96
    assert record == [{"path": str((tmp_path / "truss_mm.stl").resolve()), "unit": "mm", "triangles": kept,
                       "file_triangles": len(mesh.faces), "closed": True, "warnings": []}]
