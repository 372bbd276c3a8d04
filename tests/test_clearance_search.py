"""The clearance search: its trials against the library's solutions, the search at one node (collision escape,
exactness, determinism, continuity, other backbones), the truss mission's four nodes, and the thread mission
(slack backbones, the seed nearest the previous arm, the whole plan)."""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from conftest import PAPER_TRUSS_NODES

from hyperik.clearance.backbones import slack_backbones
from hyperik.clearance.collision import CollisionScene
from hyperik.clearance.environment import EnvironmentSpec, Pose, PrimitiveSpec
from hyperik.clearance.node import solve_node
from hyperik.clearance.settings import SearchSettings
from hyperik.clearance.trials import PENALTY_M, BackboneTrials
from hyperik.errors import InvalidInputError
from hyperik.kinematics import IKParameters, Target, default_curve_length, solve, solve_with
from hyperik.kinematics.chain import Chain, forward_kinematics
from hyperik.kinematics.joint_angles import joint_angles_from_points
from hyperik.kinematics.problem import build_problem
from hyperik.kinematics.roots import build_backbones
from hyperik.kinematics.solver import solve_on_backbone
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


def backbones_of(chain: Chain, target: Target, params: IKParameters) -> list:
    return build_backbones(build_problem(chain, params), target)[0]


# ------------------------------------------------------------------------------------------------------------
# the trials are the library's solutions


def test_every_feasible_trial_is_the_library_solution_and_infeasible_ones_slope_back(chain20):
    truss = load_mission(TRUSS_MISSION)
    scene = CollisionScene(truss.environment, LINK_RADIUS_M)
    backbone = backbones_of(chain20, T2, IKParameters())[0]
    trials = BackboneTrials(chain20, T2, backbone, IKParameters(), scene, SearchSettings())
    rng = np.random.default_rng(7)
    x = np.column_stack([rng.uniform(-np.pi, np.pi, (80, 4)), rng.uniform(1.42, 1.99, (80, 3))])
    objective, clearance = trials.evaluate(x)
    feasible = np.isfinite(clearance)
    assert 5 < feasible.sum() < 80
    for i in np.flatnonzero(feasible)[:15]:
        res = solve_with(chain20, T2, trials.params_of(x[i]))
        assert res.success
        np.testing.assert_allclose(res.p_base_points, trials.arms(x[i][None])[0][0], atol=1e-12)
        # the trials measure clearance up to the cap the search seeks
        cap = trials.settings.clearance_cap_m
        assert min(scene.clearance(res.p_base_points), cap) == pytest.approx(clearance[i], abs=1e-12)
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
    b = node.params.backbone
    assert (b.start_direction, b.roll_rad, b.end_tangent_weight) != ((1.0, 0.0, 0.0), 0.0, 1.0)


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
    assert OptimizeSettings(enabled=False).search_settings(0.01) is None
    settings = OptimizeSettings(enabled=True, seed=3, max_evaluations=900).search_settings(0.02)
    assert (settings.seed, settings.max_evaluations, settings.margin_m) == (3, 900, 0.02)
    assert settings.clearance_cap_m >= 0.02
    mission = load_mission(TRUSS_MISSION).search_settings(max_evaluations=50)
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
        assert np.allclose(node.p_tip, p)
        assert np.all(lo < node.p_tip) and np.all(node.p_tip < bay_hi)  # inside the first bay
    scene = CollisionScene(mission.environment, mission.link_radius_m)
    margin = mission.environment.clearance_margin_m
    settings = mission.optimize.search_settings(margin, max_evaluations=800)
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
    longest = default_curve_length(mission.chain, mission.ik)
    assert knobs and all(d < k.backbone.curve_length_m < longest for k in knobs)
    default_bow = max(_bow(b.p_base_curve, target) for b in backbones_of(mission.chain, target, mission.ik))
    bows = [_bow(b.p_base_curve, target) for k in knobs[:4] for b in backbones_of(mission.chain, target, k)]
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
    settings = mission.search_settings()
    target = mission.nodes[0].target
    knobs = next(iter(slack_backbones(chain, target, mission.ik)))
    backbone = backbones_of(chain, target, knobs)[0]
    trials = BackboneTrials(chain, target, backbone, knobs, scene, settings)
    x = trials.clamp(trials.point_of(knobs) + np.r_[np.linspace(-1.0, 1.0, trials.n_psi), np.zeros(trials.n_rho)])
    params = trials.params_of(x)
    previous = solve_on_backbone(chain, target, backbone, params)
    assert previous.success
    # on the arm's own backbone it gives the arm back
    again = trials.arms(trials.point_near_arm(previous.q_rad)[None])[0][0]
    np.testing.assert_allclose(again, previous.p_base_points, atol=1e-9)
    # 70 mm farther on (the mission's next node), on that target's own slack backbone: the arm's own rho leaves
    # rho_1 outside [sqrt 2, 2], the nearest trial still fits and keeps the arm's shape
    moved = mission.nodes[1].target
    knobs = next(iter(slack_backbones(chain, moved, mission.ik)))
    trials = BackboneTrials(chain, moved, backbones_of(chain, moved, knobs)[0], knobs, scene, settings,
                            previous.q_rad, previous.q_rad)
    assert trials.arms(trials.point_of_arm(previous.q_rad)[None])[1][0] > 0
    near = trials.point_near_arm(previous.q_rad)
    pts, infeasible = trials.arms(near[None])
    assert infeasible[0] == 0
    assert joint_angles_from_points(chain, pts[0], previous.q_rad)[1]  # within the joint limits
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


