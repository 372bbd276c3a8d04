"""Plans on a free-floating servicer, checked independently: pinocchio (a free-flyer root) for the momentum and
the base's attitude along the whole planned trajectory (the approach from the stowed arm, the mission, the
retreat), the inertial targets met by the tool where pinocchio puts the base, the clearance margin kept against
the truss in the inertial frame on dense samples of all three, and a very heavy base giving the fixed-base
plan."""

from __future__ import annotations

import copy
import csv
import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from hyperik.clearance.collision import CollisionScene
from hyperik.kinematics.chain import forward_kinematics
from hyperik.mission import load_mission_dict
from hyperik.planning import transfer
from hyperik.planning.free_floating import SETTLE_TOLERANCE
from hyperik.planning.plan import plan_mission
from hyperik.planning.trajectory import evaluate
from hyperik.report.plan_files import BASE_COLUMNS, INERTIAL_TOOL_COLUMNS, read_nodes

pytest.importorskip("pinocchio", reason="pinocchio (pin, a test dependency) is the independent check")
from pinocchio_model import configuration, free_flyer_model, pin, zero_momentum_twist

MISSIONS = Path(__file__).resolve().parent.parent / "missions"
FREE = MISSIONS / "truss_20dof_free.yaml"


def read_table(path: Path) -> tuple[list[str], np.ndarray]:
    with path.open() as fh:
        rows = list(csv.reader(fh))
    numbers = [j for j, name in enumerate(rows[0]) if name != "phase"]  # the last column is a word
    return [rows[0][j] for j in numbers], np.array([[row[j] for j in numbers] for row in rows[1:]], dtype=float)


@pytest.fixture(scope="module")
def free_plan(free_floating_plan):
    return free_floating_plan  # (conftest: planned once per test process)


def pinocchio_model_of(mission):
    mass = mission.mass
    return free_flyer_model(mission.chain, mission.link_radius_m, mass.base_mass_kg,
                            np.diag(mass.base_inertia_kgm2), mass.base_com_m, mass.link_mass_kg[0],
                            mass.payload_kg)


RK_STEPS_PER_PIECE = 4  # classical Runge-Kutta steps between two kinks of a trajectory
DENSE_SAMPLES = 4001  # the dense check's samples of the whole trajectory


def trajectory_kinks_s(traj) -> np.ndarray:
    """(K,) the times where the joint acceleration of ``traj`` may jump: its ends, the joins of its parts and
    each toppra gridpoint (between them the motion is smooth, and a Runge-Kutta step keeps its order)."""
    curve = traj.curve
    parts = list(zip(curve.curves, curve.shifts_s)) if hasattr(curve, "curves") else [(curve, 0.0)]
    kinks = [traj.t_s[0], traj.t_s[-1], *getattr(curve, "starts_s", ())]
    for part, shift in parts:
        kinks.extend(getattr(part, "t_grid", np.zeros(0)) + shift)
    return np.unique(np.clip(kinks, traj.t_s[0], traj.t_s[-1]))


