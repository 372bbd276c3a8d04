"""Time parameterization: limits on dense finite differences, node rows, rest, failures, both modes."""

from __future__ import annotations

import numpy as np
import pytest
import toppra.algorithm

from hyperik.errors import HyperikError, InvalidInputError
from hyperik.planning.timing import TimingError, TimingOptions, time_parameterize
from hyperik.planning.trajectory import TimedTrajectory, evaluate, joint_limit_excess_rad


def _random_path(seed: int, nodes: int, dof: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    q = rng.uniform(-1.2, 1.2, (nodes, dof))
    return q, rng.uniform(0.5, 2.0, dof), rng.uniform(1.0, 4.0, dof)


def _finite_differences(traj: TimedTrajectory, per_interval: int = 20) -> tuple[np.ndarray, np.ndarray]:
    """Max |dq| and |ddq| (each (n,)) by central differences of positions on a dense uniform time grid."""
    count = max(20_000, per_interval * traj.gridpoints)
    t = np.linspace(traj.t_s[0], traj.t_s[-1], count)
    h = t[1] - t[0]
    q, _, _ = evaluate(traj, t)
    dq = (q[2:] - q[:-2]) / (2 * h)
    ddq = (q[2:] - 2 * q[1:-1] + q[:-2]) / h**2
    return np.abs(dq).max(axis=0), np.abs(ddq).max(axis=0)


@pytest.mark.parametrize("dof", [12, 20])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_toppra_keeps_dense_finite_differences_within_one_percent_of_the_limits(seed, dof):
    q, vmax, amax = _random_path(seed, 4 + seed, dof)
    traj = time_parameterize(q, vmax, amax, sample_hz=50.0)
    v_fd, a_fd = _finite_differences(traj)
    assert np.all(v_fd <= 1.01 * vmax)
    assert np.all(a_fd <= 1.01 * amax)
    # the reported ratios are the achieved ones, and the time-optimal result saturates a limit somewhere
    assert traj.max_velocity_ratio == pytest.approx(np.max(v_fd / vmax), rel=2e-3)
    assert traj.max_acceleration_ratio == pytest.approx(np.max(a_fd / amax), rel=5e-3)
    assert max(traj.max_velocity_ratio, traj.max_acceleration_ratio) > 0.98
    assert traj.max_velocity_ratio <= 1.0 + 1e-9 and traj.max_acceleration_ratio <= 1.0 + 1e-9


@pytest.mark.parametrize("v_scale, a_scale", [(1e-2, 1.0), (1.0, 1e-6), (1e3, 1e-2), (1e4, 1e8)])
def test_limits_of_any_size_give_the_same_motion_rescaled_in_time(v_scale, a_scale):
    q, vmax, amax = _random_path(9, 5, 12)
    reference = time_parameterize(q, vmax, amax, sample_hz=1.0)
    traj = time_parameterize(q, vmax * v_scale, amax * a_scale, sample_hz=1e-3)
    v_fd, a_fd = _finite_differences(traj)
    assert np.all(v_fd <= 1.01 * vmax * v_scale) and np.all(a_fd <= 1.01 * amax * a_scale)
    if a_scale == v_scale**2:  # the same problem in another time unit: the same motion, k times faster
        assert traj.duration_s == pytest.approx(reference.duration_s / v_scale, rel=1e-9)
        assert np.allclose(traj.velocity_ratio, reference.velocity_ratio, rtol=1e-9)


def test_rows_at_node_times_equal_the_nodes_and_rows_follow_the_sample_rate():
    q, vmax, amax = _random_path(7, 5, 20)
    hz = 40.0
    traj = time_parameterize(q, vmax, amax, sample_hz=hz)
    assert np.array_equal(traj.t_s[traj.node_rows], traj.node_times_s)
    assert np.allclose(traj.q_rad[traj.node_rows], q, atol=1e-12, rtol=0)
    assert traj.node_times_s[0] == 0.0 and traj.node_times_s[-1] == traj.t_s[-1]
    assert np.all(np.diff(traj.node_times_s) > 0)
    samples = np.setdiff1d(traj.t_s, traj.node_times_s)
    assert np.allclose(samples * hz, np.round(samples * hz), atol=1e-6)
    assert np.all(np.diff(traj.t_s) <= 1.0 / hz + 1e-12)
    assert traj.q_rad.shape == traj.dq_rad_s.shape == traj.ddq_rad_s2.shape == (traj.t_s.size, 20)
    q_eval, dq_eval, _ = evaluate(traj, traj.t_s)
    assert np.allclose(q_eval, traj.q_rad, atol=1e-12) and np.allclose(dq_eval, traj.dq_rad_s, atol=1e-12)


def test_starts_and_ends_at_rest():
    q, vmax, amax = _random_path(3, 4, 12)
    traj = time_parameterize(q, vmax, amax)
    assert np.allclose(traj.dq_rad_s[[0, -1]], 0.0, atol=1e-12)
    q_out, dq_out, ddq_out = evaluate(traj, [-1.0, traj.duration_s + 1.0])
    assert np.allclose(q_out, q[[0, -1]], atol=1e-12)
    assert np.all(dq_out == 0.0) and np.all(ddq_out == 0.0)
    # just after the start the arm has barely moved: no jump in velocity
    _, dq_early, _ = evaluate(traj, [1e-6 * traj.duration_s])
    assert np.max(np.abs(dq_early) / vmax) < 1e-3


def test_toppra_returning_none_becomes_timing_error(monkeypatch):
    monkeypatch.setattr(toppra.algorithm.TOPPRA, "compute_trajectory", lambda self, *a, **k: None)
    q, vmax, amax = _random_path(0, 4, 12)
    with pytest.raises(TimingError, match="toppra found no time parameterization") as info:
        time_parameterize(q, vmax, amax)
    assert isinstance(info.value, HyperikError)


def test_limits_must_be_positive():
    q, vmax, amax = _random_path(0, 3, 12)
    vmax[4] = 0.0
    with pytest.raises(InvalidInputError, match="max_velocity_rad_s"):
        time_parameterize(q, vmax, amax)


@pytest.mark.parametrize(
    "make, merged",
    [
        (lambda q: np.insert(q, 2, q[2], axis=0), (3,)),  # exact duplicate in the middle
        (lambda q: np.vstack([q, q[-1]]), (5,)),  # duplicate at the end
        (lambda q: np.vstack([q[0], q[0] + 1e-9, q]), (1, 2)),  # near-duplicates at the start
        (lambda q: np.insert(q, 2, q[2] + 1e-4, axis=0), ()),  # close, but kept
    ],
)
def test_duplicated_and_near_duplicate_waypoints(make, merged):
    base, vmax, amax = _random_path(4, 5, 12)
    q = make(base)
    traj = time_parameterize(q, vmax, amax)
    assert traj.merged_nodes == merged
    assert np.allclose(traj.q_rad[traj.node_rows], q, atol=1e-8)
    for i in merged:
        assert traj.node_rows[i] == traj.node_rows[i - 1]
    v_fd, a_fd = _finite_differences(traj)
    assert np.all(v_fd <= 1.01 * vmax) and np.all(a_fd <= 1.01 * amax)


def test_waypoints_that_all_coincide_give_the_arm_at_rest():
    q = np.tile(np.linspace(-0.5, 0.5, 12), (3, 1))
    traj = time_parameterize(q, 1.0, 1.0)
    assert traj.duration_s == 0.0 and traj.merged_nodes == (1, 2)
    assert np.array_equal(traj.q_rad[traj.node_rows], q)


def test_coarse_grid_is_refined_and_a_capped_grid_is_slowed_down_instead():
    q, vmax, amax = _random_path(5, 8, 12)
    coarse = TimingOptions(gridpoints_per_segment=1, min_gridpoints=2)
    refined = time_parameterize(q, vmax, amax, options=coarse)
    assert refined.gridpoints > 7 * 4 + 1  # more than the first grid (4 intervals per segment)
    capped = time_parameterize(
        q, vmax, amax, options=TimingOptions(gridpoints_per_segment=1, min_gridpoints=2, max_gridpoints=2)
    )
    assert capped.gridpoints == 7 * 4 + 1 and capped.time_scale > 1.0
    for traj in (refined, capped):
        v_fd, a_fd = _finite_differences(traj, per_interval=200)
        assert np.all(v_fd <= 1.01 * vmax) and np.all(a_fd <= 1.01 * amax)
    assert capped.duration_s > refined.duration_s


def test_spline_overshoot_of_joint_limits_is_reported():
    # joint 0 holds 1 rad between the middle nodes: the spline bulges past it; joint 1 moves steadily
    q = np.array([[0.0, 0.0], [1.0, 0.5], [1.0, 1.0], [0.0, 1.5]])
    for traj in (
        time_parameterize(q, 1.0, 1.0),
        time_parameterize(q, 1.0, 1.0, mode="schedule", node_times_s=[0.0, 1.0, 2.0, 3.0]),
    ):
        dense, _, _ = evaluate(traj, np.linspace(traj.t_s[0], traj.t_s[-1], 20_001))
        excess = joint_limit_excess_rad(traj, [1.0, 1.5])
        assert excess[0] > 0.01 and excess[1] == 0.0
        assert excess[0] == pytest.approx(np.abs(dense[:, 0]).max() - 1.0, abs=1e-6)
        assert np.allclose(traj.max_abs_q_rad, np.abs(dense).max(axis=0), atol=1e-6)
        assert np.all(joint_limit_excess_rad(traj, 2.0) == 0.0)


def test_schedule_reproduces_node_times_and_reports_ratios_above_one_when_too_fast():
    q, _, _ = _random_path(6, 4, 20)
    times = np.array([0.0, 5.0, 10.0, 20.0])
    vmax, amax = 0.2, 0.05
    traj = time_parameterize(q, vmax, amax, sample_hz=10.0, mode="schedule", node_times_s=times)
    assert np.array_equal(traj.node_times_s, times)
    assert np.array_equal(traj.t_s[traj.node_rows], times)
    assert np.allclose(traj.q_rad[traj.node_rows], q, atol=1e-12)
    assert np.allclose(traj.dq_rad_s[[0, -1]], 0.0, atol=1e-12)
    assert traj.max_velocity_ratio > 1.0 and traj.max_acceleration_ratio > 1.0
    v_fd, a_fd = _finite_differences(traj)
    assert np.allclose(traj.velocity_ratio, v_fd / vmax, rtol=1e-4)
    assert np.allclose(traj.acceleration_ratio, a_fd / amax, rtol=1e-3)
    # the same schedule run k times slower: velocity ratios / k, acceleration ratios / k^2
    slow = time_parameterize(q, vmax, amax, mode="schedule", node_times_s=3.0 * times)
    assert np.allclose(slow.velocity_ratio, traj.velocity_ratio / 3.0, rtol=1e-9)
    assert np.allclose(slow.acceleration_ratio, traj.acceleration_ratio / 9.0, rtol=1e-9)


def test_schedule_within_limits_reports_ratios_below_one():
    q = np.array([[0.0, 0.0], [0.1, -0.1], [0.2, 0.0]])
    traj = time_parameterize(q, 1.0, 1.0, mode="schedule", node_times_s=[1.0, 3.0, 5.0])
    assert traj.t_s[0] == 1.0 and traj.duration_s == 4.0
    assert 0.0 < traj.max_velocity_ratio < 1.0 and 0.0 < traj.max_acceleration_ratio < 1.0


def test_same_input_gives_the_same_output():
    q, vmax, amax = _random_path(8, 6, 20)
    a = time_parameterize(q, vmax, amax)
    b = time_parameterize(q.copy(), vmax.copy(), amax.copy())
    for name in ("t_s", "q_rad", "dq_rad_s", "ddq_rad_s2", "node_times_s", "velocity_ratio"):
        assert np.array_equal(getattr(a, name), getattr(b, name))


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"q_nodes_rad": np.zeros((1, 4))}, "q_nodes_rad"),
        ({"max_acceleration_rad_s2": np.ones(3)}, "max_acceleration_rad_s2"),
        ({"sample_hz": 0.0}, "sample_hz"),
        ({"node_times_s": [0.0, 1.0]}, "node_times_s"),
        ({"mode": "schedule"}, "node_times_s"),
        ({"mode": "schedule", "node_times_s": [0.0, 0.0]}, "node_times_s"),
        ({"mode": "fastest"}, "mode"),
    ],
)
def test_invalid_input_names_the_field(kwargs, field):
    args = {"q_nodes_rad": np.zeros((2, 4)) + [[0.0], [1.0]], "max_velocity_rad_s": 1.0}
    args["max_acceleration_rad_s2"] = 1.0
    args.update(kwargs)
    with pytest.raises(InvalidInputError, match=field):
        time_parameterize(**args)


def test_result_arrays_are_read_only():
    traj = time_parameterize(np.array([[0.0, 0.0], [1.0, 0.5]]), 1.0, 1.0)
    with pytest.raises(ValueError):
        traj.q_rad[0, 0] = 1.0
