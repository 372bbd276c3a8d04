import numpy as np

from hyperik.kinematics import backbone as bb
from hyperik.kinematics.linalg import solve


def _end_tangents(c: np.ndarray) -> np.ndarray:
    """The unit tangents (2, 3) at s = 0 and s = 1 of a finely sampled curve."""
    pts = bb.sample_curve(c, 1.0, 100_000)
    ends = np.array([pts[1] - pts[0], pts[-1] - pts[-2]])
    return ends / np.linalg.norm(ends, axis=1)[:, None]


def test_paper_modes_start_and_end_along_plus_y():
    c = np.array([0.7, -1.1, 0.4, 0.0, 0.0])
    np.testing.assert_allclose(_end_tangents(c), [[0, 1, 0], [0, 1, 0]], atol=1e-4)


def test_end_direction_modes_set_the_end_tangent():
    tau = np.array([0.3, -0.5, 0.8])
    tau /= np.linalg.norm(tau)
    e_phi, e_mu = bb.end_coefficients(tau)
    u = _end_tangents(np.array([0.7, -1.1, 0.4, e_phi, e_mu]))
    np.testing.assert_allclose(u[0], [0, 1, 0], atol=1e-4)
    np.testing.assert_allclose(u[1], tau, atol=1e-4)


def test_end_point_jacobian_matches_finite_differences():
    rng = np.random.default_rng(0)
    for _ in range(5):
        c = np.concatenate([rng.uniform(-2, 2, 3), rng.uniform(-1, 1, 2)])
        x, jac = bb.end_point_jacobian(c, 1.3)
        np.testing.assert_allclose(x, bb.end_point(c, 1.3), atol=1e-14)
        h = 1e-6
        for k in range(3):
            dc = np.zeros(5)
            dc[k] = h
            fd = (bb.end_point(c + dc, 1.3) - bb.end_point(c - dc, 1.3)) / (2 * h)
            np.testing.assert_allclose(jac[:, k], fd, atol=1e-8)


def test_solved_coefficients_reach_the_target_and_are_ordered_by_energy():
    target = np.array([0.4, 0.6, -0.3])
    roots = bb.solve_coefficients(target, 1.2, 0.3, -0.2)
    assert roots.shape[0] >= 1
    np.testing.assert_allclose(bb.end_point(roots, 1.2), np.broadcast_to(target, (roots.shape[0], 3)), atol=1e-9)
    np.testing.assert_allclose(roots[:, 3:], np.broadcast_to([0.3, -0.2], (roots.shape[0], 2)))
    energy = bb.bending_energy(roots)
    assert np.all(np.diff(energy) >= 0)


def test_no_root_when_the_target_is_beyond_the_curve_length():
    assert bb.solve_coefficients(np.array([0.0, 2.0, 0.0]), 1.0).shape[0] == 0


def test_sampled_curve_agrees_with_quadrature_and_has_the_curve_length():
    c = np.array([1.0, 0.5, -0.3, 0.4, 0.2])
    pts = bb.sample_curve(c, 0.9, 512)
    np.testing.assert_allclose(pts[0], 0.0)
    np.testing.assert_allclose(pts[-1], bb.end_point(c, 0.9), atol=1e-12)
    arc = np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1))
    assert 0.9 * (1 - 1e-4) < arc <= 0.9 + 1e-12


def test_compiled_small_solves_match_numpy_including_a_zero_pivot():
    rng = np.random.default_rng(3)
    mats = [rng.normal(size=(k, k)) for k in (3, 5) for _ in range(20)]
    mats.append(np.array([[0.0, 1.0, 2.0], [1.0, 0.0, 3.0], [4.0, -3.0, 8.0]]))  # needs a row swap
    for a in mats:
        b = rng.normal(size=a.shape[0])
        np.testing.assert_allclose(solve(a, b), np.linalg.solve(a, b), rtol=1e-10, atol=1e-12)


def test_first_start_root_is_among_all_roots():
    target = np.array([0.4, 0.6, -0.3])
    first = bb.solve_coefficients(target, 1.2, 0.3, -0.2, starts=np.zeros((1, 3)))
    roots = bb.solve_coefficients(target, 1.2, 0.3, -0.2)
    assert first.shape[0] == 1
    assert np.min(np.max(np.abs(roots - first[0]), axis=1)) < 1e-9


def test_first_roots_equal_one_start_solves_row_by_row():
    rng = np.random.default_rng(5)
    targets = rng.uniform(-0.5, 0.5, (12, 3)) + np.array([0.0, 0.6, 0.0])
    lengths = np.linalg.norm(targets, axis=1) * rng.uniform(1.05, 1.6, 12)
    ends = rng.uniform(-1, 1, (12, 2))
    starts = rng.uniform(-1.5, 1.5, (12, 3))
    c = np.concatenate([starts, ends], axis=1)
    roots, found = bb.first_roots(c, targets, lengths, bb.rules(256))
    assert found.any() and not found.all()
    for i in range(12):
        alone = bb.solve_coefficients(targets[i], lengths[i], ends[i, 0], ends[i, 1], starts=starts[i : i + 1])
        assert found[i] == (alone.shape[0] == 1)
        if found[i]:
            np.testing.assert_allclose(roots[i], alone[0], atol=1e-12)