def pinocchio_base_motion(mission, traj, times_s: np.ndarray):
    """The base's pose (position (K, 3), quaternion w x y z (K, 4)) at ``times_s`` (K,) along ``traj``,
    integrated in time from pinocchio's centroidal momentum map with zero momentum: classical Runge-Kutta steps,
    ``RK_STEPS_PER_PIECE`` between two kinks of the trajectory (:func:`trajectory_kinks_s`), the asked times
    among their ends, the joints at every stage evaluated at once."""
    model, data = pinocchio_model_of(mission)
    kinks = trajectory_kinks_s(traj)
    fine = (kinks[:-1, None] + np.diff(kinks)[:, None] * np.arange(RK_STEPS_PER_PIECE) / RK_STEPS_PER_PIECE).ravel()
    grid = np.unique(np.concatenate([fine, kinks[-1:], np.asarray(times_s, dtype=float)]))
    h = np.diff(grid)
    q, dq, _ = evaluate(traj, np.concatenate([grid[:-1], grid[:-1] + h / 2, grid[1:]]))
    (q0, qm, q1), (dq0, dqm, dq1) = np.split(q, 3), np.split(dq, 3)

    def rate(y, q, dq):
        quat = y[3:] / np.linalg.norm(y[3:])
        v = zero_momentum_twist(model, data, configuration(np.r_[y[:3], quat], q), dq)
        rot = pin.Quaternion(quat[0], quat[1], quat[2], quat[3]).toRotationMatrix()
        w, (qw, qx, qy, qz) = v[3:], quat
        dquat = 0.5 * np.array([-qx * w[0] - qy * w[1] - qz * w[2], qw * w[0] + qy * w[2] - qz * w[1],
                                qw * w[1] + qz * w[0] - qx * w[2], qw * w[2] + qx * w[1] - qy * w[0]])
        return np.r_[rot @ v[:3], dquat]

    y = np.array([0.0, 0, 0, 1, 0, 0, 0])
    poses = [y]
    for k, step in enumerate(h):
        k1 = rate(y, q0[k], dq0[k])
        k2 = rate(y + step / 2 * k1, qm[k], dqm[k])
        k3 = rate(y + step / 2 * k2, qm[k], dqm[k])
        k4 = rate(y + step * k3, q1[k], dq1[k])
        y = y + step / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        poses.append(y)
    poses = np.array(poses)[np.searchsorted(grid, times_s)]
    return poses[:, :3], poses[:, 3:] / np.linalg.norm(poses[:, 3:], axis=1, keepdims=True)


@pytest.fixture(scope="module")
def free_reference(free_plan):
    """pinocchio's base motion along the free plan's trajectory at its rows and ``DENSE_SAMPLES`` times spread
    over it, integrated once for the tests that use it: a function of those times."""
    mission, plan, _ = free_plan
    traj = plan.trajectory
    times = np.union1d(traj.t_s, np.linspace(traj.t_s[0], traj.t_s[-1], DENSE_SAMPLES))
    p, quat = pinocchio_base_motion(mission, traj, times)

    def at(t_s: np.ndarray):
        k = np.searchsorted(times, t_s)
        assert np.array_equal(times[k], t_s)  # (only the times integrated)
        return p[k], quat[k]

    return at


