import numpy as np
import pytest

from hyperik.errors import InvalidInputError
from hyperik.kinematics import IKParameters, Target, solve
from hyperik.kinematics.arm_angles import group_parameters
from hyperik.kinematics.batch import solve_batch
from hyperik.kinematics.chain import Chain, forward_kinematics
from hyperik.kinematics.layout import Layout
from hyperik.kinematics.outcome import Outcome
from hyperik.kinematics.parameters import row_norms
from hyperik.kinematics.problem import build_problem, first_pass_of
from hyperik.kinematics.result import pose_errors


def _targets(chain, count, seed):
    rng = np.random.default_rng(seed)
    q = rng.uniform(-np.pi / 4, np.pi / 4, size=(count, chain.dof))
    pose = forward_kinematics(chain, q)
    return pose.p_base_tip, pose.k_base_tip


def test_batch_equals_one_solve_per_target_and_checks_itself():
    chain = Chain(20, 0.15)
    p, k = _targets(chain, 12, seed=4)
    batch = solve_batch(chain, p, k)
    assert batch.q_rad.shape == (12, 20) and batch.success.shape == (12,)
    assert batch.found and batch.success_rate == 1.0
    assert batch.check(chain, p, k) <= 1e-9
    for i in range(12):
        single = solve(chain, Target(p[i], k[i]))
        np.testing.assert_array_equal(batch.q_rad[i], single.q_rad)
        assert batch.attempts[i] == single.attempts


def test_unsolved_rows_hold_nan_and_say_why():
    chain = Chain(12, 0.1)
    p = np.array([[0.3, 0.1, 0.0], [5.0, 0.0, 0.0]])  # the second is out of reach
    k = np.array([[1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    batch = solve_batch(chain, p, k)
    assert not batch.success[1] and np.all(np.isnan(batch.q_rad[1]))
    assert "out of reach" in batch.results[1].reason
    assert not batch.found


def test_a_solved_row_that_misses_its_target_fails_the_check():
    chain = Chain(12, 0.1)
    p, k = _targets(chain, 3, seed=9)
    batch = solve_batch(chain, p, k)
    assert batch.found
    with pytest.raises(AssertionError, match="target 0"):
        batch.check(chain, p + np.array([1e-6, 0.0, 0.0]), k)


def test_bad_rows_are_named():
    chain = Chain(12, 0.1)
    p, k = _targets(chain, 4, seed=3)
    p_bad = p.copy()
    p_bad[2, 1] = np.nan
    with pytest.raises(InvalidInputError, match="p_base_tip: row 2 must be a finite"):
        solve_batch(chain, p_bad, k)
    k_bad = k.copy()
    k_bad[3] = 0.0
    with pytest.raises(InvalidInputError, match="k_base_tip: row 3 must be a non-zero"):
        solve_batch(chain, p, k_bad)


def test_batch_directions_are_normalized_as_a_target_normalizes_them():
    rng = np.random.default_rng(5)
    k = rng.normal(size=(200, 3)) * rng.uniform(1e-3, 1e3, size=(200, 1))
    norms = row_norms(k)
    assert all(norms[i] == np.linalg.norm(k[i]) for i in range(200))
    for i in range(200):
        np.testing.assert_array_equal(Target(np.zeros(3), k[i]).k_base_tip, k[i] / norms[i])


def test_bad_shapes_are_named():
    chain = Chain(12, 0.1)
    with pytest.raises(InvalidInputError, match="p_base_tip"):
        solve_batch(chain, np.zeros((3, 2)), np.zeros((3, 2)))
    with pytest.raises(InvalidInputError, match="k_base_tip"):
        solve_batch(chain, np.zeros((3, 3)), np.zeros((2, 3)))


def test_batch_results_equal_single_solves_in_every_field_that_describes_the_answer():
    chain = Chain(40, 1.5 / 20)
    p, k = _targets(chain, 15, seed=2)
    batch = solve_batch(chain, p, k, IKParameters(psi_rad=0.3))
    for i in range(15):
        single = solve(chain, Target(p[i], k[i]), IKParameters(psi_rad=0.3))
        b = batch.results[i]
        assert b.success == single.success and b.attempts == single.attempts
        np.testing.assert_array_equal(b.q_rad, single.q_rad)
        np.testing.assert_array_equal(b.parameters.rho, single.parameters.rho)
        assert b.parameters.backbone == single.parameters.backbone


def test_the_compiled_first_pass_hands_over_the_library_check_and_the_measured_parameters():
    chain = Chain(20, 0.15)
    p, k = _targets(chain, 15, seed=9)
    problem = build_problem(chain, IKParameters(psi_rad=0.3))
    answers = first_pass_of(p, k, None, problem, problem, True)
    done = answers.outcome == Outcome.SOLVED
    assert done.sum() >= 12
    layout = Layout(chain.n_ujoints)
    for i in np.flatnonzero(done):
        pos_err, dir_err = pose_errors(chain, Target(p[i], k[i]), answers.q[i])
        assert answers.check[i, 0] == pytest.approx(pos_err, abs=1e-15)
        assert answers.check[i, 1] == pytest.approx(dir_err, abs=1e-15)
        assert answers.check[i, 2] == np.max(np.abs(answers.q[i]))
        np.testing.assert_allclose(forward_kinematics(chain, answers.q[i]).p_base_points, answers.points[i],
                                   atol=1e-12)
        psi = np.full(layout.n_groups, 0.3)
        want_psi, want_rho = group_parameters(answers.points[i], psi, layout.top, chain.link_length_m)
        np.testing.assert_array_equal(answers.psi[i], want_psi)
        np.testing.assert_array_equal(answers.rho[i], want_rho)
    assert np.all(np.isnan(answers.check[~done]))


def test_the_first_pass_arguments_follow_each_parameters_object():
    # 300 parameter sets in turn (more than the cache of built problems holds): every answer has its own psi.
    chain = Chain(20, 0.15)
    p, k = _targets(chain, 1, seed=2)
    target = Target(p[0], k[0])
    for psi in np.linspace(-0.5, 0.5, 300):
        r = solve(chain, target, IKParameters(psi_rad=float(psi)))
        assert r.success
        np.testing.assert_array_equal(r.parameters.psi_rad[:-1], np.full(Layout(10).n_groups, psi))


def test_regression_the_first_pass_takes_strided_rows_of_targets():
    # The columns of a stack of 4x4 poses are strided views: the compiled first pass refused them with a numba
    # TypingError ("reshape() supports contiguous array only") before its inputs were made contiguous.
    chain = Chain(20, 0.15)
    rng = np.random.default_rng(4)
    T = forward_kinematics(chain, rng.uniform(-np.pi / 4, np.pi / 4, size=(3, 20))).T_base_frame[:, -1]
    p, k = T[:, :3, 3], T[:, :3, 0]
    assert not p.flags.c_contiguous
    problem = build_problem(chain, IKParameters())
    answers = first_pass_of(p[1:2], k[1:2], None, problem, problem, True)
    assert answers.outcome[0] == Outcome.SOLVED
    np.testing.assert_allclose(forward_kinematics(chain, answers.q[0]).p_base_tip, p[1], atol=1e-9)
