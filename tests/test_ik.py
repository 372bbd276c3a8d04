import numpy as np
import pytest
from conftest import PAPER_TRUSS_NODES, random_reachable_targets
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hyperik.errors import InvalidInputError
from hyperik.kinematics import (
    BackboneSetting,
    IKParameters,
    Outcome,
    Target,
    candidate_parameters,
    default_curve_length,
    solve,
    solve_with,
)
from hyperik.kinematics.arm_angles import arm_angles_of_points
from hyperik.kinematics.chain import Chain, forward_kinematics
from hyperik.kinematics.first_pass import candidate_table, settings_of
from hyperik.kinematics.layout import Layout
from hyperik.kinematics.problem import build_problem, order_of
from hyperik.kinematics.result import Failure, SolvedParameters, pose_errors, verify
from hyperik.kinematics.roots import setting_roots


def assert_exact(chain, target, result):
    assert result.success, result.reason
    pos_err, dir_err = pose_errors(chain, target, result.q_rad)
    assert pos_err <= 1e-9 and dir_err <= 1e-9
    assert result.position_error_m == pos_err and result.direction_error_rad == dir_err
    assert np.max(np.abs(result.q_rad)) <= chain.joint_limit_rad
    assert result.failure is None and result.reason is None


@pytest.mark.parametrize("node", range(4))
def test_paper_truss_nodes_are_solved_exactly(node, chain20):
    p, k = PAPER_TRUSS_NODES[node]
    target = Target(np.array(p), np.array(k))
    assert_exact(chain20, target, solve(chain20, target))


def test_paper_circle_nodes_are_solved_exactly():
    chain = Chain(12, 1 / 6)
    k = np.array([0.483, -0.085, 0.872])
    for j in range(6):
        tau = j / 5
        a = 0.5 * np.pi * (3 * tau**2 - 2 * tau**3)
        p = np.array([0.3 + 0.15 * np.sin(a), 0.3 + 0.15 * np.cos(a), 0.5])
        target = Target(p, k)
        assert_exact(chain, target, solve(chain, target))


