import numpy as np
import pytest
from conftest import PAPER_TRUSS_NODES, random_reachable_targets
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hyperik.errors import InvalidInputError
from hyperik.kinematics.chain import Chain, forward_kinematics
from hyperik.kinematics.layout import Layout
from hyperik.kinematics.result import Failure, SolvedParameters, pose_errors, verify
from hyperik.kinematics.solver import IKParameters, Target, arm_angles_of_points, solve, solve_with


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


@settings(max_examples=25, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 2**31 - 1),
    psi=st.floats(-np.pi, np.pi),
    rho=st.floats(1.45, 1.95),
    rho_target=st.floats(1.45, 1.95),
    dof=st.sampled_from([12, 14, 20, 24]),
)
def test_every_reported_success_round_trips(seed, psi, rho, rho_target, dof):
    chain = Chain(dof, 1.2 / (dof // 2))
    (p,), (k,) = random_reachable_targets(chain, 1, seed=seed, half_range_deg=60.0)
    target = Target(p, k)
    params = IKParameters(psi_rad=psi, rho=rho, rho_target=rho_target)
    r = solve(chain, target, params)
    if r.success:
        assert_exact(chain, target, r)
        # the user's knobs are kept: psi as given, rho_2..rho_G shifted together by one Delta
        g = Layout(chain.n_ujoints).n_groups
        np.testing.assert_allclose(r.parameters.psi_rad[:g], psi)
        np.testing.assert_allclose(arm_angles_of_points(chain, r.p_base_points), psi, atol=1e-9)
        if g >= 2:
            np.testing.assert_allclose(r.parameters.rho[1:g], rho + r.parameters.delta, atol=1e-9)
    else:
        assert r.failure is not None and r.reason


def test_regression_adjusted_rho_stays_off_the_straight_singular_pair():
    # rho_2 was once shifted to exactly 2 L, where the arm angle is undefined and the requested psi was lost.
    chain = Chain(12, 0.2)
    (p,), (k,) = random_reachable_targets(chain, 1, seed=1, half_range_deg=60.0)
    target = Target(p, k)
    r = solve(chain, target, IKParameters(psi_rad=1.0, rho=1.5, rho_target=1.5))
    assert_exact(chain, target, r)
    assert np.all(r.parameters.rho[:2] < 2.0)
    np.testing.assert_allclose(arm_angles_of_points(chain, r.p_base_points), 1.0, atol=1e-9)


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
    chain = Chain(20, 0.15, np.radians(60))
    ps, ks = random_reachable_targets(chain, 6, seed=5, half_range_deg=25)
    for p, k in zip(ps, ks):
        target = Target(p, k)
        r = solve(chain, target)
        if r.success:
            assert_exact(chain, target, r)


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
    r = solve(chain20, target, warm=IKParameters(end_tangent_weight=0.5), q_reference=np.zeros(20))
    assert_exact(chain20, target, r)


def test_warm_start_from_a_neighbour_is_tried_first(chain20):
    t1 = Target(np.array([0.75, 0.2, 0.1]), np.array([0, 1, 1.0]))
    first = solve(chain20, t1)
    warm = IKParameters(
        start_direction=first.parameters.start_direction,
        roll_rad=first.parameters.roll_rad,
        curve_length_m=first.parameters.curve_length_m,
        end_tangent_weight=first.parameters.end_tangent_weight,
    )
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
        ({"start_direction": (0, 0, 0)}, "start_direction"),
        ({"end_tangent_weight": 1.5}, "end_tangent_weight"),
    ],
)
def test_bad_parameters_name_the_field(kwargs, field):
    with pytest.raises(InvalidInputError, match=field):
        IKParameters(**kwargs)


def test_wrong_number_of_psi_values(chain20):
    target = Target(np.array([0.75, 0.2, 0.1]), np.array([0, 1, 1.0]))
    with pytest.raises(InvalidInputError, match="psi"):
        solve(chain20, target, IKParameters(psi_rad=(0.1, 0.2)))


def test_zero_direction_is_rejected():
    with pytest.raises(InvalidInputError, match="direction"):
        Target(np.array([0.5, 0, 0]), np.zeros(3))


def test_regression_the_search_does_not_repeat_the_first_attempt(chain20, monkeypatch):
    # The search's candidates began with the user's own setting (twice: as given, and with its default curve
    # length spelled out), so every target that needed the search paid two identical attempts more.
    from hyperik.kinematics import solver as ik

    seen, rest = [], []
    real_chunk, real_attempt = ik.first_pass_chunk, ik._attempt

    def chunk(knobs, *args):
        won, outcome, *more = real_chunk(knobs, *args)
        upto = won + 1 if won >= 0 else knobs.shape[0]
        seen.extend(tuple(np.round(row, 12)) for row in knobs[:upto])
        return (won, outcome, *more)

    def attempt(chain, target, params, q_reference, roots_tried=ik.ALL):
        rest.append(ik._resolved(chain, params))
        return real_attempt(chain, target, params, q_reference, roots_tried)

    monkeypatch.setattr(ik, "first_pass_chunk", chunk)
    monkeypatch.setattr(ik, "_attempt", attempt)
    ps, ks = random_reachable_targets(chain20, 40, seed=3)
    # A warm start (as a plan's next node has) takes the search through the Python-driven first pass.
    warm = IKParameters(roll_rad=0.5 * np.pi)
    for p, k in zip(ps, ks):
        seen.clear()
        rest.clear()
        r = solve(chain20, Target(p, k), warm=warm)
        assert r.success
        # the first pass tries each setting once, none twice; the second pass likewise
        assert len(seen) == len(set(seen))
        assert len(rest) == len(set(rest))
        if not rest:
            assert r.attempts == len(seen)


