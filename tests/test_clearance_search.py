"""The clearance search: its batched modal steps against the library's, the search at one node (collision
escape, exactness, determinism, continuity, other backbones), the truss mission's four nodes, and the thread
mission (slack backbones, the seed nearest the previous arm, the whole plan)."""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from conftest import PAPER_TRUSS_NODES

from hyperik.clearance.collision import CollisionScene
from hyperik.clearance.environment import EnvironmentSpec, Pose, PrimitiveSpec
from hyperik.clearance.search import PENALTY_M, BackboneTrials, SearchSettings, slack_backbones, solve_node
from hyperik.errors import InvalidInputError
from hyperik.kinematics.arm_angles import place_arm_joint
from hyperik.kinematics.chain import Chain, forward_kinematics
from hyperik.kinematics.crossing import first_crossing_below
from hyperik.kinematics.joint_angles import joint_angles_from_points
from hyperik.kinematics.modal import build_backbones, default_curve_length
from hyperik.kinematics.modal_batch import first_crossings_below, joint_angles_batch, place_arm_joints
from hyperik.kinematics import IKParameters, Target, solve, solve_on_backbone, solve_with
from hyperik.mission import OptimizeSettings, load_mission
from hyperik.planning.plan import plan_mission

LINK_RADIUS_M = 0.0225
TRUSS_MISSION = Path(__file__).resolve().parents[1] / "missions" / "truss_20dof.yaml"
T2 = Target(np.array([0.70, 0.15, 0.10]), np.array([0.0, 1.0, 0.0]))


def scene_of(*primitives: PrimitiveSpec) -> CollisionScene:
    return CollisionScene(EnvironmentSpec(primitives=primitives), LINK_RADIUS_M)


def bar_across_link(points: np.ndarray, link: int) -> PrimitiveSpec:
    """A 30 mm square bar, 0.3 m long along z, through the middle of ``link`` (0-based) of an arm."""
    mid = 0.5 * (points[link] + points[link + 1])
    return PrimitiveSpec(kind="box", size_m=(0.03, 0.03, 0.3), pose=Pose(origin_m=tuple(mid)), name="bar")


def assert_exact(chain: Chain, target: Target, q: np.ndarray) -> None:
    pose = forward_kinematics(chain, q)
    assert np.linalg.norm(pose.p_base_tip - target.p_base_tip) <= 1e-9
    k = pose.k_base_tip
    assert np.arctan2(np.linalg.norm(np.cross(k, target.k_base_tip)), k @ target.k_base_tip) <= 1e-9
    assert np.max(np.abs(q)) <= chain.joint_limit_rad


# ------------------------------------------------------------------------------------------------------------
# the batched steps are the library's steps


def test_batched_crossings_equal_the_library_crossings():
    rng = np.random.default_rng(3)
    t = np.linspace(0.0, 1.0, 257)
    curve = np.column_stack([np.sin(3 * t), t, 0.3 * np.cos(5 * t)])
    centres = curve[rng.integers(40, 257, 200)] + rng.normal(0, 0.02, (200, 3))
    radii = rng.uniform(0.05, 1.5, 200)
    starts = rng.uniform(20, 256, 200)
    points, pos, found, reach = first_crossings_below(curve, centres, radii, starts, window=30)
    assert found.any() and not found.all()
    for i in range(200):
        hit = first_crossing_below(curve, centres[i], radii[i], starts[i])
        assert found[i] == (hit is not None)
        if hit is None:
            # the curve below the start stays on one side of the sphere: the reach says how far outside
            j0 = int(np.floor(starts[i]))
            d = np.linalg.norm(curve[: j0 + 1] - centres[i], axis=1) - radii[i]
            assert reach[i] == pytest.approx(d.max(), abs=1e-15)
            assert np.all(d < 0) or np.all(d > 0)
        else:
            assert np.allclose(points[i], hit[0], atol=1e-14) and pos[i] == pytest.approx(hit[1], abs=1e-12)


