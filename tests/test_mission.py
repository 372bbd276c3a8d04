"""Mission files: the example missions, the circle expansion, and every validation rule with its message."""

from __future__ import annotations

import copy
import dataclasses
from pathlib import Path

import numpy as np
import pytest
import trimesh
import yaml

from hyperik.clearance.environment import EnvironmentSpec
from hyperik.errors import InvalidInputError
from hyperik.kinematics import IKParameters, solve
from hyperik.kinematics.chain import forward_kinematics
from hyperik.mission import Mission, MissionError, Node, load_mission, load_mission_dict
from hyperik.mission.model import circle_arc_angles, circle_positions

MISSIONS = Path(__file__).resolve().parent.parent / "missions"

BASE = {
    "name": "test",
    "manipulator": {"dof": 20, "link_length_m": 0.15, "link_radius_m": 0.0225},
    "trajectory": {
        "kind": "waypoints",
        "nodes": [
            {"t_s": 0, "position_m": [0.75, 0.20, 0.10], "direction": [0, 1, 1]},
            {"t_s": 5, "position_m": [0.70, 0.15, 0.10], "direction": [0, 1, 0]},
            {"t_s": 10, "position_m": [0.65, 0.25, 0.10], "direction": [0, 1, 0]},
        ],
    },
}

CIRCLE = {
    "kind": "circle",
    "center_m": [0.3, 0.3, 0.5],
    "radius_m": 0.15,
    "start_angle_deg": 0,
    "sweep_deg": 90,
    "segments": 5,
    "duration_s": 10,
    "spacing": "cubic",
    "direction": [0.483, -0.085, 0.872],
}