@pytest.mark.parametrize("dof", [12, 14, 20, 22, 40, 100])
def test_random_targets_at_many_sizes(dof):
    chain = Chain(dof, 1.5 / (dof // 2))
    ps, ks = random_reachable_targets(chain, 6, seed=dof)
    solved = 0
    for p, k in zip(ps, ks):
        target = Target(p, k)
        r = solve(chain, target)
        if r.success:
            assert_exact(chain, target, r)
            solved += 1
        else:
            assert r.reason and r.failure is not None and r.q_rad is None
    assert solved >= 5


def test_every_reported_success_round_trips():
    """Random knobs and targets: every success is exact and keeps the user's psi and rho; a failure says why;
    and most of them are solved (a floor: 25 of 25 were at this commit), so that a solver that fails
    everything cannot pass."""
    solved = []

    @settings(max_examples=25, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
    @given(
        seed=st.integers(0, 2**31 - 1),
        psi=st.floats(-np.pi, np.pi),
        rho=st.floats(1.45, 1.95),
        rho_target=st.floats(1.45, 1.95),
        dof=st.sampled_from([12, 14, 20, 24]),
    )
    def round_trips(seed, psi, rho, rho_target, dof):
        chain = Chain(dof, 1.2 / (dof // 2))
        (p,), (k,) = random_reachable_targets(chain, 1, seed=seed, half_range_deg=60.0)
        target = Target(p, k)
        params = IKParameters(psi_rad=psi, rho=rho, rho_target=rho_target)
        r = solve(chain, target, params)
        solved.append(r.success)
        if r.success:
            assert_exact(chain, target, r)
            # the user's knobs are kept: psi as given, rho_2..rho_G shifted together by one Delta
            layout = Layout(chain.n_ujoints)
            g = layout.n_groups
            np.testing.assert_allclose(r.parameters.psi_rad[:g], psi)
            np.testing.assert_allclose(arm_angles_of_points(r.p_base_points, g, layout.top, chain.link_length_m),
                                       psi, atol=1e-9)
            if g >= 2:
                np.testing.assert_allclose(r.parameters.rho[1:g], rho + r.parameters.delta, atol=1e-9)
        else:
            assert r.failure is not None and r.reason

    round_trips()
    assert len(solved) >= 25 and sum(solved) >= 0.8 * len(solved), f"{sum(solved)} of {len(solved)} solved"


def test_regression_adjusted_rho_stays_off_the_straight_singular_pair():
    # rho_2 was once shifted to exactly 2 L, where the arm angle is undefined and the requested psi was lost.
    chain = Chain(12, 0.2)
    (p,), (k,) = random_reachable_targets(chain, 1, seed=1, half_range_deg=60.0)
    target = Target(p, k)
    r = solve(chain, target, IKParameters(psi_rad=1.0, rho=1.5, rho_target=1.5))
    assert_exact(chain, target, r)
    assert np.all(r.parameters.rho[:2] < 2.0)
    np.testing.assert_allclose(arm_angles_of_points(r.p_base_points, Layout(chain.n_ujoints).n_groups, Layout(chain.n_ujoints).top, chain.link_length_m), 1.0, atol=1e-9)


def test_target_on_the_base_z_axis():
    chain = Chain(20, 0.15)
    target = Target(np.array([0.0, 0.0, 0.9]), np.array([0.0, 0.0, 1.0]))
    assert_exact(chain, target, solve(chain, target))


def test_straight_backbone_with_collinear_reference_points():
    # the straight arm: every odd joint on the base x axis, so every reference plane is degenerate
    chain = Chain(20, 0.15)
    target = Target(np.array([1.2, 0.0, 0.0]), np.array([1.0, 0.0, 0.0]))
    r = solve_with(chain, target, IKParameters(psi_rad=(0.0, np.pi, 0.0, np.pi)))
    assert_exact(chain, target, r)


def test_out_of_reach_says_so():
    chain = Chain(20, 0.15)
    r = solve(chain, Target(np.array([1.6, 0.0, 0.0]), np.array([1.0, 0.0, 0.0])))
    assert not r.success and r.failure is Failure.OUT_OF_REACH and "beyond" in r.reason
    # the tip within reach but the wrist (U_M = T - L k) not
    r = solve(chain, Target(np.array([1.45, 0.0, 0.0]), np.array([-1.0, 0.0, 0.0])))
    assert not r.success and r.failure is Failure.OUT_OF_REACH and "last U-joint" in r.reason


def test_tight_joint_limits_fail_with_a_joint_limit_reason():
    chain = Chain(20, 0.15, np.radians(5))
    target = Target(np.array([0.6, 0.6, 0.3]), np.array([0.0, 1.0, 0.0]))
    r = solve(chain, target)
    assert not r.success
    assert r.failure in (Failure.JOINT_LIMIT, Failure.RHO, Failure.FIT, Failure.BACKBONE)
    assert r.attempts > 1


def test_limits_narrower_than_90_are_respected():
    """A 30 deg limit, on targets of joints within 20 deg: every target is solved within the limit, and on at
    least three of them the answer with 90 deg joints goes beyond 30 deg (so the limit is what chose)."""
    wide, chain = Chain(20, 0.15), Chain(20, 0.15, np.radians(30))
    ps, ks = random_reachable_targets(chain, 12, seed=5, half_range_deg=20)
    binding = 0
    for p, k in zip(ps, ks):
        target = Target(p, k)
        assert_exact(chain, target, solve(chain, target))  # (within 30 deg: assert_exact checks the limit)
        free = solve(wide, target)
        binding += bool(free.success and np.max(np.abs(free.q_rad)) > chain.joint_limit_rad)
    assert binding >= 3


def test_verify_refuses_a_wrong_answer(chain20):
    target = Target(np.array([0.75, 0.2, 0.1]), np.array([0, 1, 1.0]))
    good = solve(chain20, target)
    params = good.parameters
    bad = good.q_rad.copy()
    bad[3] += 1e-7
    r = verify(chain20, target, bad, params)
    assert not r.success and r.failure is Failure.VERIFY and "position error" in r.reason
    over = good.q_rad.copy()
    over[0] = np.radians(91)
    assert not verify(chain20, target, over, params).success


def test_verify_checks_the_joint_vector_and_matches_forward_kinematics(chain20):
    q = np.radians(np.linspace(-35, 40, 20))
    pose = forward_kinematics(chain20, q)
    target = Target(pose.p_base_tip + np.array([1e-3, 0, 0]), pose.k_base_tip)
    pos_err, dir_err = pose_errors(chain20, target, q)
    assert pos_err == pytest.approx(1e-3, abs=1e-12) and dir_err < 1e-12
    params = solve(chain20, target).parameters
    assert "position error 1.000e-03 m" in verify(chain20, target, q, params).reason
    with pytest.raises(InvalidInputError, match="expected 20 values"):
        verify(chain20, target, np.zeros((2, 20)), params)
    with pytest.raises(InvalidInputError, match="finite"):
        verify(chain20, target, np.full(20, np.nan), params)


def test_solution_is_deterministic(chain20):
    target = Target(np.array([0.5, -0.4, 0.6]), np.array([0.2, 0.3, 0.9]))
    a, b = solve(chain20, target), solve(chain20, target)
    assert a.success
    np.testing.assert_array_equal(a.q_rad, b.q_rad)


def test_regression_a_target_from_the_columns_of_a_pose_matrix(chain20):
    # T[:3, 3] is a strided view: the compiled first pass of a warm-started (or hard) target refused it with a
    # numba TypingError ("reshape() supports contiguous array only").
    T_base_tip = forward_kinematics(chain20, np.radians(np.linspace(-40, 30, 20))).T_base_frame[-1]
    target = Target(T_base_tip[:3, 3], T_base_tip[:3, 0])
    assert target.p_base_tip.flags.c_contiguous and not np.shares_memory(target.p_base_tip, T_base_tip)
    r = solve(chain20, target, warm=IKParameters(backbone=BackboneSetting(end_tangent_weight=0.5)),
              q_reference=np.zeros(20))
    assert_exact(chain20, target, r)


def test_warm_start_from_a_neighbour_is_tried_first(chain20):
    t1 = Target(np.array([0.75, 0.2, 0.1]), np.array([0, 1, 1.0]))
    first = solve(chain20, t1)
    warm = IKParameters(backbone=first.parameters.backbone)
    t2 = Target(np.array([0.74, 0.19, 0.1]), np.array([0, 1, 0.98]))
    r = solve(chain20, t2, warm=warm, q_reference=first.q_rad)
    assert_exact(chain20, t2, r)
    assert r.attempts == 1
    assert np.max(np.abs(r.q_rad - first.q_rad)) < np.radians(10)


def test_parameters_describe_the_solution(chain20):
    target = Target(np.array([0.75, 0.2, 0.1]), np.array([0, 1, 1.0]))
    r = solve(chain20, target)
    sp: SolvedParameters = r.parameters
    g = Layout(10).n_groups
    assert sp.psi_rad.shape == (g + 1,) and sp.rho.shape == (g + 1,)
    pts = r.p_base_points
    np.testing.assert_allclose(pts, forward_kinematics(chain20, r.q_rad).p_base_points, atol=1e-12)
    np.testing.assert_allclose(sp.rho[0], np.linalg.norm(pts[2]) / 0.15, atol=1e-12)
    assert np.sqrt(2) <= sp.rho[0] <= 2
    np.testing.assert_allclose(sp.rho[g], np.linalg.norm(pts[10] - pts[8]) / 0.15, atol=1e-12)
    d = sp.to_dict()
    assert set(d) >= {"psi_rad", "rho", "delta", "curve_length_m", "coefficients", "root"}


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"rho_target": 2.5}, "rho_target"),
        ({"rho": 1.2}, "rho"),
        ({"psi_rad": float("nan")}, "psi"),
    ],
)
def test_bad_parameters_name_the_field(kwargs, field):
    with pytest.raises(InvalidInputError, match=field):
        IKParameters(**kwargs)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"start_direction": (0, 0, 0)}, "start_direction"),
        ({"end_tangent_weight": 1.5}, "end_tangent_weight"),
        ({"curve_length_m": -1.0}, "curve_length_m"),
        ({"roll_rad": float("inf")}, "roll_rad"),
    ],
)
def test_bad_backbone_settings_name_the_field(kwargs, field):
    with pytest.raises(InvalidInputError, match=field):
        BackboneSetting(**kwargs)


