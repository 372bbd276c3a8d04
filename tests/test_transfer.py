"""The approach and the retreat: the mission keys, the dense motion check, the sampling planner, the joined
trajectory, and whole plans that start and end stowed."""

import json
import threading
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import yaml

from hyperik.clearance.collision import CollisionScene
from hyperik.cli.main import main
from hyperik.errors import SolverError
from hyperik.kinematics.chain import Chain, forward_kinematics
from hyperik.mission import MissionError, load_mission, load_mission_dict
from hyperik.planning import sampling, transfer
from hyperik.planning.motion_check import (
    CHECK_STEP_RAD,
    MotionChecker,
    path_length_rad,
    path_samples,
    subdivided,
)
from hyperik.planning.output import write_plan
from hyperik.planning.plan import plan_mission
from hyperik.planning.sampling import SamplingSettings, connect, simplify, start_connect
from hyperik.planning.timing import time_parameterize
from hyperik.planning.trajectory import evaluate, join
from hyperik.planning.transfer import SECOND_LOOK_WAYS, dense_check, plan_transfer

MISSIONS = Path(__file__).resolve().parent.parent / "missions"
TRUSS = MISSIONS / "truss_20dof.yaml"
# The sampling planner's time limit in these tests: its attempts end by the work done, so a limit far above
# what they take (about 2 s of CPU) changes nothing found, and a loaded machine, or the other test worker,
# cannot make them run out of time.
RRT_LIMIT_S = 300


def truss_dict(**trajectory):
    d = yaml.safe_load(TRUSS.read_text())
    d["trajectory"].update(trajectory)
    return d


def write_mission(tmp_path, d, name="m.yaml"):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(d))
    return path


@pytest.fixture(scope="module")
def truss_plan(truss_mission_plan):
    return truss_mission_plan  # (conftest: planned once per test process)


@pytest.fixture(scope="module")
def truss_approach(truss_plan):
    """The truss mission's approach as a problem: its checker, the node's joints and the stowed arm's."""
    mission, plan = truss_plan
    scene = CollisionScene(mission.environment, mission.link_radius_m, TRUSS.parent)
    checker = MotionChecker(mission.chain, scene, mission.environment.clearance_margin_m)
    return checker, plan.nodes[0].result.q_rad, mission.start_q_rad


# ------------------------------------------------------------------------------------------------------------
# the mission keys