def attitude_gap_rad(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    sign = np.where(np.sum(a * b, axis=1) < 0, -1.0, 1.0)[:, None]
    return 4 * np.arcsin(np.minimum(np.linalg.norm(a - sign * b, axis=1) / 2, 1.0))


def test_the_plan_files_carry_the_base_and_the_inertial_tool(free_plan):
    mission, plan, out = free_plan
    header, table = read_table(out / "trajectory.csv")
    for name in BASE_COLUMNS + INERTIAL_TOOL_COLUMNS:
        assert name in header
    base = table[:, [header.index(c) for c in BASE_COLUMNS]]
    np.testing.assert_allclose(base[0], [0, 0, 0, 1, 0, 0, 0], atol=1e-15)  # the inertial frame: the base at t 0
    np.testing.assert_allclose(np.linalg.norm(base[:, 3:], axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(base, plan.base.poses, atol=1e-15)
    block = json.loads((out / "summary.json").read_text())["free_floating"]
    assert block["targets_frame"] == "inertial"
    assert block["max_base_attitude_drift_deg"] > 0.5  # a 400 kg servicer turns by degrees under this arm
    assert 0.005 < block["max_base_position_drift_m"] < 0.2
    assert block["max_linear_momentum_kg_m_s"] < 1e-12 and block["max_angular_momentum_kg_m2_s"] < 1e-12
    assert block["max_momentum_ratio"] < 1e-12
    assert block["max_target_position_error_m"] < 1e-6 and block["max_target_direction_error_rad"] < 1e-6
    assert block["integration_halving_change"] < 1e-9
    assert plan.success and plan.base.settle_rounds >= 1
    # the trajectory runs from the stowed arm at the inertial origin through the mission and back
    assert [p["phase"] for p in json.loads((out / "summary.json").read_text())["phases"]] == [
        "approach", "mission", "retreat"]
    np.testing.assert_allclose(table[0, 1:21], mission.start_q_rad, atol=1e-12)
    np.testing.assert_allclose(table[-1, 1:21], mission.end_q_rad, atol=1e-12)
    turns = block["max_base_turn_by_phase_deg"]
    assert set(turns) == {"approach", "mission", "retreat"}
    assert turns["approach"] > turns["mission"] > 0  # unfolding from the coil turns the base most


def test_nodes_csv_gives_the_inertial_targets_and_the_base_frame_ones_the_ik_solved(free_plan):
    """nodes.csv of an inertial mission on a floating base: the mission's targets in target_inertial_*, the
    re-targets in the drifted base frame in target_base_*; the tool meets the base-frame ones by forward
    kinematics of the node's joints and the inertial ones where the base is at the node's row."""
    mission, plan, out = free_plan
    with (out / "nodes.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    axes = ("x", "y", "z", "kx", "ky", "kz")
    assert not any(f"target_{a}" in rows[0] for a in axes)
    inertial = np.array([[float(r[f"target_inertial_{a}"]) for a in axes] for r in rows])
    base = np.array([[float(r[f"target_base_{a}"]) for a in axes] for r in rows])
    mission_rows = [i for i, r in enumerate(rows) if r["inserted"] == "false"]
    np.testing.assert_array_equal(inertial[mission_rows, :3], [n.p_tip for n in mission.nodes])
    np.testing.assert_allclose(inertial[mission_rows, 3:], [n.k_tip for n in mission.nodes], atol=1e-15)
    q = np.array([[float(r[f"q{i}"]) for i in range(1, 21)] for r in rows])
    fk = forward_kinematics(mission.chain, q)
    np.testing.assert_allclose(fk.p_base_tip, base[:, :3], atol=1e-9)
    np.testing.assert_allclose(fk.k_base_tip, base[:, 3:], atol=1e-9)
    pose_rows = plan.base.poses[plan.trajectory.node_rows]
    rot = np.array([pin.Quaternion(*p[3:]).toRotationMatrix() for p in pose_rows])
    np.testing.assert_allclose(np.einsum("kij,kj->ki", rot, base[:, :3]) + pose_rows[:, :3], inertial[:, :3],
                               atol=1e-7)
    assert np.max(np.abs(base[mission_rows, :3] - inertial[mission_rows, :3])) > 0.05  # the base has moved
    # the report reads both: the base-frame targets as the targets the IK solved, the inertial ones beside
    table = read_nodes(out / "nodes.csv", 20)
    np.testing.assert_array_equal(table.p_target, base[:, :3])
    np.testing.assert_array_equal(table.p_inertial_target, inertial[:, :3])


def test_pinocchio_finds_no_momentum_along_the_planned_trajectory(free_plan):
    """hyperik's base twist on every row, given to pinocchio with hyperik's base pose: the total linear and
    angular momentum stay below 1e-9 of the momentum of the arm's motion alone."""
    mission, _, out = free_plan
    header, table = read_table(out / "trajectory.csv")
    n = mission.chain.dof
    q, dq = table[:, 1 : n + 1], table[:, n + 1 : 2 * n + 1]
    poses = table[:, [header.index(c) for c in BASE_COLUMNS]]
    from hyperik.dynamics.momentum import base_twist

    twists = base_twist(mission.chain, mission.mass.bodies, q, dq)
    model, data = pinocchio_model_of(mission)
    worst = 0.0
    for pose, qi, dqi, twist in zip(poses, q, dq, twists, strict=True):
        x = configuration(pose, qi)
        if not np.any(dqi):
            continue
        h = pin.computeCentroidalMomentum(model, data, x, np.r_[twist, dqi])
        arm = pin.computeCentroidalMomentum(model, data, x, np.r_[np.zeros(6), dqi])
        worst = max(worst, np.linalg.norm(h.linear) / np.linalg.norm(arm.linear),
                    np.linalg.norm(h.angular) / np.linalg.norm(arm.angular))
    assert worst < 1e-9


def test_the_base_attitude_is_the_one_pinocchios_equations_give(free_plan, free_reference, truss_mission_plan):
    mission, plan, out = free_plan
    traj = plan.trajectory
    reference = free_reference
    p_ref, quat_ref = reference(traj.t_s)
    header, table = read_table(out / "trajectory.csv")
    poses = table[:, [header.index(c) for c in BASE_COLUMNS]]
    # within the library's own integration tolerance (HALVING_TOLERANCE, 1e-9; 3.8e-11 measured)
    assert np.max(attitude_gap_rad(poses[:, 3:], quat_ref)) < 1e-9
    assert np.max(np.linalg.norm(poses[:, :3] - p_ref, axis=1)) < 1e-9
    # the inertial targets: the tool, placed by hyperik's joints on pinocchio's base, meets every mission node
    fk = forward_kinematics(mission.chain, traj.q_rad[traj.node_rows])
    rot = np.array([pin.Quaternion(*qt).toRotationMatrix() for qt in quat_ref[traj.node_rows]])
    tip = np.einsum("kij,kj->ki", rot, fk.p_base_tip) + p_ref[traj.node_rows]
    k = np.einsum("kij,kj->ki", rot, fk.k_base_tip)
    mission_rows = [i for i, node in enumerate(plan.nodes) if not node.inserted]
    for i, node in zip(mission_rows, mission.nodes, strict=True):
        assert np.linalg.norm(tip[i] - node.p_tip) < SETTLE_TOLERANCE  # (1e-8; the plan: 1.3e-9 m)
        assert np.linalg.norm(np.cross(k[i], node.k_tip)) < SETTLE_TOLERANCE  # (the sine: arccos rounds 1 - 1e-16 to 1.5e-8)
    # ... which it would miss by centimetres with the base-frame joints of the fixed-base plan
    _, fixed = truss_mission_plan
    assert plan.base.max_position_m > 0.01
    assert np.max(np.abs(fixed.nodes[-1].result.q_rad - plan.nodes[-1].result.q_rad)) > 1e-3


def test_the_margin_holds_against_the_truss_in_the_inertial_frame_on_dense_samples(free_plan, free_reference):
    mission, plan, out = free_plan
    traj = plan.trajectory
    t = np.linspace(traj.t_s[0], traj.t_s[-1], DENSE_SAMPLES)
    q = evaluate(traj, t)[0]
    reference = free_reference
    p_ref, quat_ref = reference(t)
    rot = np.array([pin.Quaternion(*qt).toRotationMatrix() for qt in quat_ref])
    pts = np.einsum("kij,kmj->kmi", rot, forward_kinematics(mission.chain, q).p_base_points) + p_ref[:, None]
    scene = CollisionScene(mission.environment, mission.link_radius_m, FREE.parent)
    clearance = scene.clearance_batch(pts)
    margin = mission.environment.clearance_margin_m
    assert clearance.min() >= margin
    # measured in the base frame, as if the truss rode along with the base, the same arm would look different
    riding = scene.clearance_batch(forward_kinematics(mission.chain, q).p_base_points)
    assert np.max(np.abs(riding - clearance)) > 1e-3
    # and the plan's own clearance column is this one at its rows
    header, table = read_table(out / "trajectory.csv")
    p_rows, quat_rows = reference(table[:, 0])
    rot = np.array([pin.Quaternion(*qt).toRotationMatrix() for qt in quat_rows])
    n = mission.chain.dof
    pts = np.einsum("kij,kmj->kmi", rot, forward_kinematics(mission.chain, table[:, 1 : n + 1]).p_base_points)
    np.testing.assert_allclose(table[:, header.index("clearance_m")], scene.clearance_batch(pts + p_rows[:, None]),
                               rtol=0, atol=1e-7)


def test_a_transfer_is_checked_where_the_base_really_is(free_plan):
    """The plan's retreat, clear where the 1200 kg base really is, checked again as the retreat of a base a third
    as heavy, which drifts three times as far along it: the check integrates that drift and finds the arm in
    the truss, says so, and gives the scene of the drifting base to plan against again."""
    from hyperik.planning.floating_scene import DriftingScene
    from hyperik.planning.free_floating import FloatingBase

    mission, plan, _ = free_plan
    scene = CollisionScene(mission.environment, mission.link_radius_m, FREE.parent)
    same, checked, drifting = FloatingBase(mission, scene).transfer_checked("retreat", plan, plan.retreat, None)
    assert same is plan and checked.found
    np.testing.assert_allclose(checked.dense.clearance_m, plan.retreat.dense.clearance_m, rtol=0, atol=1e-8)
    light = load_mission_dict({**yaml.safe_load(FREE.read_text()), "base": {
        "free_floating": True, "mass_kg": 400, "inertia_kgm2": [96, 113.3, 113.3], "com_m": [-0.7, 0, 0]}},
        str(FREE))
    _, checked, drifting = FloatingBase(light, scene).transfer_checked("retreat", plan, plan.retreat, None)
    assert not checked.found and "where the base really is" in checked.reason
    assert checked.dense.clearance_m.min() < mission.environment.clearance_margin_m
    assert isinstance(drifting, DriftingScene) and len(drifting.poses) == checked.dense.t_s.size
    # the drifting scene measures the retreat's own arms where the lighter base put them
    arms = forward_kinematics(mission.chain, checked.dense.q_rad).p_base_points
    np.testing.assert_allclose(drifting.clearance_batch(arms), checked.dense.clearance_m, rtol=0, atol=1e-12)


def test_a_retreat_not_found_as_the_base_drifts_is_planned_again_seen_from_where_it_starts(free_plan):
    """Where no retreat is clear along its way against the drifting base, the base hands the planner the
    environment seen from where the retreat starts, the first of the attempts that each plan against the drift
    the check before measured; any other scene has no second try."""
    from hyperik.planning.floating_scene import FollowedScene, MovedScene
    from hyperik.planning.free_floating import FloatingBase

    mission, plan, _ = free_plan
    scene = CollisionScene(mission.environment, mission.link_radius_m, FREE.parent)
    base = FloatingBase(mission, scene)
    followed = base.transfer_scene("retreat", plan)
    assert isinstance(followed, FollowedScene)
    np.testing.assert_array_equal(followed.pose, plan.base.poses[np.flatnonzero(plan.row_phase == 1)[-1]])
    again = base.transfer_unfound("retreat", plan, followed)
    assert type(again) is MovedScene and again.scene is scene
    np.testing.assert_array_equal(again.pose, followed.pose)
    assert base.transfer_unfound("retreat", plan, again) is None


def test_the_approach_moved_untimed_ends_where_its_timed_path_leaves_the_base(free_plan):
    """The settling of the mission and the approach moves the approach's end untimed and measures where the
    base ends along the path its timing is given: the same pose, bit for bit, as along the timed approach;
    and the plan's approach ends where its mission starts, in joints and in the base's pose."""
    from hyperik.dynamics.base_motion import pose_change
    from hyperik.planning.free_floating import START_TOLERANCE, FloatingBase

    mission, plan, _ = free_plan
    scene = CollisionScene(mission.environment, mission.link_radius_m, FREE.parent)
    base = FloatingBase(mission, scene)
    approach = plan.approach
    untimed = approach.with_node_end(approach.waypoints_rad[-1])
    assert untimed.trajectory is None and untimed.dense is None
    np.testing.assert_array_equal(untimed.waypoints_rad, approach.waypoints_rad)
    np.testing.assert_array_equal(base._end_of(untimed), base._end_of(approach))
    moved = approach.with_node_end(approach.waypoints_rad[-1] + 0.01)
    assert pose_change(base._end_of(moved)[None], base._end_of(approach)[None]) > 1e-6  # the path matters
    np.testing.assert_array_equal(approach.waypoints_rad[-1], plan.nodes[0].result.q_rad)
    start = plan.base.poses[np.flatnonzero(plan.row_phase == plan.phases.index("mission"))[0]]
    assert pose_change(base._end_of(approach)[None], start[None]) < START_TOLERANCE


def heavy(mission_dict: dict, mass_kg: float, inertia_kgm2: float) -> dict:
    d = copy.deepcopy(mission_dict)
    d["base"].update(mass_kg=mass_kg, inertia_kgm2=[inertia_kgm2] * 3)
    return d


def test_a_base_of_a_million_kg_gives_the_fixed_base_plan(monkeypatch):
    """10^6 kg with the inertia of a station (1e8 kg m^2): with the targets in the base frame the plan is the
    fixed-base plan (the clearance search sees the truss moved by micrometres) and the base turns by less than
    1e-6 rad.  The approach and the mission are the fixed-base ones; the retreat, planned against the truss as
    seen from where the mission left the base (moved by 1e-7 m) and drifting with it, is found by the same
    planner, from the same node to the same stowed arm, and OMPL's shortening of it may come out otherwise.  (A
    retreat from a drifting base takes no second look: the fixed base's is planned without one here, as its
    approach, whose first look is short enough, is anyway.)"""
    data = yaml.safe_load(FREE.read_text())
    data["trajectory"]["targets_frame"] = "base"
    fixed_data = copy.deepcopy(data)
    fixed_data["base"]["free_floating"] = False
    station = plan_mission(load_mission_dict(heavy(data, 1e6, 1e8), str(FREE)))
    monkeypatch.setattr(transfer, "SECOND_LOOK_RATIO", np.inf)
    fixed = plan_mission(load_mission_dict(fixed_data, str(FREE)))
    assert fixed.success and station.success
    assert station.phases == fixed.phases == ("approach", "mission", "retreat")
    for phase in (0, 1):
        rows, fixed_rows = station.row_phase == phase, fixed.row_phase == phase
        np.testing.assert_array_equal(station.trajectory.t_s[rows], fixed.trajectory.t_s[fixed_rows])
        assert np.max(np.abs(station.trajectory.q_rad[rows] - fixed.trajectory.q_rad[fixed_rows])) < 1e-6
    assert station.retreat.planner == fixed.retreat.planner
    np.testing.assert_array_equal(station.retreat.waypoints_rad[[0, -1]], fixed.retreat.waypoints_rad[[0, -1]])
    assert station.base.max_attitude_rad < 1e-6
    assert station.base.max_position_m < 1e-4  # the arm's 32 kg move their centre ~0.8 m unfolding: 2.4e-5 m


def test_inertial_targets_approach_the_fixed_base_plan_as_the_base_grows():
    """Inertial targets in free space (no search): the base still shifts by (arm mass / base mass) times the
    arm's own shift, and the re-targeted joints leave the fixed-base plan by as much; a hundred times the mass,
    a hundredth of the difference, and within 1e-6 rad at 10^8 kg."""
    data = yaml.safe_load(FREE.read_text())
    for key in ("environment", "optimize"):
        data.pop(key)
    fixed_data = copy.deepcopy(data)
    fixed_data["base"]["free_floating"] = False
    fixed = plan_mission(load_mission_dict(fixed_data, str(FREE)))
    gaps = []
    for mass in (1e6, 1e8):
        plan = plan_mission(load_mission_dict(heavy(data, mass, 100.0 * mass), str(FREE)))
        assert plan.success and plan.base.max_target_error_m < 1e-6
        gaps.append(np.max(np.abs(np.array([n.result.q_rad for n in plan.nodes])
                                  - np.array([n.result.q_rad for n in fixed.nodes]))))
    assert gaps[1] < 1e-6 < gaps[0]
    assert 50 < gaps[0] / gaps[1] < 200


def test_the_report_draws_the_base_moving(free_plan):
    from PIL import Image

    from hyperik.report import read_plan
    from hyperik.report.animation import frame_rows, render_frames
    from hyperik.report.floating import BASE_MOTION, base_figures
    from hyperik.report.viewer import viewer_data

    mission, plan, out = free_plan
    assert "base_motion.png" in (out / "report.html").read_text()
    files = read_plan(out)
    # base_motion.png: what it draws is the plan's base, as pinocchio reads its poses (the rotation vector
    # of each quaternion, its angle; the position), against time; the file is that figure rendered
    fig = base_figures(files, None)[BASE_MOTION]()
    attitude, position = fig.axes[:2]
    t = plan.trajectory.t_s
    rotation = np.degrees([pin.log3(pin.Quaternion(*p[3:]).toRotationMatrix()) for p in plan.base.poses])
    expected = {"attitude": [*rotation.T, np.linalg.norm(rotation, axis=1)],
                "position": [*(1e3 * plan.base.poses[:, :3].T), 1e3 * np.linalg.norm(plan.base.poses[:, :3], axis=1)]}
    for ax, name in ((attitude, "attitude"), (position, "position")):
        lines = [ln for ln in ax.get_lines() if len(ln.get_xdata()) == t.size]
        assert len(lines) == 4, name
        for line, want in zip(lines, expected[name]):
            np.testing.assert_allclose(line.get_xdata(), t)
            np.testing.assert_allclose(line.get_ydata(), want, atol=1e-9, err_msg=name)
    drift_deg = json.loads((out / "summary.json").read_text())["free_floating"]["max_base_attitude_drift_deg"]
    drawn_deg = np.max(attitude.get_lines()[3].get_ydata())  # on the rows; the summary's between them too
    assert 0.99 * drift_deg <= drawn_deg <= drift_deg + 1e-9 and drift_deg > 0.5  # (it moves: 2.3 deg)
    with Image.open(out / "base_motion.png") as image:
        pixels = np.asarray(image.convert("RGB"))
    width_in, height_in = fig.get_size_inches()
    assert pixels.shape[1] / pixels.shape[0] == pytest.approx(width_in / height_in, rel=0.02)
    assert len(np.unique(pixels.reshape(-1, 3), axis=0)) > 20  # curves, not a blank page
    traj = files.trajectory
    np.testing.assert_allclose(traj.base_poses, plan.base.poses, atol=1e-15)
    data = viewer_data(files)
    rows = frame_rows(traj.t_s, 600)
    # the arm is drawn where it is in the inertial frame: forward kinematics moved by the base's pose
    fk = forward_kinematics(mission.chain, traj.q_rad[rows]).p_base_points
    T = np.array([np.r_[np.c_[pin.Quaternion(*p[3:]).toRotationMatrix(), p[:3]], [[0, 0, 0, 1]]]
                  for p in traj.base_poses[rows]])
    expected = np.einsum("kij,kmj->kmi", T[:, :3, :3], fk) + T[:, None, :3, 3]
    np.testing.assert_allclose(np.array(data["frames"]["points"]).reshape(expected.shape), expected, atol=1e-5)
    # the base's origin and axes move with it, and the nodes' targets are the mission's inertial ones
    base = np.array(data["frames"]["base"]).reshape(len(rows), 4, 3)
    np.testing.assert_allclose(base[:, 0], traj.base_poses[rows, :3], atol=1e-5)
    assert np.max(np.linalg.norm(base[:, 0] - base[0, 0], axis=1)) > 0.01  # (it ends near where it began)
    targets = np.array([n["target"] for n in data["nodes"]])
    np.testing.assert_allclose(targets, [n.p_tip for n in mission.nodes], atol=1e-5)
    # two animation frames differ where the base is drawn
    first, last = (np.asarray(im) for im in render_frames(files, np.array([0, traj.samples - 1])))
    assert first.shape == last.shape and np.any(first != last)