def test_wrong_number_of_psi_values(chain20):
    target = Target(np.array([0.75, 0.2, 0.1]), np.array([0, 1, 1.0]))
    with pytest.raises(InvalidInputError, match="psi"):
        solve(chain20, target, IKParameters(psi_rad=(0.1, 0.2)))


def test_zero_direction_is_rejected():
    with pytest.raises(InvalidInputError, match="direction"):
        Target(np.array([0.5, 0, 0]), np.zeros(3))


def test_the_search_tries_no_setting_twice(chain20):
    # The search's candidates began with the user's own setting (twice: as given, and with its default curve
    # length spelled out), so every target that needed the search paid two identical attempts more.
    ps, ks = random_reachable_targets(chain20, 40, seed=3)
    own = build_problem(chain20, IKParameters())
    warm = build_problem(chain20, IKParameters(backbone=BackboneSetting(roll_rad=0.5 * np.pi)))
    for order in (order_of(own, own, True), order_of(warm, own, True)):
        for p in ps:
            rows, _ = settings_of(p, order, chain20.link_length_m)
            assert len({tuple(row) for row in rows}) == rows.shape[0]
            assert np.array_equal(rows[0], order.first.row)
            if order.own_again:
                assert np.array_equal(rows[1], own.row)
    for p, k in zip(ps, ks):
        r = solve(chain20, Target(p, k), warm=warm.params)
        assert r.success