@pytest.mark.parametrize(
    "config, field, words",
    [
        ({"joints_deg": [0] * 19}, "trajectory.start.joints_deg", "expected 20 values"),
        ({"joints_deg": [0] * 19 + [91]}, "trajectory.start.joints_deg", "joint 20 is 91 deg"),
    ],
)
def test_start_with_the_wrong_count_or_beyond_the_limits_exits_2_naming_the_field(tmp_path, capsys, config,
                                                                                  field, words):
    path = write_mission(tmp_path, truss_dict(start=config))
    assert main(["plan", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert f"{path}: {field}: {words}" in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()


def test_end_start_without_a_start_is_refused():
    d = truss_dict(end="start")
    del d["trajectory"]["start"]
    with pytest.raises(MissionError, match=r"trajectory.end: 'start' needs trajectory.start"):
        load_mission_dict(d, "m.yaml", MISSIONS)


def test_start_and_end_in_collision_exit_2_naming_the_link_and_the_obstacle(tmp_path, capsys):
    # straight out along x, the arm runs through the truss' near face
    d = truss_dict(start={"joints_deg": [0] * 20}, end={"joints_deg": [0] * 19 + [10]})
    path = write_mission(tmp_path, d)
    for command in ("validate", "plan"):
        assert main([command, str(path)] + (["--out", str(tmp_path / "o")] if command == "plan" else [])) == 2
        err = capsys.readouterr().err
        for key in ("start", "end"):
            assert f"{path}: trajectory.{key}.joints_deg: the arm there is not clear by the margin of 10 mm" in err
        assert "link 3 against truss strut" in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()


def test_a_blocked_approach_exits_1_naming_it_and_keeps_an_earlier_result(tmp_path, capsys, monkeypatch):
    out = tmp_path / "o"
    out.mkdir()
    (out / "keep.txt").write_text("earlier")
    # the guided retreat gets the example arm out of the truss; here it stalls (as it does where the arm's way
    # out runs into its own base), and the sampling planner has far too little time: nothing is found, and the
    # plan says what blocks the way
    def stalls(*args, **kwargs):
        raise SolverError("the retreat stalls")

    monkeypatch.setattr(transfer, "retreat_path", stalls)
    path = write_mission(tmp_path, truss_dict(transfer_time_limit_s=0.001))
    assert main(["plan", str(path), "--out", str(out), "--no-report"]) == 1
    err = capsys.readouterr().err
    line = next(ln for ln in err.splitlines() if ln.startswith("hyperik: plan failed: ")).split(": ", 2)[2]
    assert len(line) <= 200 and line.startswith("the approach between trajectory.start and mission node 0: ")
    assert "the straight joint motion is blocked (link" in line and "against truss strut" in line
    assert line.endswith("; try: a longer trajectory.transfer_time_limit_s")
    whole = (tmp_path / "o.failed" / "failure.txt").read_text()
    assert whole.startswith(line) and "RRTConnect found no clear path in 0.001 s of CPU time (seed 0" in whole
    assert (out / "keep.txt").read_text() == "earlier"
    summary = json.loads((tmp_path / "o.failed" / "summary.json").read_text())
    assert summary["approach"]["found"] is False and len(summary["approach"]["blocked_joints_deg"]) == 20


# ------------------------------------------------------------------------------------------------------------
# the dense check


def test_path_samples_keep_every_joint_step_within_the_check_step():
    w = np.array([[0.0, 0.0, 0.0], [0.3, -0.1, 0.0], [0.3, 0.2, 1.0]])
    q, segment = path_samples(w)
    assert np.array_equal(q[0], w[0]) and np.array_equal(q[-1], w[-1])
    assert np.max(np.abs(np.diff(q, axis=0))) <= CHECK_STEP_RAD + 1e-15
    assert any(np.allclose(q, w[1], atol=0, rtol=0) for q in q)  # the vertices are samples
    assert segment[0] == 0 and segment[-1] == 1 and np.all(np.diff(segment) >= 0)
    assert path_length_rad(w) == pytest.approx(np.linalg.norm([0.3, -0.1, 0]) + np.linalg.norm([0, 0.3, 1.0]))


def test_first_blocked_finds_the_truss_strut_the_straight_arm_meets(truss_plan):
    mission, plan = truss_plan
    scene = CollisionScene(mission.environment, mission.link_radius_m, TRUSS.parent)
    checker = MotionChecker(mission.chain, scene, mission.environment.clearance_margin_m)
    q0 = plan.nodes[0].result.q_rad
    blocked = checker.first_blocked(np.array([q0, np.zeros(mission.chain.dof)]))
    assert blocked is not None and blocked.segment == 0
    assert blocked.clearance_m < 0.01 and "against truss strut" in blocked.why
    assert not checker.clear(blocked.q_rad)[0]
    over = q0.copy()
    over[4] = mission.chain.joint_limit_rad + 0.01
    assert "joint 5 at" in checker.describe(over) and not checker.clear(over)[0]


# ------------------------------------------------------------------------------------------------------------
# the sampling planner, on a 6-DOF arm that must swing past a box


def box_problem():
    from hyperik.clearance.environment import EnvironmentSpec, Pose, PrimitiveSpec

    chain = Chain(6, 0.2)
    box = PrimitiveSpec("box", size_m=(0.1, 0.6, 0.6), pose=Pose(origin_m=(0.45, 0.0, 0.0)))
    env = EnvironmentSpec(primitives=(box,), clearance_margin_m=0.01)
    checker = MotionChecker(chain, CollisionScene(env, 0.02), 0.01)
    q_a = np.radians([60.0, 0, 0, 0, 0, 0])
    q_b = np.radians([-60.0, 0, 0, 0, 0, 0])
    return checker, q_a, q_b


def test_rrtconnect_finds_a_clear_path_the_same_for_the_same_seed():
    checker, q_a, q_b = box_problem()
    assert checker.clear(np.array([q_a, q_b])).all()
    assert checker.first_blocked(np.array([q_a, q_b])) is not None  # the box is in the way
    one = connect(checker, q_a, q_b, SamplingSettings(time_limit_s=RRT_LIMIT_S, seed=3))
    two = connect(checker, q_a, q_b, SamplingSettings(time_limit_s=RRT_LIMIT_S, seed=3))
    assert one.found and np.array_equal(one.waypoints_rad, two.waypoints_rad)
    assert np.array_equal(one.waypoints_rad[0], q_a) and np.array_equal(one.waypoints_rad[-1], q_b)
    assert checker.first_blocked(one.waypoints_rad) is None
    short = simplify(checker, one.waypoints_rad, 3)
    assert checker.first_blocked(short) is None
    assert path_length_rad(short) <= path_length_rad(one.waypoints_rad) + 1e-12


def test_rrtconnect_restarts_with_the_next_seeds_and_records_the_one_that_found(monkeypatch):
    checker, q_a, q_b = box_problem()
    # attempts far too short to grow a tree around the box: the first ones fail, a later (longer) one finds it
    monkeypatch.setattr(sampling, "FIRST_ATTEMPT_CHECKS", 2)
    found = connect(checker, q_a, q_b, SamplingSettings(time_limit_s=RRT_LIMIT_S, seed=7))
    assert found.found and found.attempts > 1 and found.seed == 7 + found.attempts - 1
    assert checker.first_blocked(found.waypoints_rad) is None
    again = connect(checker, q_a, q_b, SamplingSettings(time_limit_s=RRT_LIMIT_S, seed=7))
    assert again.found and np.array_equal(again.waypoints_rad, found.waypoints_rad)  # the attempts end by work done, not by time
    # no time for a second attempt: one attempt, and it says so
    none = connect(checker, q_a, q_b, SamplingSettings(time_limit_s=1e-6, seed=7))
    assert not none.found and none.attempts == 1 and none.seed == 7


def test_the_time_limit_counts_the_planners_cpu_time_not_the_wait_of_a_busy_machine(monkeypatch):
    """A checker that waits 20 ms an edge (as a loaded machine makes it): the attempts end as they do without
    the wait, though their wall time passes the limit."""
    checker, q_a, q_b = box_problem()
    monkeypatch.setattr(sampling, "FIRST_ATTEMPT_CHECKS", 2)
    settings = SamplingSettings(time_limit_s=1.0, seed=7)
    quick = connect(checker, q_a, q_b, settings)
    edge_test = checker.edge_test

    def waiting(a, b):  # the planner's edge test, 20 ms slower
        test = edge_test(a, b)

        def slow() -> bool:
            time.sleep(0.02)
            return test()

        return slow

    monkeypatch.setattr(checker, "edge_test", waiting)
    t0 = time.perf_counter()
    slow = connect(checker, q_a, q_b, settings)
    assert time.perf_counter() - t0 > settings.time_limit_s  # the wait alone outlasts the limit
    assert quick.found and slow.found and (slow.attempts, slow.seed) == (quick.attempts, quick.seed)
    assert np.array_equal(slow.waypoints_rad, quick.waypoints_rad)


def test_a_clear_straight_motion_is_taken_as_it_is_and_a_retreat_runs_backwards():
    checker, q_a, _ = box_problem()
    q_c = np.radians([70.0, 10, 0, 0, 0, 0])
    t = plan_transfer(checker, "retreat", q_c, q_a, SamplingSettings())
    assert t.found and t.planner == "direct"
    assert np.array_equal(t.waypoints_rad, np.array([q_a, q_c]))


# ------------------------------------------------------------------------------------------------------------
# the joined trajectory


def test_join_keeps_each_part_and_its_nodes_in_one_timeline():
    v, a = np.full(2, 1.0), np.full(2, 2.0)
    first = time_parameterize(np.array([[0.0, 0.0], [0.5, 0.2]]), v, a, 20.0)
    main_ = time_parameterize(np.array([[0.5, 0.2], [0.6, 0.0], [0.2, -0.3]]), v, a, 20.0)
    last = time_parameterize(np.array([[0.2, -0.3], [0.0, 0.0]]), v, a, 20.0)
    traj, part = join([first, main_, last], 1)
    assert np.all(np.diff(traj.t_s) > 0)
    assert traj.duration_s == pytest.approx(first.duration_s + main_.duration_s + last.duration_s)
    assert np.array_equal(traj.q_rad[0], [0.0, 0.0]) and np.array_equal(traj.q_rad[-1], [0.0, 0.0])
    assert np.array_equal(traj.q_rad[traj.node_rows], [[0.5, 0.2], [0.6, 0.0], [0.2, -0.3]])
    assert traj.t_s[traj.node_rows[0]] == pytest.approx(first.duration_s)
    assert part[traj.node_rows[0]] == 1 and part[traj.node_rows[-1]] == 1
    assert part[0] == 0 and part[-1] == 2 and np.all(np.diff(part) >= 0)
    # the curve between the rows is each part's own, shifted in time
    t_mid = first.duration_s + 0.5 * main_.duration_s
    assert np.allclose(evaluate(traj, [t_mid])[0], evaluate(main_, [0.5 * main_.duration_s])[0], atol=1e-12)


def test_subdivided_keeps_the_path_and_bounds_the_step():
    w = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    v = subdivided(w, 0.1)
    assert path_length_rad(v) == pytest.approx(2.0)
    assert np.max(np.abs(np.diff(v, axis=0))) <= 0.1 + 1e-15
    assert np.array_equal(v[0], w[0]) and np.array_equal(v[-1], w[-1]) and any(np.array_equal(r, w[1]) for r in v)


# ------------------------------------------------------------------------------------------------------------
# whole plans that start and end stowed


def test_truss_plan_starts_and_ends_exactly_stowed_with_its_phases(truss_plan, tmp_path):
    mission, plan = truss_plan
    assert mission.start_q_rad is not None and np.array_equal(mission.end_q_rad, mission.start_q_rad)
    traj = plan.trajectory
    assert np.array_equal(traj.q_rad[0], mission.start_q_rad)
    assert np.array_equal(traj.q_rad[-1], mission.end_q_rad)
    assert plan.phases == ("approach", "mission", "retreat")
    # the mission's nodes are where they were, inside the mission phase
    assert np.array_equal(traj.q_rad[traj.node_rows], [n.result.q_rad for n in plan.nodes])
    assert np.all(plan.row_phase[traj.node_rows] == 1)
    out = write_plan(plan, tmp_path / "truss", TRUSS.read_text(), with_report=False)
    lines = (out / "trajectory.csv").read_text().splitlines()
    header = lines[0].split(",")
    first, last = lines[1].split(","), lines[-1].split(",")
    q_cols = [header.index(f"q{i}") for i in range(1, 21)]
    assert [float(first[j]) for j in q_cols] == list(mission.start_q_rad)
    assert [float(last[j]) for j in q_cols] == list(mission.end_q_rad)
    phases = [ln.rsplit(",", 1)[1] for ln in lines[1:]]
    assert phases[0] == "approach" and phases[-1] == "retreat" and "mission" in phases
    summary = json.loads((out / "summary.json").read_text())
    for name in ("approach", "retreat"):
        s = summary[name]
        assert s["found"] and s["planner"] in ("direct", "guided", "RRTConnect")
        # the seed of the attempt that found it: the mission's, or one of the second look's after it
        seeds = range(mission.seed, mission.seed + 1 + SECOND_LOOK_WAYS) if s["planner"] == "RRTConnect" else [mission.seed]
        assert s["seed"] in seeds
        assert s["duration_s"] > 0 and s["path_length_rad"] > 0
        assert "planning_time_s" not in s  # the machine's speed is not part of the result
    assert [p["phase"] for p in summary["phases"]] == ["approach", "mission", "retreat"]
    times = json.loads((out / "run_times.json").read_text())
    for name in ("approach", "retreat"):
        assert times["stage_times_s"][f"{name}_s"] > 0 and times["transfer_planning_s"][name] > 0
    # the whole plan's time counts its approach and retreat (it ended before them), which a fixed base plans
    # side by side
    assert times["planning_s"] >= max(times["stage_times_s"]["approach_s"], times["stage_times_s"]["retreat_s"])


def test_truss_approach_and_retreat_are_clear_on_dense_samples(truss_plan):
    mission, plan = truss_plan
    scene = CollisionScene(mission.environment, mission.link_radius_m, TRUSS.parent)
    checker = MotionChecker(mission.chain, scene, mission.environment.clearance_margin_m)
    for moved in (plan.approach, plan.retreat):
        traj = moved.trajectory
        # finer than the planner's own check: 0.05 deg per joint between samples
        t = np.linspace(traj.t_s[0], traj.t_s[-1], int(traj.duration_s * mission.max_joint_velocity_rad_s
                                                        / np.radians(0.05)) + 2)
        q = evaluate(traj, t)[0]
        assert np.max(np.abs(q)) <= mission.chain.joint_limit_rad
        assert checker.clearance(q).min() >= mission.environment.clearance_margin_m
        assert dense_check(checker, traj, mission.max_joint_velocity_rad_s).clear(checker).all()
        assert traj.max_velocity_ratio <= 1.0 + 1e-9 and traj.max_acceleration_ratio <= 1.0 + 1e-9
    # the approach starts stowed and ends at the first node, the retreat starts at the last and ends stowed
    # (mission.yaml's end: start), at rest at both ends; the tool is on the nodes' targets where it meets them
    for moved, (q_from, q_to) in ((plan.approach, (mission.start_q_rad, plan.nodes[0].result.q_rad)),
                                  (plan.retreat, (plan.nodes[-1].result.q_rad, mission.end_q_rad))):
        traj = moved.trajectory
        np.testing.assert_allclose(traj.q_rad[0], q_from, rtol=0, atol=1e-12)
        np.testing.assert_allclose(traj.q_rad[-1], q_to, rtol=0, atol=1e-12)
        assert np.abs(traj.dq_rad_s[[0, -1]]).max() < 1e-9
    np.testing.assert_array_equal(mission.end_q_rad, mission.start_q_rad)
    for node, row in ((plan.nodes[0], plan.approach.trajectory.q_rad[-1]),
                      (plan.nodes[-1], plan.retreat.trajectory.q_rad[0])):
        tip = forward_kinematics(mission.chain, row)
        np.testing.assert_allclose(tip.p_base_tip, node.target.p_base_tip, atol=1e-9)
        np.testing.assert_allclose(tip.k_base_tip, node.target.k_base_tip, atol=1e-9)
    assert plan.min_clearance_dense_m >= mission.environment.clearance_margin_m


def test_the_retreat_planned_beside_the_approach_is_the_one_planned_after_it(truss_plan, monkeypatch):
    """A fixed base plans the retreat in a forked child beside the approach: the same transfer, bit for bit,
    as planned in this process after the approach."""
    from hyperik import forked
    from hyperik.planning import phases
    from hyperik.planning.base import BaseStrategy

    mission, plan = truss_plan
    started = []
    start = forked.start

    def counted(work, with_threads=False):
        started.append(work.__name__)
        return start(work, with_threads)

    monkeypatch.setattr(phases.forked, "start", counted)
    assert forked.can_fork()  # (no other thread: the child is forked)
    beside = plan_mission(mission)
    assert started.count("retreat") == 1  # (the sampling planner's children are the others)
    monkeypatch.setattr(BaseStrategy, "transfers_apart", False)
    after = plan_mission(mission)
    assert started.count("retreat") == 1  # none the second time
    for one in (beside, after):
        assert np.array_equal(one.retreat.waypoints_rad, plan.retreat.waypoints_rad)
        assert np.array_equal(one.trajectory.q_rad, plan.trajectory.q_rad)
        assert np.array_equal(one.trajectory.t_s, plan.trajectory.t_s)
        assert one.min_clearance_dense_m == plan.min_clearance_dense_m


def test_a_second_plan_in_the_same_process_is_the_same(truss_plan):
    # OMPL's generator takes a seed only before its first use in a process: without the forked calls a plan
    # after others (here: after the sampling tests above and the fixture's plan) drew other random numbers
    mission, plan = truss_plan
    connect(*box_problem(), SamplingSettings(time_limit_s=RRT_LIMIT_S, seed=11))  # OMPL used once more meanwhile
    stop = threading.Event()
    other = threading.Thread(target=stop.wait)  # another thread running, as in a Dask worker
    other.start()
    try:
        again = plan_mission(mission)
    finally:
        stop.set()
        other.join()
    assert np.array_equal(again.trajectory.q_rad, plan.trajectory.q_rad)
    assert np.array_equal(again.trajectory.t_s, plan.trajectory.t_s)


def test_a_transfer_keeps_the_shorter_of_the_guided_and_the_sampled_way(truss_approach):
    checker, q_node, q_out = truss_approach
    settings = SamplingSettings(time_limit_s=30, seed=4)
    t = plan_transfer(checker, "approach", q_out, q_node, settings)
    # both ways, as the planner finds and shortens them (a shortened way kept where clear and shorter)
    def shortened(path, seed, verified=False):
        return transfer._kept(checker, path, simplify(checker, path, seed), verified)

    guided = shortened(transfer._guided(checker, q_node, q_out), settings.seed, True)
    sampled = connect(checker, q_out, q_node, settings, max_attempts=1, first_checks=transfer.SECOND_WAY_CHECKS)
    assert sampled.attempts == 1 and sampled.checks <= transfer.SECOND_WAY_CHECKS + 2000  # one short attempt
    lengths = {("guided", settings.seed): path_length_rad(guided)}
    if sampled.found:
        way = shortened(sampled.waypoints_rad[::-1].copy(), sampled.seed)
        lengths[("RRTConnect", sampled.seed)] = path_length_rad(way)
    # where the shortest is long against the straight motion, the second look's short attempts, each shortened
    # in its own child, are among the ways
    best = min(lengths.values())
    looked = best > transfer.SECOND_LOOK_RATIO * np.linalg.norm(q_out - q_node)
    for k in range(transfer.SECOND_LOOK_WAYS if looked else 0):
        more = start_connect(checker, q_out, q_node, replace(settings, seed=settings.seed + 1 + k), max_attempts=1,
                             first_checks=transfer.SECOND_WAY_CHECKS,
                             shorten_give_up_rad=transfer.SECOND_LOOK_GIVE_UP * best).result()
        if more.found:
            way = transfer._kept(checker, more.waypoints_rad[::-1].copy(), more.shortened_rad[::-1].copy(), False)
            lengths[("RRTConnect", more.seed)] = path_length_rad(way)
    assert t.found and (t.planner, t.seed) == min(lengths, key=lengths.get)
    assert t.path_length_rad == pytest.approx(min(lengths.values()), abs=1e-12)
    assert checker.first_blocked(t.waypoints_rad) is None
    assert np.array_equal(t.waypoints_rad[0], q_out) and np.array_equal(t.waypoints_rad[-1], q_node)


def test_a_long_first_look_takes_a_second_and_keeps_its_shorter_way(truss_approach, monkeypatch):
    # the truss approach with seed 4: the first look's shortest way is 1.51 times the straight joint motion
    checker, q_node, q_out = truss_approach
    settings = SamplingSettings(time_limit_s=30, seed=4)
    looked = plan_transfer(checker, "approach", q_out, q_node, settings)
    ratio = transfer.SECOND_LOOK_RATIO
    monkeypatch.setattr(transfer, "SECOND_LOOK_RATIO", np.inf)  # no second look
    first = plan_transfer(checker, "approach", q_out, q_node, settings)
    straight = np.linalg.norm(q_out - q_node)
    assert first.seed == settings.seed and first.path_length_rad > ratio * straight
    assert looked.seed in range(settings.seed + 1, settings.seed + 1 + transfer.SECOND_LOOK_WAYS)
    assert looked.path_length_rad < first.path_length_rad
    assert checker.first_blocked(looked.waypoints_rad) is None
    # a first look short enough takes none: its way is kept as it is
    monkeypatch.setattr(transfer, "SECOND_LOOK_RATIO", first.path_length_rad / straight)
    again = plan_transfer(checker, "approach", q_out, q_node, settings)
    assert again.seed == first.seed and np.array_equal(again.waypoints_rad, first.waypoints_rad)


def test_a_way_simplified_in_its_own_child_stops_after_the_first_round_where_longer_than_asked(truss_approach):
    checker, q_node, q_out = truss_approach
    settings = SamplingSettings(time_limit_s=30, seed=3)
    ways = [start_connect(checker, q_out, q_node, settings, max_attempts=1, first_checks=transfer.SECOND_WAY_CHECKS,
                          shorten_give_up_rad=give_up).result() for give_up in (np.inf, 0.0)]
    full, first = ways
    assert full.found and np.array_equal(full.waypoints_rad, first.waypoints_rad)  # the same way found
    # simplify's rounds shorten it further than its first simplifyMax alone
    assert path_length_rad(full.shortened_rad) < path_length_rad(first.shortened_rad) < path_length_rad(full.waypoints_rad)
    for way in ways:
        assert np.array_equal(way.shortened_rad[[0, -1]], full.waypoints_rad[[0, -1]])
        assert checker.first_blocked(way.shortened_rad) is None
    # without shorten_give_up_rad, nothing is simplified
    plain = start_connect(checker, q_out, q_node, settings, max_attempts=1, first_checks=transfer.SECOND_WAY_CHECKS)
    assert plain.result().shortened_rad is None


def test_seeds_0_and_1_draw_different_paths():
    # OMPL takes a seed of 0 as 1: hyperik's seeds are OMPL's plus one, so that these two differ
    checker, q_a, q_b = box_problem()
    paths = [connect(checker, q_a, q_b, SamplingSettings(time_limit_s=20, seed=s)).waypoints_rad for s in (0, 1)]
    assert not (paths[0].shape == paths[1].shape and np.array_equal(paths[0], paths[1]))


def test_a_users_mission_among_primitives_plans_its_transfers_clear(tmp_path):
    # tests/missions/clutter_24dof.yaml: a plate, a ball and a post (box, sphere, cylinder), stowed start and end
    path = Path(__file__).resolve().parent / "missions" / "clutter_24dof.yaml"
    mission = load_mission(path)
    plan = plan_mission(mission)
    assert plan.success, plan.reason
    assert plan.phases == ("approach", "mission", "retreat")
    traj = plan.trajectory
    assert np.array_equal(traj.q_rad[0], mission.start_q_rad) and np.array_equal(traj.q_rad[-1], mission.start_q_rad)
    scene = CollisionScene(mission.environment, mission.link_radius_m, path.parent)
    checker = MotionChecker(mission.chain, scene, mission.environment.clearance_margin_m)
    for moved in (plan.approach, plan.retreat):
        assert moved.planner in ("guided", "RRTConnect")
        t = np.linspace(moved.trajectory.t_s[0], moved.trajectory.t_s[-1], 4000)
        assert checker.clearance(evaluate(moved.trajectory, t)[0]).min() >= mission.environment.clearance_margin_m
    assert plan.min_clearance_dense_m >= mission.environment.clearance_margin_m