def test_candidate_table_has_no_setting_twice_and_leaves_out_the_users_own(chain20):
    from hyperik.kinematics import first_pass as fp
    from hyperik.kinematics.modal import default_curve_length

    ps, _ = random_reachable_targets(chain20, 20, seed=5)
    params = IKParameters()
    l0 = default_curve_length(chain20, params)
    d0 = np.asarray(params.start_direction)
    for p in ps:
        for own_length in (np.nan, l0):  # the default curve length, then the same length given explicitly
            table = fp.candidate_table(p, d0, 0.0, l0, chain20.link_length_m, 1.0, own_length)
            assert len({tuple(row) for row in table}) == table.shape[0]
            own = np.array([*d0, 0.0, l0, 1.0])
            long_enough = l0 > 1.02 * np.linalg.norm(p)  # shorter curves are not tried at all
            assert np.any(np.all(table == own, axis=1)) == (np.isnan(own_length) and long_enough)


def test_root_zero_is_the_first_start_root_and_is_not_repeated(chain20):
    from hyperik.kinematics.modal import backbone_problem, first_root, ordered_roots

    ps, ks = random_reachable_targets(chain20, 10, seed=8)
    for p, k in zip(ps, ks):
        problem, failure = backbone_problem(chain20, Target(p, k), IKParameters())
        assert failure is None
        first = first_root(problem)
        roots = ordered_roots(problem, first)
        if first is None:
            continue
        np.testing.assert_array_equal(roots[0], first)
        assert np.all(np.max(np.abs(roots[1:] - first), axis=1) > 1e-6)
        # asking for root 0 by name gives the same answer as the search's first try
        named = solve_with(chain20, Target(p, k), IKParameters(root=0))
        plain = solve_with(chain20, Target(p, k), IKParameters())
        if plain.success and plain.parameters.root == 0:
            np.testing.assert_array_equal(named.q_rad, plain.q_rad)


def test_candidates_made_without_the_checks_equal_checked_ones(chain20):
    from dataclasses import fields, replace

    from hyperik.kinematics import solver as ik

    ps, ks = random_reachable_targets(chain20, 3, seed=12)
    params = IKParameters(rho=1.65, psi_rad=0.2)
    for p, k in zip(ps, ks):
        for knobs in ik._candidate_knobs(chain20, Target(p, k), params):
            d, roll, length, w = knobs
            checked = replace(params, start_direction=d, roll_rad=roll, curve_length_m=length, end_tangent_weight=w)
            trusted = ik._with_knobs(params, knobs)
            np.testing.assert_allclose(trusted.start_direction, checked.start_direction, rtol=0, atol=1e-15)
            others = [f for f in fields(IKParameters) if f.name != "start_direction"]
            assert all(getattr(trusted, f.name) == getattr(checked, f.name) for f in others)


def test_compiled_first_pass_gives_the_python_steps_answer(chain20):
    # The first pass runs compiled; the same setting through the Python steps (solve_with on its first-start
    # root) must give the same joints.
    from hyperik.kinematics import solver as ik

    ps, ks = random_reachable_targets(chain20, 25, seed=21)
    for p, k in zip(ps, ks):
        target = Target(p, k)
        fast = solve(chain20, target)
        assert fast.success
        if fast.parameters.root != 0:
            continue  # solved in the second pass (another root), which runs the Python steps anyway
        params = IKParameters(
            start_direction=fast.parameters.start_direction, roll_rad=fast.parameters.roll_rad,
            curve_length_m=fast.parameters.curve_length_m, end_tangent_weight=fast.parameters.end_tangent_weight,
        )
        slow = ik._attempt(chain20, target, params, None, ik.FIRST)
        assert slow.success, slow.reason
        np.testing.assert_allclose(fast.q_rad, slow.q_rad, atol=1e-9)


def test_regression_a_target_no_backbone_reaches_says_so_after_both_passes():
    # Every setting failed its coefficient solve in both passes, and the result still gave the first pass's
    # "the first start reaches no backbone coefficients", although all 28 starts had been tried.
    chain = Chain(64, 1.5 / 32)
    rng = np.random.default_rng([20170601, 64])
    q = rng.uniform(-np.pi / 4, np.pi / 4, size=(100, 64))[34]
    pose = forward_kinematics(chain, q)
    r = solve(chain, Target(pose.p_base_tip, pose.k_base_tip))
    assert not r.success
    assert r.failure is Failure.BACKBONE
    assert "first start" not in r.reason and "no backbone coefficients reach the target" in r.reason