@pytest.mark.parametrize("size, d, seed", [(42, 2, 0), (42, 5, 7), (15, 3, 123), (1, 4, 5)])
def test_the_latin_hypercube_draws_scipys_numbers(size, d, seed):
    from scipy.stats import qmc

    from hyperik.clearance.optimizers import latin_hypercube

    ours = latin_hypercube(size, d, np.random.default_rng(seed).spawn(1)[0])  # (as scipy spawns it)
    theirs = qmc.LatinHypercube(d=d, rng=np.random.default_rng(seed)).random(size)
    assert np.array_equal(ours, theirs)  # bit for bit: the search's first population is as before
    strata = np.sort(np.floor(ours * size), axis=0)  # one point in each stratum of every column
    assert np.array_equal(strata, np.tile(np.arange(size), (d, 1)).T)


@pytest.mark.parametrize("members, variables, generations, seed", [(5, 1, 4, 0), (6, 2, 3, 1), (7, 3, 5, 2),
                                                                   (78, 13, 9, 3), (114, 19, 6, 4), (40, 7, 12, 5)])
def test_the_differential_evolution_tries_scipys_trials(members, variables, generations, seed):
    """The search's solver draws each generation's samples at once (optimizers.generation_samples): every trial
    it asks for, its population and its answer are scipy's own, bit for bit."""
    from scipy.optimize import differential_evolution as scipy_de

    from hyperik.clearance.optimizers import _Solver

    init = np.random.default_rng(seed).uniform(-3.0, 3.0, (members, variables))
    history: list[float] = []

    def stalled(intermediate_result) -> bool:  # as the search's: the stall stop ends some runs early
        history.append(float(intermediate_result.fun))
        return len(history) > 4 and history[-5] - history[-1] < 1e-6

    def asked(log: list):
        def f(xt):
            log.append(np.array(xt))
            return np.sum(np.sin(3.0 * xt) + 0.1 * xt**2, axis=0)
        return f

    kwargs = {"bounds": [(-np.pi, np.pi)] * variables, "init": init, "maxiter": generations, "polish": False,
              "vectorized": True, "updating": "deferred", "tol": 0.0, "atol": 1e-7, "callback": stalled}
    theirs_log: list = []
    theirs = scipy_de(asked(theirs_log), rng=np.random.default_rng(seed), **kwargs)
    history.clear()
    ours_log: list = []
    with _Solver(asked(ours_log), rng=np.random.default_rng(seed), **kwargs) as solver:
        ours = solver.solve()
    # the stall as the solver's own stop test, without the callback (as the search runs it)
    kwargs.pop("callback")
    stall_log: list = []
    with _Solver(asked(stall_log), rng=np.random.default_rng(seed), stall_generations=4, stall_m=1e-6,
                 **kwargs) as solver:
        stalled_own = solver.solve()
    assert len(ours_log) == len(theirs_log) == len(stall_log) > 1
    for log in (ours_log, stall_log):
        assert all(np.array_equal(a, b) for a, b in zip(log, theirs_log))
    for res in (ours, stalled_own):
        assert np.array_equal(res.population, theirs.population) and np.array_equal(res.x, theirs.x)
        assert res.fun == theirs.fun