def test_batched_arm_joints_and_joint_angles_equal_the_library(chain20):
    rng = np.random.default_rng(5)
    q = rng.uniform(-1.2, 1.2, (60, chain20.dof))
    q[:20] = np.clip(q[:20] * 2.0, -2.5, 2.5)  # some beyond the limits
    points = forward_kinematics(chain20, q).p_base_points
    batch, excess = joint_angles_batch(chain20, points, q_reference=q[0])
    for i in range(60):
        lib, ok = joint_angles_from_points(chain20, points[i], q[0])
        assert np.allclose(batch[i], lib, atol=1e-12)
        assert (excess[i] == 0) == ok
        assert excess[i] == pytest.approx(max(np.max(np.abs(lib)) - chain20.joint_limit_rad, 0.0), abs=1e-12)
    p_a, p_b, psi = points[:, 2], points[:, 4], rng.uniform(-np.pi, np.pi, 60)
    p_a[:5] = 0.0  # the collinear case of the first group: U1 at the base origin
    placed = place_arm_joints(p_a, p_b, psi, chain20.link_length_m, np.zeros((60, 3)))
    for i in range(60):
        one = place_arm_joint(p_a[i], p_b[i], psi[i], chain20.link_length_m, np.zeros(3))
        assert np.allclose(placed[i], one, atol=1e-14)


def test_every_feasible_trial_is_the_library_solution_and_infeasible_ones_slope_back(chain20):
    truss = load_mission(TRUSS_MISSION)
    scene = CollisionScene(truss.environment, LINK_RADIUS_M)
    backbone = build_backbones(chain20, T2, IKParameters())[0][0]
    trials = BackboneTrials(chain20, T2, backbone, IKParameters(), scene, SearchSettings())
    rng = np.random.default_rng(7)
    x = np.column_stack([rng.uniform(-np.pi, np.pi, (80, 4)), rng.uniform(1.42, 1.99, (80, 3))])
    objective, clearance = trials.evaluate(x)
    feasible = np.isfinite(clearance)
    assert 5 < feasible.sum() < 80
    for i in np.flatnonzero(feasible)[:15]:
        res = solve_with(chain20, T2, trials.params_of(x[i]))
        assert res.success
        assert scene.clearance(res.p_base_points) == pytest.approx(clearance[i], abs=1e-12)
    assert np.all(objective[~feasible] > PENALTY_M)
    # rho_2..rho_4 all at 2 L leave too little backbone for rho_1: the penalty falls steadily towards the
    # default rho, where the trial becomes feasible
    start = np.array([0.0, 0.0, 0.0, 0.0, 1.999, 1.999, 1.999])
    end = trials.point_of(IKParameters())
    path = start + np.linspace(0.0, 1.0, 40)[:, None] * (end - start)
    values = trials.evaluate(path)[0]
    bad = values > PENALTY_M
    assert bad[0] and not bad[-1]
    assert np.all(np.diff(values[bad]) < 0)


# ------------------------------------------------------------------------------------------------------------
# one node


def test_a_bar_across_the_default_arm_is_cleared_exactly(chain20):
    default = solve(chain20, T2)
    scene = scene_of(bar_across_link(default.p_base_points, 5))
    node = solve_node(chain20, T2, scene, IKParameters(), SearchSettings(max_evaluations=800))
    assert node.default_clearance_m < -0.03
    assert node.result.success and node.clearance_m >= 0.01
    assert_exact(chain20, T2, node.result.q_rad)
    assert scene.clearance(node.result.p_base_points) == node.clearance_m
    assert np.allclose(forward_kinematics(chain20, node.result.q_rad).p_base_points, node.result.p_base_points,
                       atol=1e-12)
    again = solve_with(chain20, T2, node.params)  # the params rebuild the answer
    assert again.success and np.allclose(again.q_rad, node.result.q_rad, atol=1e-9)
    assert 0 < node.evaluations <= 800