def write(tmp_path: Path, data: object, name: str = "m.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def problems(tmp_path: Path, data: dict) -> list[str]:
    """The error lines of a mission written to a file, each checked to start with the file's name."""
    path = write(tmp_path, data)
    with pytest.raises(MissionError) as info:
        load_mission(path)
    lines = str(info.value).splitlines()
    assert lines, "a MissionError must say something"
    for line in lines:
        assert line.startswith(f"{path}: "), line
    return [line[len(f"{path}: ") :] for line in lines]


def mutated(change) -> dict:
    data = copy.deepcopy(BASE)
    change(data)
    return data


# ------------------------------------------------------------------------------------------ example missions


@pytest.mark.parametrize(
    ("name", "dof", "link_m", "n_nodes"),
    [("circle_12dof", 12, 1 / 6, 6), ("truss_20dof", 20, 0.15, 4), ("thread_40dof", 40, 0.075, 5),
     ("servicing_24dof", 24, 0.125, 4)],
)
def test_example_missions_load(name, dof, link_m, n_nodes):
    m = load_mission(MISSIONS / f"{name}.yaml")
    assert isinstance(m, Mission)
    assert m.chain.dof == dof
    assert m.chain.link_length_m == pytest.approx(link_m)
    assert len(m.nodes) == n_nodes
    assert m.source_path == MISSIONS / f"{name}.yaml"
    assert np.isclose(m.max_joint_velocity_rad_s, np.radians(10))
    assert np.isclose(m.max_joint_acceleration_rad_s2, np.radians(20))
    for node in m.nodes:
        assert np.linalg.norm(node.k_tip) == pytest.approx(1.0, abs=1e-15)
        assert np.linalg.norm(node.p_tip) < m.chain.total_length_m


def test_thread_mission_is_inside_the_bounds_it_promises():
    m = load_mission(MISSIONS / "thread_40dof.yaml")
    assert m.environment is not None and m.environment.truss is not None
    assert m.environment.truss.bays == (3, 1, 1)
    assert m.link_radius_m == pytest.approx(0.015)
    reach = 0.85 * 20 * 0.075
    truss = m.environment.truss
    lo = np.array(truss.pose.origin_m)
    hi = lo + truss.bay_size_m * np.array(truss.bays)
    for node in m.nodes:
        assert np.linalg.norm(node.p_tip) < reach
        assert np.all(node.p_tip > lo) and np.all(node.p_tip < hi)
        assert max(abs(node.k_tip[0]), abs(node.k_tip[1])) > 0.7


def test_truss_mission_holds_the_papers_nodes():
    m = load_mission(MISSIONS / "truss_20dof.yaml")
    expected_p = [(0.75, 0.20, 0.10), (0.70, 0.15, 0.10), (0.65, 0.25, 0.10), (0.65, 0.35, 0.10)]
    expected_k = [(0, 2**-0.5, 2**-0.5), (0, 1, 0), (0, 1, 0), (0, 1, 0)]
    np.testing.assert_allclose([n.p_tip for n in m.nodes], expected_p, atol=1e-15)
    np.testing.assert_allclose([n.k_tip for n in m.nodes], expected_k, atol=1e-15)
    np.testing.assert_allclose(m.times_s, [0, 5, 10, 20])
    assert m.link_radius_m == pytest.approx(0.0225)
    truss = m.environment.truss
    # the paper's nodes sit inside the first bay; the base is outside the truss
    T_local_base = np.linalg.inv(truss.pose.T_base_local)
    a = truss.bay_size_m
    for n in m.nodes:
        p = (T_local_base @ np.r_[n.p_tip, 1.0])[:3]
        assert np.all(p > truss.strut_radius_m) and np.all(p < a - truss.strut_radius_m)
    base = T_local_base[:3, 3]
    assert np.any(base < 0) or np.any(base > a * np.array(truss.bays))
    assert m.optimize.enabled and m.optimize.variables == ("psi", "rho")


@pytest.mark.parametrize("name", ["circle_12dof", "truss_20dof", "thread_40dof", "servicing_24dof"])
def test_example_nodes_are_solved_by_the_ik(name):
    m = load_mission(MISSIONS / f"{name}.yaml")
    for i, node in enumerate(m.nodes):
        result = solve(m.chain, node.target, m.ik)
        assert result.success, f"node {i}: {result}"
        pose = forward_kinematics(m.chain, result.q_rad)
        np.testing.assert_allclose(pose.p_base_tip, node.p_tip, atol=1e-9)


# A clear joint solution of each node of missions/servicing_24dof.yaml (deg), as its comments promise: smooth
# bends of the arm whose forward kinematics, rounded to the file's millimetres and hundredths, were projected
# back onto the rounded targets.
SERVICING_KNOWN_DEG = [
    [8.570144177, 10.096411687, -5.170066503, -10.590141774, -10.442236692, -6.240396559, -6.319214448,
     -8.312246473, -5.052469221, -5.619735382, -4.599904962, -1.767455682, 0.477636055, -3.869995798,
     -3.934413959, 1.054560011, -0.084009409, -5.025017549, -7.00599793, -2.35640564, -4.799001708,
     -9.401772446, -11.525785741, -6.343969314],
    [8.096026733, 8.852163808, -6.331918703, -11.517433168, -11.86041153, -7.23067031, -7.149934683,
     -10.091849836, -6.905083457, -6.359001508, -5.385704109, -3.352695096, -0.521420599, -4.840781445,
     -5.191115805, 0.820280663, 0.446982127, -6.592115236, -8.81611462, -1.260836066, -3.465921864,
     -11.307610235, -13.347045736, -5.155443185],
    [5.674313218, 9.235418043, -5.812780511, -13.04342247, -12.619423396, -6.677327753, -6.795573828,
     -10.419382601, -7.196227231, -6.412398615, -6.001319695, -3.965650486, -1.623760002, -6.005351891,
     -6.724423659, -0.730039395, -1.29089656, -8.165849268, -10.038525464, -2.83274556, -4.523566361,
     -11.820984645, -12.933038033, -5.515590871],
    [10.080574263, 7.403940715, -7.064392058, -8.921091138, -9.139585055, -7.485814116, -7.339585348,
     -7.838410546, -5.665289843, -6.912391967, -6.624479487, -3.507067004, -2.178511882, -6.860705889,
     -7.831890078, -2.16401385, -3.449663544, -9.479973351, -11.478680364, -5.536889634, -7.600407628,
     -13.318491066, -14.4612685, -8.772373232],
]


def test_servicing_mission_has_the_clear_plan_its_comments_promise():
    from hyperik.planning.motion_check import MotionChecker
    from hyperik.planning.nodes import check_configurations, scene_of

    m = load_mission(MISSIONS / "servicing_24dof.yaml")
    check_configurations(m)  # the stowed start clear
    q = np.radians(np.array(SERVICING_KNOWN_DEG))
    pose = forward_kinematics(m.chain, q)
    for k, node in enumerate(m.nodes):
        assert np.linalg.norm(pose.p_base_tip[k] - node.p_tip) < 1e-9
        k = pose.k_base_tip[k]
        assert np.arctan2(np.linalg.norm(np.cross(k, node.k_tip)), k @ node.k_tip) < 1e-9
    margin = m.environment.clearance_margin_m
    checker = MotionChecker(m.chain, scene_of(m), margin)
    assert checker.clearance(q).min() >= margin + 0.012  # every node clear by the margin + 12 mm
    path = np.vstack([m.start_q_rad, q, m.end_q_rad])  # from the coil, through the nodes, back to it
    assert all(checker.least_clearance_m(path[i : i + 2]) >= margin + 0.012 for i in range(len(path) - 1))
    assert np.abs(q).max() < m.chain.joint_limit_rad
    names = {p.name for p in m.environment.primitives}
    assert m.environment.truss is not None
    assert {"tank", "antenna mast", "antenna dish", "solar panel"} <= names


# --------------------------------------------------------------------------------------------------- circle


def test_circle_nodes_lie_on_the_circle_with_cubic_spacing():
    m = load_mission(MISSIONS / "circle_12dof.yaml")
    p = np.array([n.p_tip for n in m.nodes])
    centre = np.array([0.3, 0.3, 0.5])
    np.testing.assert_allclose(np.linalg.norm(p[:, :2] - centre[:2], axis=1), 0.15, atol=1e-12)
    np.testing.assert_allclose(p[:, 2], 0.5, atol=1e-15)
    angle = np.degrees(np.arctan2(p[:, 0] - centre[0], p[:, 1] - centre[1]))  # x ~ sin a, y ~ cos a
    tau = np.arange(6) / 5
    np.testing.assert_allclose(angle, 90 * (3 * tau**2 - 2 * tau**3), atol=1e-9)
    np.testing.assert_allclose(angle, [0, 9.36, 31.68, 58.32, 80.64, 90], atol=1e-9)
    np.testing.assert_allclose(m.times_s, np.linspace(0, 10, 6))
    k = np.array([0.483, -0.085, 0.872])
    for node in m.nodes:
        np.testing.assert_allclose(node.k_tip, k / np.linalg.norm(k), atol=1e-15)
    assert m.environment is None and not m.optimize.enabled and m.trajectory_kind == "circle"


def test_circle_even_spacing_start_angle_and_directions():
    data = copy.deepcopy(BASE)
    dirs = [[1, 0, j] for j in range(5)]
    data["trajectory"] = dict(CIRCLE, spacing="even", segments=4, start_angle_deg=30, sweep_deg=-60)
    del data["trajectory"]["direction"]
    data["trajectory"]["directions"] = dirs
    m = load_mission_dict(data, "sweep.yaml")
    p = np.array([n.p_tip for n in m.nodes])
    angle = np.degrees(np.arctan2(p[:, 0] - 0.3, p[:, 1] - 0.3))
    np.testing.assert_allclose(angle, [30, 15, 0, -15, -30], atol=1e-9)
    for node, d in zip(m.nodes, dirs):
        np.testing.assert_allclose(node.k_tip, np.array(d) / np.linalg.norm(d))


def test_circle_functions_follow_eq_35():
    arc = circle_arc_angles(np.pi / 2, 4, "even")
    np.testing.assert_allclose(arc, np.pi / 2 * np.array([0, 0.25, 0.5, 0.75, 1]))
    cubic = circle_arc_angles(1.0, 2, "cubic")
    np.testing.assert_allclose(cubic, [0, 0.5, 1])
    pts = circle_positions(np.array([1.0, 2.0, 3.0]), 2.0, np.pi / 2, np.array([0.0, np.pi / 2]))
    np.testing.assert_allclose(pts, [[3.0, 2.0, 3.0], [1.0, 0.0, 3.0]], atol=1e-15)
    with pytest.raises(InvalidInputError, match="spacing"):
        circle_arc_angles(1.0, 2, "linear")


# ----------------------------------------------------------------------------------------- converted values


def test_directions_are_normalized_and_values_converted(tmp_path):
    data = mutated(
        lambda d: d.update(ik={"psi_deg": [10, 20, 30, 40], "rho": [1.5, 1.6, 1.8], "rho_target": 1.9})
    )
    data["trajectory"]["nodes"][1]["direction"] = [0, 3, 4]
    data["manipulator"]["joint_limit_deg"] = 120
    m = load_mission(write(tmp_path, data))
    np.testing.assert_allclose(m.nodes[1].k_tip, [0, 0.6, 0.8], atol=1e-15)
    np.testing.assert_allclose(m.nodes[0].k_tip, [0, 2**-0.5, 2**-0.5], atol=1e-15)
    assert m.chain.joint_limit_rad == pytest.approx(np.radians(120))
    np.testing.assert_allclose(m.ik.psi_rad, np.radians([10, 20, 30, 40]))
    assert m.ik.rho == (1.5, 1.6, 1.8) and m.ik.rho_target == 1.9
    assert m.environment is None and m.timing.mode == "toppra" and m.timing.sample_hz == 50


def test_defaults_of_ik_radius_and_optimize():
    data = copy.deepcopy(BASE)
    del data["manipulator"]["link_radius_m"]
    data["seed"] = 7
    data["ik"] = {"rho_default": 1.6, "psi_default_deg": 90}
    data["optimize"] = {}
    m = load_mission_dict(data, "mem")
    assert m.ik == IKParameters(psi_rad=np.pi / 2, rho_target=1.6, rho=1.6)
    assert m.link_radius_m == pytest.approx(0.15 * 0.15)
    assert m.optimize.enabled and m.optimize.seed == 7 and m.optimize.max_evaluations == 2000
    assert m.seed == 7 and m.source_path == Path("mem")


def test_environment_poses_in_radians_and_mesh_paths_relative_to_the_file(tmp_path):
    (tmp_path / "parts").mkdir()
    trimesh.creation.box(extents=(0.1, 0.2, 0.3)).export(tmp_path / "parts" / "box.stl")
    data = copy.deepcopy(BASE)
    data["environment"] = {
        "truss": {"bay_size_m": 0.5, "bays": [2, 1, 1], "rpy_deg": [0, 0, 90], "origin_m": [0.4, 0, 0]},
        "mesh": "parts/box.stl",
        "meshes": [{"path": "parts/box.stl", "rpy_deg": [90, 0, 0]}],
        "primitives": [
            {"kind": "box", "size_m": [0.1, 0.1, 0.1], "origin_m": [1, 0, 0], "name": "panel"},
            {"kind": "cylinder", "radius_m": 0.05, "length_m": 0.3, "rpy_deg": [0, 45, 0]},
            {"kind": "sphere", "radius_m": 0.1},
        ],
        "clearance_margin_m": 0,
    }
    m = load_mission(write(tmp_path, data))
    env = m.environment
    assert isinstance(env, EnvironmentSpec)
    assert env.truss.pose.rpy_rad == pytest.approx((0, 0, np.pi / 2))
    assert [spec.path for spec in env.meshes] == [(tmp_path / "parts" / "box.stl").resolve()] * 2
    assert env.meshes[1].pose.rpy_rad == pytest.approx((np.pi / 2, 0, 0))
    assert [p.kind for p in env.primitives] == ["box", "cylinder", "sphere"]
    assert env.primitives[0].name == "panel" and env.primitives[1].pose.rpy_rad[1] == pytest.approx(np.pi / 4)
    assert env.clearance_margin_m == 0


def test_model_is_frozen_and_checks_itself():
    m = load_mission_dict(copy.deepcopy(BASE), "mem")
    with pytest.raises(dataclasses.FrozenInstanceError):
        m.name = "other"
    with pytest.raises(ValueError):
        m.nodes[0].p_tip[0] = 1.0
    with pytest.raises(InvalidInputError, match="direction"):
        Node(0.0, np.zeros(3), np.zeros(3))
    with pytest.raises(InvalidInputError, match="increase strictly"):
        dataclasses.replace(m, nodes=(m.nodes[1], m.nodes[0]))


def test_sweep_changes_keys_in_memory():
    data = copy.deepcopy(BASE)
    results = []
    for dof in (20, 24):
        data["manipulator"]["dof"] = dof
        results.append(load_mission_dict(data, "sweep").chain.dof)
    assert results == [20, 24]


# ----------------------------------------------------------------------------------------- validation rules


@pytest.mark.parametrize(
    ("change", "expected"),
    [
        (
            lambda d: d.update(manipulater=d.pop("manipulator")),
            "manipulater: unknown key (did you mean 'manipulator'?)",
        ),
        (
            lambda d: d["manipulator"].update(link_lenght_m=d["manipulator"].pop("link_length_m")),
            "manipulator.link_lenght_m: unknown key (did you mean 'link_length_m'?)",
        ),
        (
            lambda d: d["trajectory"]["nodes"][2].update(directoin=[1, 0, 0]),
            "trajectory.nodes[2].directoin: unknown key (did you mean 'direction'?)",
        ),
        (
            lambda d: d.update(trajectory=dict(CIRCLE, segmnets=5)),
            "trajectory.segmnets: unknown key (did you mean 'segments'?)",
        ),
        (
            lambda d: d.update(environment={"meshes": [{"pth": "a.stl"}]}),
            "environment.meshes[0].pth: unknown key (did you mean 'path'?)",
        ),
        (lambda d: d.update(zzz=1), "zzz: unknown key; valid keys: name, description, seed, manipulator"),
    ],
)
def test_unknown_keys_suggest_the_nearest_name(tmp_path, change, expected):
    lines = problems(tmp_path, mutated(change))
    assert len(lines) == 1, lines  # the "missing" twin of a misspelt key is not reported again
    assert lines[0].startswith(expected)


RULES = [
    # manipulator
    (lambda d: d["manipulator"].update(dof=21), "manipulator.dof", "even whole number from 4 to 400"),
    (lambda d: d["manipulator"].update(dof=2), "manipulator.dof", "from 4 to 400"),
    (lambda d: d["manipulator"].update(dof=402), "manipulator.dof", "from 4 to 400"),
    (lambda d: d["manipulator"].update(dof=20.5), "manipulator.dof", "must be a whole number"),
    (lambda d: d["manipulator"].update(dof=True), "manipulator.dof", "must be a whole number"),
    (lambda d: d["manipulator"].pop("dof"), "manipulator.dof", "required key is missing"),
    (lambda d: d["manipulator"].update(link_length_m=0), "manipulator.link_length_m", "greater than 0"),
    (lambda d: d["manipulator"].update(link_length_m=float("inf")), "manipulator.link_length_m", "finite"),
    (
        lambda d: d["manipulator"].update(link_length_m="long"),
        "manipulator.link_length_m",
        "must be a number",
    ),
    (lambda d: d["manipulator"].update(link_radius_m=-0.01), "manipulator.link_radius_m", "greater than 0"),
    (lambda d: d["manipulator"].update(link_radius_m=0.2), "manipulator.link_radius_m", "smaller than"),
    (lambda d: d["manipulator"].update(joint_limit_deg=0), "manipulator.joint_limit_deg", "(0, 180]"),
    (lambda d: d["manipulator"].update(joint_limit_deg=181), "manipulator.joint_limit_deg", "(0, 180]"),
    (
        lambda d: d["manipulator"].update(max_joint_velocity_deg_s=0),
        "manipulator.max_joint_velocity_deg_s",
        "greater than 0",
    ),
    (
        lambda d: d["manipulator"].update(max_joint_acceleration_deg_s2=float("nan")),
        "manipulator.max_joint_acceleration_deg_s2",
        "finite",
    ),
    (lambda d: d.update(manipulator=[1, 2]), "manipulator", "must be a mapping"),
    # top level
    (lambda d: d.update(name=""), "name", "non-empty string"),
    (lambda d: d.update(seed=-1), "seed", "0 to 2**32 - 1"),
    (lambda d: d.pop("trajectory"), "trajectory", "required key is missing"),
    # ik
    (lambda d: d.update(ik={"rho_default": 1.3}), "ik.rho_default", "[sqrt 2, 2]"),
    (lambda d: d.update(ik={"rho_target": 2.5}), "ik.rho_target", "[sqrt 2, 2]"),
    (lambda d: d.update(ik={"rho": [1.5, 2.1, 1.6]}), "ik.rho[1]", "[sqrt 2, 2]"),
    (lambda d: d.update(ik={"rho": [1.5, 1.6]}), "ik.rho", "expected 3 values"),
    (lambda d: d.update(ik={"psi_deg": [0, 0]}), "ik.psi_deg", "expected 4 values"),
    (lambda d: d.update(ik={"psi_deg": 5}), "ik.psi_deg", "must be a list"),
    (lambda d: d.update(ik={"rho_adjust": "yes"}), "ik.rho_adjust", "true or false"),
    # nodes
    (
        lambda d: d["trajectory"]["nodes"][1].update(direction=[0, 0, 0]),
        "trajectory.nodes[1].direction",
        "non-zero 3-vector",
    ),
    (
        lambda d: d["trajectory"]["nodes"][1].update(direction=[0, 1]),
        "trajectory.nodes[1].direction",
        "non-zero 3-vector",
    ),
    (
        lambda d: d["trajectory"]["nodes"][0].update(position_m=[0.1, "a", 0]),
        "trajectory.nodes[0].position_m",
        "finite 3-vector",
    ),
    (
        lambda d: d["trajectory"]["nodes"][2].update(position_m=[0.1, float("nan"), 0]),
        "trajectory.nodes[2].position_m",
        "finite",
    ),
    (
        lambda d: d["trajectory"]["nodes"][2].update(position_m=[2.0, 0, 0]),
        "trajectory.nodes[2].position_m",
        "beyond the arm's length",
    ),
    (
        lambda d: d["trajectory"]["nodes"][0].update(t_s=1),
        "trajectory.nodes[0].t_s",
        "the first node must be at 0 s",
    ),
    (
        lambda d: d["trajectory"]["nodes"][2].update(t_s=5),
        "trajectory.nodes[2].t_s",
        "later than the previous node (5 s)",
    ),
    (
        lambda d: d["trajectory"]["nodes"][2].update(t_s=3),
        "trajectory.nodes[2].t_s",
        "later than the previous node",
    ),
    (lambda d: d["trajectory"]["nodes"][1].pop("t_s"), "trajectory.nodes[1].t_s", "required key is missing"),
    (
        lambda d: d["trajectory"].update(nodes=d["trajectory"]["nodes"][:1]),
        "trajectory.nodes",
        "at least 2 items",
    ),
    (
        lambda d: d["trajectory"].update(kind="spiral"),
        "trajectory.kind",
        "'waypoints', 'circle', got 'spiral'",
    ),
    (lambda d: d["trajectory"].pop("kind"), "trajectory.kind", "required key is missing"),
    (
        lambda d: d["trajectory"].update(max_path_deviation_m=0),
        "trajectory.max_path_deviation_m",
        "greater than 0",
    ),
    # circle
    (lambda d: d.update(trajectory=dict(CIRCLE, sweep_deg=0)), "trajectory.sweep_deg", "non-zero"),
    (lambda d: d.update(trajectory=dict(CIRCLE, sweep_deg=400)), "trajectory.sweep_deg", "at most 360"),
    (lambda d: d.update(trajectory=dict(CIRCLE, segments=0)), "trajectory.segments", ">= 1"),
    (lambda d: d.update(trajectory=dict(CIRCLE, radius_m=-1)), "trajectory.radius_m", "greater than 0"),
    (
        lambda d: d.update(trajectory=dict(CIRCLE, spacing="linear")),
        "trajectory.spacing",
        "'even' or 'cubic'",
    ),
    (
        lambda d: d.update(trajectory=dict(CIRCLE, directions=[[1, 0, 0]] * 6)),
        "trajectory.directions",
        "not both",
    ),
    (
        lambda d: d.update(trajectory={k: v for k, v in CIRCLE.items() if k != "direction"}),
        "trajectory.direction",
        "required key is missing",
    ),
    (
        lambda d: d.update(trajectory=dict(CIRCLE, direction=None, directions=[[1, 0, 0]] * 3)),
        "trajectory.directions",
        "expected 6 directions",
    ),
    (
        lambda d: d.update(trajectory=dict(CIRCLE, center_m=[3, 0, 0])),
        "trajectory.center_m",
        "beyond the arm's length",
    ),
    (lambda d: d.update(trajectory=dict(CIRCLE, duration_s=0)), "trajectory.duration_s", "greater than 0"),
    # environment
    (
        lambda d: d.update(environment={"truss": {"bays": [2, 0, 1]}}),
        "environment.truss.bays",
        "three whole numbers",
    ),
    (
        lambda d: d.update(environment={"truss": {"bay_size_m": 0.1, "strut_radius_m": 0.06}}),
        "environment.truss.strut_radius_m",
        "less than half of bay_size_m",
    ),
    (
        lambda d: d.update(environment={"truss": {"origin_m": [0, 0]}}),
        "environment.truss.origin_m",
        "3-vector",
    ),
    (
        lambda d: d.update(environment={"clearance_margin_m": -0.1}),
        "environment.clearance_margin_m",
        "0 or more",
    ),
    (
        lambda d: d.update(environment={"primitives": [{"kind": "cone"}]}),
        "environment.primitives[0].kind",
        "'box'",
    ),
    (
        lambda d: d.update(environment={"primitives": [{"kind": "box"}]}),
        "environment.primitives[0].size_m",
        "required",
    ),
    (
        lambda d: d.update(
            environment={"primitives": [{"kind": "sphere", "radius_m": 1, "size_m": [1, 1, 1]}]}
        ),
        "environment.primitives[0].size_m",
        "not used by a sphere",
    ),
    (
        lambda d: d.update(environment={"primitives": [{"kind": "cylinder", "radius_m": 0.1}]}),
        "environment.primitives[0].length_m",
        "required for a cylinder",
    ),
    (
        lambda d: d.update(environment={"primitives": [{"kind": "box", "size_m": [1, 0, 1]}]}),
        "environment.primitives[0].size_m",
        "greater than 0",
    ),
    (lambda d: d.update(environment={"mesh": "nothere.stl"}), "environment.mesh.path", "no such file"),
    (
        lambda d: d.update(environment={"meshes": [{"path": "nothere.obj"}]}),
        "environment.meshes[0].path",
        "no such file",
    ),
    # optimize and timing
    (lambda d: d.update(optimize={"variables": ["psi", "rhoo"]}), "optimize.variables[1]", "'psi' or 'rho'"),
    (lambda d: d.update(optimize={"variables": ["psi", "psi"]}), "optimize.variables", "twice"),
    (lambda d: d.update(optimize={"max_evaluations": 0}), "optimize.max_evaluations", ">= 1"),
    (lambda d: d.update(optimize={"method": "grid"}), "optimize.method", "'differential_evolution'"),
    (lambda d: d.update(timing={"mode": "fast"}), "timing.mode", "'toppra' or 'schedule'"),
    (lambda d: d.update(timing={"sample_hz": 0}), "timing.sample_hz", "greater than 0"),
]


@pytest.mark.parametrize(
    ("change", "path", "problem"), RULES, ids=[f"{i}-{r[1]}" for i, r in enumerate(RULES)]
)
def test_validation_rule_names_the_field_and_the_problem(tmp_path, change, path, problem):
    lines = problems(tmp_path, mutated(change))
    hits = [line for line in lines if line.startswith(f"{path}: ") and problem in line]
    assert hits, f"expected '{path}: ...{problem}...' in {lines}"


def test_valid_edge_values_are_accepted():
    data = copy.deepcopy(BASE)
    data["manipulator"].update(dof=400, joint_limit_deg=180, link_length_m="1e-2", link_radius_m=0.001)
    data["trajectory"]["nodes"] = [
        {"t_s": 0, "position_m": [0.5, 0, 0], "direction": [1, 0, 0]},
        {"t_s": 0.001, "position_m": ["5e-1", 0, 0.1], "direction": [1, 0, 0]},
    ]
    m = load_mission_dict(data, "edge")
    assert m.chain.dof == 400 and m.chain.joint_limit_rad == pytest.approx(np.pi)
    assert m.chain.link_length_m == 0.01  # YAML 1.1 reads 1e-2 as a string; it is accepted as the number
    assert m.nodes[1].p_tip[0] == 0.5


def test_several_problems_give_one_line_each(tmp_path):
    def change(d):
        d["manipulator"]["dof"] = 7
        d["manipulator"]["link_length_m"] = -1
        d["trajectory"]["nodes"][1]["direction"] = [0, 0, 0]
        d["timing"] = {"mode": "fast"}

    lines = problems(tmp_path, mutated(change))
    paths = [line.split(": ")[0] for line in lines]
    assert paths == [
        "manipulator.dof",
        "manipulator.link_length_m",
        "trajectory.nodes[1].direction",
        "timing.mode",
    ]


def test_error_message_has_the_documented_form():
    data = mutated(lambda d: d["trajectory"]["nodes"][1].update(direction=[0, 0, 0]))
    with pytest.raises(MissionError) as info:
        load_mission_dict(data, "missions/x.yaml")
    assert (
        str(info.value)
        == "missions/x.yaml: trajectory.nodes[1].direction: must be a non-zero 3-vector, got [0, 0, 0]"
    )
    assert isinstance(info.value, InvalidInputError)
    assert info.value.problems == (
        ("trajectory.nodes[1].direction", "must be a non-zero 3-vector, got [0, 0, 0]"),
    )


def test_mesh_unit_defaults_to_metres_and_must_be_known(tmp_path):
    trimesh.creation.box(extents=(100.0, 200.0, 300.0)).export(tmp_path / "box_mm.stl")
    data = copy.deepcopy(BASE)
    data["environment"] = {"meshes": ["box_mm.stl", {"path": "box_mm.stl", "unit": "mm"}, {"path": "box_mm.stl", "unit": "in"}]}
    m = load_mission(write(tmp_path, data))
    assert [spec.unit for spec in m.environment.meshes] == ["m", "mm", "in"]
    lines = problems(tmp_path, mutated(lambda d: d.update(environment={"mesh": {"path": "box_mm.stl", "unit": "cm"}})))
    assert lines == ["environment.mesh.unit: must be 'mm', 'm' or 'in', got 'cm'"]


def test_mesh_that_is_not_a_mesh_is_rejected(tmp_path):
    (tmp_path / "points.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\n")
    (tmp_path / "notes.xyz").write_text("nothing")
    lines = problems(tmp_path, mutated(lambda d: d.update(environment={"mesh": "points.obj"})))
    assert lines == [f"environment.mesh.path: {(tmp_path / 'points.obj').resolve()} contains no triangles"]
    lines = problems(tmp_path, mutated(lambda d: d.update(environment={"meshes": ["notes.xyz"]})))
    assert lines[0].startswith("environment.meshes[0].path: ") and "cannot be read as a mesh" in lines[0]


# ---------------------------------------------------------------------------------------- the file itself


def file_error(path: Path) -> str:
    with pytest.raises(MissionError) as info:
        load_mission(path)
    return str(info.value)


def test_yaml_syntax_error_names_the_line(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("name: x\nmanipulator:\n  dof: 20\n   link_length_m: 0.1\n")
    assert file_error(path).startswith(
        f"{path}: line 4, column 17: invalid YAML: mapping values are not allowed"
    )


def test_duplicate_key_is_an_error(tmp_path):
    path = tmp_path / "dup.yaml"
    path.write_text("name: x\nmanipulator:\n  dof: 20\n  dof: 22\n")
    assert (
        file_error(path)
        == f"{path}: line 4, column 3: invalid YAML: duplicate key 'dof' (first given on line 3)"
    )


@pytest.mark.parametrize("text", ["", "\n# only a comment\n"])
def test_empty_file(tmp_path, text):
    path = tmp_path / "empty.yaml"
    path.write_text(text)
    assert file_error(path).startswith(f"{path}: the file is empty")


def test_missing_file_and_directory(tmp_path):
    assert file_error(tmp_path / "nothere.yaml") == f"{tmp_path / 'nothere.yaml'}: no such file"
    assert file_error(tmp_path) == f"{tmp_path}: is a directory, not a mission file"


@pytest.mark.parametrize(("data", "kind"), [([1, 2], "a list"), ("just text", "a string"), (3, "a number")])
def test_top_level_must_be_a_mapping(tmp_path, data, kind):
    path = write(tmp_path, data)
    assert file_error(path) == f"{path}: the top level must be a mapping of keys, got {kind}"
    with pytest.raises(MissionError, match="top level"):
        load_mission_dict(data, "mem")