def test_same_curve_is_allclose():
    from hyperik.clearance.backbones import same_curve

    rng = np.random.default_rng(3)
    a = rng.normal(size=(9, 3))
    for b in (a, a + 1e-9 * 0.5, a + 2e-9, a.copy()):
        assert same_curve(a, b) == np.allclose(a, b, rtol=0.0, atol=1e-9)
    for where in ((4, 1), (0, 0), (8, 2)):  # one sample apart: the middle one, or another
        b = a.copy()
        b[where] += 1e-8
        assert same_curve(a, b) is False is bool(np.allclose(a, b, rtol=0.0, atol=1e-9))
    b = a.copy()
    b[4, 0] = a[4, 0] = np.inf  # equal infinities are close, as np.isclose has them
    assert same_curve(a, b) is True is bool(np.allclose(a, b, rtol=0.0, atol=1e-9))
    b[4, 0] = np.nan
    assert same_curve(a, b) is False


def test_the_backbones_kept_are_those_built(chain20):
    """built_backbones keeps the last backbones it built (a node searched again builds the same): the same
    curves and failures as building them, for a target equal to the bit."""
    from hyperik.clearance.backbones import built_backbones, slack_backbones

    q = np.full(chain20.dof, 0.2)
    pose = forward_kinematics(chain20, q)
    base = IKParameters()
    for knobs in [base, *list(slack_backbones(chain20, Target(pose.p_base_tip, pose.k_base_tip), base))[:6]]:
        for first_only in (False, True):
            target = Target(pose.p_base_tip.copy(), pose.k_base_tip.copy())  # another target object, the same bits
            kept = built_backbones(chain20, knobs, target, first_only)
            built = build_backbones(build_problem(chain20, knobs), target, first_only)
            assert built_backbones(chain20, knobs, target, first_only) is kept
            assert kept[1] == built[1] and len(kept[0]) == len(built[0])
            for a, b in zip(kept[0], built[0]):
                assert np.array_equal(a.p_base_curve, b.p_base_curve) and a.root == b.root


@pytest.mark.parametrize("n", [1, 7, 8, 9, 16, 23, 40, 64, 127, 128, 129, 200, 333])
def test_the_compiled_objective_is_numpys_to_the_bit(n):
    """trials.objectives (the search's objective, compiled) gives numpy's values bit for bit: the clearance
    terms by np.minimum and np.maximum, the joint step by np.linalg.norm, the joint limits' term by a row sum
    (numpy's pairwise order, also past 128 joints), the penalty of infeasible trials."""
    from hyperik.clearance.settings import SearchSettings
    from hyperik.clearance.trials import LIMIT_WEIGHT_M_PER_RAD, PENALTY_M, objectives, weights

    rng = np.random.default_rng(n)
    settings = SearchSettings(margin_m=0.01, clearance_cap_m=0.03)
    b, limit = 300, 1.4
    q = rng.uniform(-1.45, 1.45, (b, n)) * rng.choice([1.0, 1e-9, 0.0], size=(b, 1), p=[0.8, 0.1, 0.1])
    c = rng.uniform(-0.05, 0.08, b)
    c[:5] = [np.inf, 0.0, 0.01, 0.03, np.nan]
    infeasible = np.where(rng.uniform(size=b) < 0.2, rng.uniform(0.0, 3.0, b), 0.0)
    infeasible[5] = -1.0  # (not a distance: no objective)
    q_step = rng.uniform(-1.0, 1.0, n)
    soft = limit - settings.joint_margin_rad
    expected = -np.minimum(c, 0.03) + settings.deficit_weight * np.maximum(0.01 - c, 0.0)
    expected = expected + settings.joint_step_weight_m_per_rad * np.linalg.norm(q - q_step, axis=1)
    expected += LIMIT_WEIGHT_M_PER_RAD * np.maximum(np.abs(q) - soft, 0.0).sum(axis=1)
    expected[infeasible > 0] = PENALTY_M + infeasible[infeasible > 0]
    expected[5] = np.nan
    got = objectives(c, q, infeasible, q_step, weights(settings, limit))
    np.testing.assert_array_equal(got, expected)
    plain = -np.minimum(c, 0.03) + settings.deficit_weight * np.maximum(0.01 - c, 0.0)  # no step, no limits
    np.testing.assert_array_equal(objectives(c, q, np.zeros(b), np.zeros(0), weights(settings)), plain)