def test_same_seed_same_answer(chain20):
    scene = scene_of(bar_across_link(solve(chain20, T2).p_base_points, 3))
    settings = SearchSettings(max_evaluations=500, seed=4)
    a = solve_node(chain20, T2, scene, IKParameters(), settings)
    b = solve_node(chain20, T2, scene, IKParameters(), settings)
    assert np.array_equal(a.result.q_rad, b.result.q_rad)
    assert a.clearance_m == b.clearance_m and a.evaluations == b.evaluations and a.params == b.params
    c = solve_node(chain20, T2, scene, IKParameters(), replace(settings, seed=5))
    assert c.result.success and not np.array_equal(a.result.q_rad, c.result.q_rad)


def test_the_joint_step_keeps_a_neighbour_close_when_clearance_is_not_at_stake(chain20):
    far = scene_of(PrimitiveSpec(kind="sphere", radius_m=0.05, pose=Pose(origin_m=(-1.0, -1.0, -1.0))))
    # the previous node: an arm with other psi and rho than the default
    previous = solve_node(chain20, T2, None, IKParameters(psi_rad=0.7, rho=1.55, rho_target=1.6), None)
    q_previous = previous.result.q_rad
    neighbour = Target(T2.p_base_tip + np.array([0.01, 0.01, 0.0]), T2.k_base_tip)
    settings = SearchSettings(max_evaluations=800)
    node = solve_node(chain20, neighbour, far, IKParameters(), settings, q_previous, previous.params)
    assert node.result.success and node.clearance_m >= settings.clearance_cap_m
    step = np.linalg.norm(node.result.q_rad - q_previous)
    default_step = np.linalg.norm(node.default_result.q_rad - q_previous)
    free = solve_node(chain20, neighbour, far, IKParameters(), replace(settings, joint_step_weight_m_per_rad=0.0),
                      q_previous, previous.params)
    free_step = np.linalg.norm(free.result.q_rad - q_previous)
    assert step < 0.1 < 0.5 * min(default_step, free_step)


def test_without_a_scene_or_settings_it_is_the_plain_solve(chain20):
    plain = solve(chain20, T2)
    node = solve_node(chain20, T2, None, IKParameters(), SearchSettings())
    assert np.array_equal(node.result.q_rad, plain.q_rad) and node.clearance_m == np.inf
    scene = scene_of(bar_across_link(plain.p_base_points, 4))
    node = solve_node(chain20, T2, scene, IKParameters(), None)
    assert np.array_equal(node.result.q_rad, plain.q_rad)
    assert node.clearance_m == scene.clearance(plain.p_base_points) < 0
    assert node.default_clearance_m == node.clearance_m


def test_other_backbones_are_searched_when_the_first_cannot_be_made_clear(chain20):
    # a block over the default backbone's hook: no psi or rho on it gets the arm out
    block = PrimitiveSpec(kind="box", size_m=(0.25, 0.2, 0.4), pose=Pose(origin_m=(0.45, -0.3, 0.05)))
    node = solve_node(chain20, T2, scene_of(block), IKParameters(), SearchSettings(max_evaluations=1000))
    assert node.default_clearance_m < -0.1
    assert node.backbones > 2 and node.clearance_m >= 0.01
    assert_exact(chain20, T2, node.result.q_rad)
    knobs = (node.params.start_direction, node.params.roll_rad, node.params.end_tangent_weight)
    assert knobs != ((1.0, 0.0, 0.0), 0.0, 1.0)


def test_nelder_mead_polish_and_psi_only_search(chain20):
    scene = scene_of(bar_across_link(solve(chain20, T2).p_base_points, 6))
    settings = SearchSettings(variables=("psi",), polish="nelder-mead", max_evaluations=400)
    node = solve_node(chain20, T2, scene, IKParameters(), settings)
    assert node.result.success and node.clearance_m > 0 > node.default_clearance_m
    assert node.params.rho == 1.7 and node.params.rho_adjust  # rho as the mission gave it
    assert node.evaluations <= 400