def test_candidate_table_has_no_setting_twice_and_leaves_out_the_users_own(chain20):
    ps, _ = random_reachable_targets(chain20, 20, seed=5)
    l0 = default_curve_length(chain20, IKParameters())
    for p in ps:
        # the default curve length, then the same length given explicitly
        for params in (IKParameters(), IKParameters(backbone=BackboneSetting(curve_length_m=l0))):
            own = build_problem(chain20, params)
            table = candidate_table(p, own.setting, chain20.link_length_m)
            assert len({tuple(row) for row in table}) == table.shape[0]
            long_enough = l0 > 1.02 * np.linalg.norm(p)  # shorter curves are not tried at all
            in_table = np.any(np.all(table == own.row, axis=1))
            assert in_table == (params.backbone.curve_length_m is None and long_enough)


def test_root_zero_is_the_first_start_root_and_is_not_repeated(chain20):
    ps, ks = random_reachable_targets(chain20, 10, seed=8)
    problem = build_problem(chain20, IKParameters())
    with_first = 0
    for p, k in zip(ps, ks):
        found = setting_roots(problem, Target(p, k))
        if found.failure is not None:
            assert found.failure[0] is Outcome.BACKBONE and not found.first
            continue
        if not found.first:
            continue
        with_first += 1
        assert np.all(np.max(np.abs(found.roots[1:] - found.roots[0]), axis=1) > 1e-6)
        # asking for root 0 by name gives the same answer as the search's first try
        named = solve_with(chain20, Target(p, k), IKParameters(root=0))
        plain = solve_with(chain20, Target(p, k), IKParameters())
        if plain.success and plain.parameters.root == 0:
            np.testing.assert_array_equal(named.q_rad, plain.q_rad)
            np.testing.assert_array_equal(plain.parameters.coefficients, found.roots[0])
    assert with_first >= 5


def test_a_backbone_setting_round_trips_through_its_kernel_row():
    setting = BackboneSetting(start_direction=(1.0, 2.0, -0.5), roll_rad=0.3, curve_length_m=1.2,
                              end_tangent_weight=0.25)
    row = setting.row(default_length_m=9.0)
    assert row.shape == (6,) and row[4] == 1.2
    assert BackboneSetting.from_row(row) == setting
    assert BackboneSetting().row(default_length_m=1.5)[4] == 1.5
    ps, ks = random_reachable_targets(Chain(20, 0.15), 3, seed=12)
    chain = Chain(20, 0.15)
    params = IKParameters(rho=1.65, psi_rad=0.2)
    for p in ps:
        for cand in list(candidate_parameters(chain, Target(p, ks[0]), params))[1:]:
            # the candidates are made without the checks: the same as checked ones
            b = cand.backbone
            checked = BackboneSetting(b.start_direction, b.roll_rad, b.curve_length_m, b.end_tangent_weight)
            np.testing.assert_allclose(checked.start_direction, b.start_direction, rtol=0, atol=1e-15)
            assert (checked.roll_rad, checked.curve_length_m, checked.end_tangent_weight) == (
                b.roll_rad, b.curve_length_m, b.end_tangent_weight)
            assert cand.psi_rad == params.psi_rad and cand.rho == params.rho


def test_the_searched_answer_is_the_attempt_of_its_own_setting(chain20):
    # The search's answer, made in the compiled first pass, is the one attempt of the setting it reports.
    ps, ks = random_reachable_targets(chain20, 25, seed=21)
    for p, k in zip(ps, ks):
        target = Target(p, k)
        fast = solve(chain20, target)
        assert fast.success and fast.parameters.method == "modal"
        again = solve_with(chain20, target, IKParameters(backbone=fast.parameters.backbone))
        assert again.success, again.reason
        np.testing.assert_allclose(fast.q_rad, again.q_rad, atol=1e-12)


def test_where_no_first_start_reaches_a_backbone_each_setting_is_tried_once():
    """A reachable target (forward kinematics of joints within 45 deg) on which no backbone setting's first
    Newton start reaches coefficients, at this commit: the search tries each of its settings once, on its
    first start only (the other starts are :func:`solve_with`'s), then says so.  Were a later version to
    solve it, the answer must be exact.  (The failure's words are checked in tests/test_reasons.py.)"""
    chain = Chain(64, 1.5 / 32)
    rng = np.random.default_rng([20170601, 64])
    q = rng.uniform(-np.pi / 4, np.pi / 4, size=(100, 64))[34]
    pose = forward_kinematics(chain, q)
    target = Target(pose.p_base_tip, pose.k_base_tip)
    r = solve(chain, target)
    if r.success:
        assert_exact(chain, target, r)
        return
    assert r.failure is Failure.BACKBONE and r.failure is Outcome.BACKBONE
    assert "the first start reaches no backbone coefficients" in r.reason
    problem = build_problem(chain, IKParameters())
    rows, _ = settings_of(target.p_base_tip, order_of(problem, problem, True), chain.link_length_m)
    assert r.attempts == len(rows) > 100  # every setting once: a count of the work, not a clock
    # the one setting's every start (solve_with) finds none either, and says that instead
    assert "no backbone coefficients reach the target" in solve_with(chain, target, IKParameters()).reason
