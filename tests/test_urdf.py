import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

from hyperik.cli.main import main
from hyperik.errors import InvalidInputError
from hyperik.kinematics.chain import Chain, forward_kinematics
from hyperik.kinematics.urdf import UrdfArm, joint_names, urdf_text
from hyperik.planning.trajectory_export import duration_msg, joint_trajectory, trajectory_json

yourdfpy = pytest.importorskip("yourdfpy", reason="yourdfpy (an independent URDF parser) is not installed")

MISSIONS = Path(__file__).resolve().parents[1] / "missions"


def load(path):
    robot = yourdfpy.URDF.load(str(path), load_meshes=False, build_collision_scene_graph=False)
    assert robot.validate()
    return robot


def rz(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


@pytest.mark.parametrize("dof", [12, 20, 22, 40])
def test_forward_kinematics_of_the_urdf_is_hyperiks(tmp_path, dof):
    link, limit_deg = 1.5 / (dof // 2), 80.0
    path = tmp_path / "arm.urdf"
    assert main(["export-urdf", "--dof", str(dof), "--link-length", repr(link), "--joint-limit-deg",
                 str(limit_deg), "-o", str(path)]) == 0
    robot = load(path)
    chain = Chain(dof, link, math.radians(limit_deg))
    assert robot.actuated_joint_names == [f"q{i}" for i in range(1, dof + 1)]
    rng = np.random.default_rng(dof)
    for q in rng.uniform(-chain.joint_limit_rad, chain.joint_limit_rad, (6, dof)):
        robot.update_cfg(q)
        pose = forward_kinematics(chain, q)
        T_base_tool = robot.get_transform("tool", "base")
        np.testing.assert_allclose(T_base_tool[:3, 3], pose.p_base_tip, rtol=0, atol=1e-9)
        np.testing.assert_allclose(T_base_tool[:3, 0], pose.k_base_tip, rtol=0, atol=1e-9)
        np.testing.assert_allclose(T_base_tool, pose.T_base_frame[-1], rtol=0, atol=1e-9)
        # Every link: link i is DH frame i-1 turned by q_i about its z axis.
        for i in (1, dof // 2, dof):
            expected = pose.T_base_frame[i - 1] @ rz(q[i - 1])
            np.testing.assert_allclose(robot.get_transform(f"link{i}", "base"), expected, rtol=0, atol=1e-9)


def test_limits_names_and_geometry(tmp_path):
    path = tmp_path / "arm.urdf"
    assert main(["export-urdf", "--dof", "12", "--link-length", "0.125", "--link-radius", "0.02",
                 "--joint-limit-deg", "75", "--max-velocity-deg-s", "12", "--effort-nm", "30", "-o", str(path)]) == 0
    robot = load(path)
    revolute = [j for j in robot.robot.joints if j.type == "revolute"]
    assert [j.name for j in revolute] == list(joint_names(12))
    for j in revolute:
        assert j.limit.lower == pytest.approx(-math.radians(75), abs=1e-15)
        assert j.limit.upper == pytest.approx(math.radians(75), abs=1e-15)
        assert j.limit.velocity == pytest.approx(math.radians(12), abs=1e-15)
        assert j.limit.effort == 30.0
        np.testing.assert_array_equal(j.axis, [0, 0, 1])
    fixed = [j for j in robot.robot.joints if j.type == "fixed"]
    assert [(j.parent, j.child) for j in fixed] == [("link12", "tool")]
    assert robot.base_link == "base"
    cylinders, spheres = [], []
    for lk in robot.robot.links:
        for tag in ("visuals", "collisions"):
            for g in getattr(lk, tag):
                if g.geometry.cylinder is not None:
                    cylinders.append((lk.name, tag, g.geometry.cylinder.radius, g.geometry.cylinder.length))
                if g.geometry.sphere is not None:
                    spheres.append((lk.name, tag, g.geometry.sphere.radius))
    # One cylinder per link of length L (even rows), one sphere per universal joint and one at the tool.
    assert sorted({c[0] for c in cylinders}) == sorted(f"link{i}" for i in range(2, 13, 2))
    assert all(c[2] == 0.02 and c[3] == 0.125 for c in cylinders) and len(cylinders) == 12
    assert sorted({s[0] for s in spheres}) == sorted([*(f"link{i}" for i in range(1, 12, 2)), "tool"])
    assert all(s[2] == 0.02 for s in spheres) and len(spheres) == 14
    # Each cylinder spans its link: from the link's origin to the next universal joint.
    q = np.radians(np.random.default_rng(0).uniform(-60, 60, 12))
    robot.update_cfg(q)
    pose = forward_kinematics(Chain(12, 0.125), q)
    lk = next(x for x in robot.robot.links if x.name == "link4")
    T_link_cyl = lk.visuals[0].origin
    T = robot.get_transform("link4", "base") @ T_link_cyl
    ends = [T @ np.array([0, 0, s * 0.0625, 1.0]) for s in (-1, 1)]
    np.testing.assert_allclose(ends[0][:3], pose.p_base_ujoint[1], atol=1e-12)
    np.testing.assert_allclose(ends[1][:3], pose.p_base_ujoint[2], atol=1e-12)


def test_export_from_a_mission(tmp_path, capsys):
    path = tmp_path / "truss.urdf"
    assert main(["export-urdf", str(MISSIONS / "truss_20dof.yaml"), "-o", str(path)]) == 0
    assert str(path) in capsys.readouterr().out
    robot = load(path)
    assert robot.robot.name == "truss-inspection-20dof"
    assert len(robot.actuated_joint_names) == 20
    j = robot.robot.joints[0]
    assert j.limit.upper == pytest.approx(math.pi / 2) and j.limit.velocity == pytest.approx(math.radians(10))
    cyl = next(g.geometry.cylinder for lk in robot.robot.links for g in lk.collisions if g.geometry.cylinder)
    assert cyl.radius == 0.0225 and cyl.length == 0.15


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--dof", "13", "--link-length", "0.1"], "--dof: must be even"),
        (["--dof", "12"], "--link-length"),
        (["--dof", "12", "--link-length", "-0.1"], "--link-length"),
        (["--dof", "12", "--link-length", "0.1", "--link-radius", "0.1"], "--link-radius"),
        (["--dof", "12", "--link-length", "0.1", "--link-radius", "0"], "--link-radius"),
        (["--dof", "12", "--link-length", "0.1", "--joint-limit-deg", "200"], "--joint-limit-deg: must lie in"),
        (["--dof", "12", "--link-length", "0.1", "--max-velocity-deg-s", "nan"], "--max-velocity-deg-s"),
        (["--dof", "12", "--link-length", "0.1", "--effort-nm", "-1"], "--effort-nm"),
        ([str(MISSIONS / "circle_12dof.yaml"), "--dof", "12"], "--dof"),
        (["no_such_mission.yaml"], "no_such_mission"),
    ],
)
def test_bad_input_exits_2_and_leaves_the_file(tmp_path, capsys, args, message):
    path = tmp_path / "arm.urdf"
    path.write_text("earlier")
    assert main(["export-urdf", *args, "-o", str(path)]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert path.read_text() == "earlier"
    assert [p.name for p in tmp_path.iterdir()] == ["arm.urdf"]


def test_urdf_arm_checks_its_fields():
    chain = Chain(12, 0.1)
    with pytest.raises(InvalidInputError, match="link_radius_m"):
        UrdfArm(chain, 0.1, 0.2)
    with pytest.raises(InvalidInputError, match="max_velocity_rad_s"):
        UrdfArm(chain, 0.01, float("inf"))
    with pytest.raises(InvalidInputError, match="name"):
        UrdfArm(chain, 0.01, 0.2, name=" ")
    assert '<robot name="a&amp;b">' in urdf_text(UrdfArm(chain, 0.01, 0.2, name="a&b"))


# ------------------------------------------------------------------------------------------ trajectory.json


def test_duration_msg_rounds_to_the_nanosecond():
    assert duration_msg(0.0) == {"sec": 0, "nanosec": 0}
    assert duration_msg(1.5) == {"sec": 1, "nanosec": 500_000_000}
    assert duration_msg(2.9999999999) == {"sec": 3, "nanosec": 0}
    assert duration_msg(12.02) == {"sec": 12, "nanosec": 20_000_000}


def test_joint_trajectory_checks_shapes():
    t = np.arange(3.0)
    q = np.zeros((3, 4))
    with pytest.raises(InvalidInputError, match="dq_rad_s"):
        joint_trajectory(t, q, np.zeros((2, 4)), q)
    with pytest.raises(InvalidInputError, match="t_s"):
        joint_trajectory(t[::-1], q, q, q)
    with pytest.raises(InvalidInputError, match="q_rad"):
        joint_trajectory(t, np.full((3, 4), np.nan), q, q)
    assert json.loads(trajectory_json(t, q, q, q))["joint_names"] == ["q1", "q2", "q3", "q4"]


def test_plan_writes_trajectory_json_matching_the_csv_and_the_urdf(tmp_path):
    out = tmp_path / "circle"
    mission = MISSIONS / "circle_12dof.yaml"
    assert main(["plan", str(mission), "--out", str(out), "--quiet", "--no-report"]) == 0
    msg = json.loads((out / "trajectory.json").read_text(encoding="utf-8"))
    with open(out / "trajectory.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    assert rows[0][-1] == "phase" and {r[-1] for r in rows[1:]} == {"mission"}
    head, table = rows[0][:-1], np.array([r[:-1] for r in rows[1:]], dtype=float)
    col = {name: i for i, name in enumerate(head)}
    n = 12
    assert msg["header"]["frame_id"] == "base" and msg["header"]["stamp"] == {"sec": 0, "nanosec": 0}
    urdf = tmp_path / "arm.urdf"
    assert main(["export-urdf", str(mission), "-o", str(urdf)]) == 0
    robot = load(urdf)
    assert msg["joint_names"] == robot.actuated_joint_names == [f"q{i}" for i in range(1, n + 1)]
    assert robot.base_link == msg["header"]["frame_id"]
    points = msg["points"]
    assert len(points) == len(table) > 100
    for key, prefix in (("positions", "q"), ("velocities", "dq"), ("accelerations", "ddq")):
        got = np.array([p[key] for p in points])
        want = table[:, [col[f"{prefix}{i}"] for i in range(1, n + 1)]]
        np.testing.assert_array_equal(got, want)  # the same doubles
    t = np.array([p["time_from_start"]["sec"] + 1e-9 * p["time_from_start"]["nanosec"] for p in points])
    np.testing.assert_allclose(t, table[:, col["t"]], rtol=0, atol=1e-9)
    assert all(0 <= p["time_from_start"]["nanosec"] < 1_000_000_000 for p in points)
    # The URDF driven by the trajectory's positions puts the tool where trajectory.csv says.
    for k in (0, len(points) // 2, len(points) - 1):
        robot.update_cfg(np.array(points[k]["positions"]))
        T = robot.get_transform("tool", "base")
        np.testing.assert_allclose(T[:3, 3], table[k, [col["ee_x"], col["ee_y"], col["ee_z"]]], atol=1e-9)