def test_settings_are_checked():
    for bad, field in (
        ({"variables": ("psi", "length")}, "variables"),
        ({"variables": ()}, "variables"),
        ({"method": "annealing"}, "method"),
        ({"polish": "bfgs"}, "polish"),
        ({"max_evaluations": 0}, "max_evaluations"),
        ({"clearance_cap_m": 0.005}, "clearance_cap_m"),
        ({"joint_step_weight_m_per_rad": -1.0}, "joint_step_weight_m_per_rad"),
    ):
        with pytest.raises(InvalidInputError, match=field):
            SearchSettings(**bad)
    assert SearchSettings.from_optimize(OptimizeSettings(enabled=False), 0.01) is None
    settings = SearchSettings.from_optimize(OptimizeSettings(enabled=True, seed=3, max_evaluations=900), 0.02)
    assert (settings.seed, settings.max_evaluations, settings.margin_m) == (3, 900, 0.02)
    assert settings.clearance_cap_m >= 0.02
    mission = SearchSettings.from_mission(load_mission(TRUSS_MISSION), max_evaluations=50)
    assert (mission.margin_m, mission.max_evaluations, mission.variables) == (0.01, 50, ("psi", "rho"))


# ------------------------------------------------------------------------------------------------------------
# the truss mission


def test_the_truss_mission_nodes_lie_in_a_bay_the_default_arm_cannot_enter_and_the_search_clears():
    mission = load_mission(TRUSS_MISSION)
    truss = mission.environment.truss
    lo = np.array(truss.pose.origin_m)
    hi = lo + truss.bay_size_m * np.array(truss.bays)
    assert not np.all((lo <= 0) & (0 <= hi))  # the base is outside
    bay_hi = lo + truss.bay_size_m
    for (p, _), node in zip(PAPER_TRUSS_NODES, mission.nodes):
        assert np.allclose(node.p_base_tip, p)
        assert np.all(lo < node.p_base_tip) and np.all(node.p_base_tip < bay_hi)  # inside the first bay
    scene = CollisionScene(mission.environment, mission.link_radius_m)
    margin = mission.environment.clearance_margin_m
    settings = SearchSettings.from_optimize(mission.optimize, margin, max_evaluations=800)
    q, warm, clearances, defaults = None, None, [], []
    for node in mission.nodes:
        sol = solve_node(mission.chain, node.target, scene, mission.ik, settings, q_previous=q, warm=warm)
        assert sol.result.success
        assert_exact(mission.chain, node.target, sol.result.q_rad)
        assert scene.clearance(sol.result.p_base_points) == sol.clearance_m
        clearances.append(sol.clearance_m)
        defaults.append(sol.default_clearance_m)
        q, warm = sol.result.q_rad, sol.params
    assert min(clearances) >= margin
    assert min(defaults) < 0  # the default arm collides


# ------------------------------------------------------------------------------------------------------------
# the thread mission: slack backbones, the seed nearest the previous arm, the whole plan

THREAD_MISSION = Path(__file__).resolve().parents[1] / "missions" / "thread_40dof.yaml"


def test_slack_backbones_are_nearly_straight_and_shorter_than_the_default():
    mission = load_mission(THREAD_MISSION)
    target = mission.nodes[0].target
    d = np.linalg.norm(target.p_base_tip)
    knobs = list(slack_backbones(mission.chain, target, mission.ik))
    assert knobs and all(d < k.curve_length_m < default_curve_length(mission.chain, mission.ik) for k in knobs)
    default_bow = max(_bow(b.p_base_curve, target) for b in build_backbones(mission.chain, target, mission.ik)[0])
    bows = [_bow(b.p_base_curve, target) for k in knobs[:4] for b in build_backbones(mission.chain, target, k)[0]]
    assert bows and max(bows) < 0.5 * default_bow
    # a target farther than the default length leaves none
    far = Target(target.p_base_tip * 1.3 / d, target.k_base_tip)
    assert not list(slack_backbones(mission.chain, far, mission.ik))


def _bow(curve: np.ndarray, target: Target) -> float:
    """The largest distance (m) of a backbone from the straight line from the base to the target."""
    u = target.p_base_tip / np.linalg.norm(target.p_base_tip)
    return float(np.max(np.linalg.norm(curve - np.outer(curve @ u, u), axis=1)))


def test_the_seed_nearest_the_previous_arm_fits_another_backbone_where_its_own_rho_does_not():
    mission = load_mission(THREAD_MISSION)
    chain, scene = mission.chain, CollisionScene(mission.environment, mission.link_radius_m)
    settings = SearchSettings.from_mission(mission)
    target = mission.nodes[0].target
    knobs = next(iter(slack_backbones(chain, target, mission.ik)))
    backbone = build_backbones(chain, target, knobs)[0][0]
    trials = BackboneTrials(chain, target, backbone, knobs, scene, settings)
    x = trials.clamp(trials.point_of(knobs) + np.r_[np.linspace(-1.0, 1.0, trials.n_psi), np.zeros(trials.n_rho)])
    params = trials.params_of(x)
    previous = solve_on_backbone(chain, target, backbone, params, params.psi_values(trials.layout.n_groups))
    assert previous.success
    # on the arm's own backbone it gives the arm back
    again = trials.arms(trials.point_near_arm(previous.q_rad)[None])[0][0]
    np.testing.assert_allclose(again, previous.p_base_points, atol=1e-9)
    # 70 mm farther on (the mission's next node), on that target's own slack backbone: the arm's own rho leaves
    # rho_1 outside [sqrt 2, 2], the nearest trial still fits and keeps the arm's shape
    moved = mission.nodes[1].target
    knobs = next(iter(slack_backbones(chain, moved, mission.ik)))
    trials = BackboneTrials(chain, moved, build_backbones(chain, moved, knobs)[0][0], knobs, scene, settings,
                            previous.q_rad, previous.q_rad)
    assert trials.arms(trials.point_of_arm(previous.q_rad)[None])[1][0] > 0
    near = trials.point_near_arm(previous.q_rad)
    pts, infeasible = trials.arms(near[None])
    assert infeasible[0] == 0
    assert joint_angles_batch(chain, pts, previous.q_rad)[1][0] == 0  # within the joint limits
    # each even joint is the point of its circle nearest the previous arm's
    even = slice(1, 2 * trials.n_psi, 2)
    gap = np.linalg.norm(pts[0, even] - previous.p_base_points[even], axis=1)
    for turn in (-0.1, 0.1):
        other = trials.arms(trials.clamp(near + np.r_[np.full(trials.n_psi, turn), np.zeros(trials.n_rho)])[None])[0]
        assert np.all(np.linalg.norm(other[0, even] - previous.p_base_points[even], axis=1) > gap)


def test_the_thread_mission_plans_inside_the_truss_with_its_margin():
    mission = load_mission(THREAD_MISSION)
    plan = plan_mission(mission)
    assert plan.success, plan.reason
    margin = mission.environment.clearance_margin_m
    assert plan.min_clearance_dense_m >= margin
    assert all(n.clearance_m >= margin for n in plan.nodes)
    assert min(n.default_clearance_m for n in plan.nodes) < margin  # the search is what keeps it clear
    truss = mission.environment.truss
    lo = np.array(truss.pose.origin_m)
    hi = lo + truss.bay_size_m * np.array(truss.bays)
    limit = mission.chain.joint_limit_rad
    for node in plan.nodes:
        pts = node.result.p_base_points
        inside = pts[:, 0] > lo[0]
        assert np.count_nonzero(inside) >= 12  # the arm runs along the inside, not in through a side face
        assert np.all((pts[inside, 1:] > lo[1:]) & (pts[inside, 1:] < hi[1:]))
        assert np.max(np.abs(node.result.q_rad)) < limit  # kept off the limits, so the spline does not overshoot
    rows = forward_kinematics(mission.chain, plan.trajectory.q_rad).p_base_points
    assert np.all(rows[:, :, 0] < hi[0]) and np.max(np.abs(plan.trajectory.q_rad)) <= limit
