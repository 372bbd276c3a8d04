import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from hyperik.kinematics.crossing import at_distance, first_crossing_below


def _helix(samples=400):
    s = np.linspace(0, 1, samples + 1)
    return np.stack([0.3 * np.cos(4 * s), 0.3 * np.sin(4 * s), s], axis=1)


def test_crossing_is_on_the_sphere_and_below_the_start():
    curve = _helix()
    centre = curve[-1]
    point, pos = first_crossing_below(curve, centre, 0.25, curve.shape[0] - 1)
    assert abs(np.linalg.norm(point - centre) - 0.25) < 1e-12
    assert pos < curve.shape[0] - 1
    # it is the first crossing: every vertex above it is inside the sphere
    above = curve[int(np.ceil(pos)) :]
    assert np.all(np.linalg.norm(above - centre, axis=1) <= 0.25 + 1e-12)


def test_one_link_trap_the_trivial_root_at_the_end_is_skipped():
    # A straight backbone ending at T; U_M = T - L k sits one link from T, so |X(1) - U_M| = L at s = 1.
    curve = np.stack([np.linspace(0, 1, 101), np.zeros(101), np.zeros(101)], axis=1)
    L = 0.1
    k = np.array([np.cos(0.4), np.sin(0.4), 0.0])
    u_m = curve[-1] - L * k
    point, pos = first_crossing_below(curve, u_m, L, curve.shape[0] - 1 - 1e-9)
    assert pos < 100 - 1
    assert abs(np.linalg.norm(point - u_m) - L) < 1e-12
    assert np.linalg.norm(point - curve[-1]) > 1e-3


def test_no_crossing_gives_none():
    curve = _helix()
    assert first_crossing_below(curve, curve[-1], 5.0, curve.shape[0] - 1) is None


def test_at_distance_is_exact():
    c = np.array([0.1, 0.2, 0.3])
    p = at_distance(c, np.array([1.0, -2.0, 0.5]), 0.15)
    assert abs(np.linalg.norm(p - c) - 0.15) < 1e-15


def test_crossing_beyond_the_scan_window_is_found():
    # a straight curve of 1000 vertices: the crossing lies 700 vertices below the start
    curve = np.stack([np.linspace(0, 1, 1001), np.zeros(1001), np.zeros(1001)], axis=1)
    point, pos = first_crossing_below(curve, curve[-1], 0.7, 1000)
    assert 1000 - pos > 600
    np.testing.assert_allclose(point, [0.3, 0, 0], atol=1e-12)
    assert abs(pos - 300) < 1e-9


def _scan_every_vertex(curve, centre, radius, start):
    """The crossing by reading every vertex from floor(start) down (the definition the skipping scan keeps)."""
    g = np.linalg.norm(curve - centre, axis=1) - radius
    j0 = int(np.floor(start))
    for j in range(j0 - 1, -1, -1):
        if g[j] == 0.0 or g[j + 1] * g[j] < 0:
            return j
    return None


@given(seed=st.integers(0, 10_000), radius=st.floats(0.01, 1.5), start_frac=st.floats(0.05, 1.0))
@settings(max_examples=300, deadline=None)
def test_the_skipping_scan_finds_the_crossing_a_vertex_by_vertex_scan_finds(seed, radius, start_frac):
    # A wiggly random polyline with uneven segments: skipping by |g| / longest segment never passes a crossing.
    rng = np.random.default_rng(seed)
    steps = rng.normal(size=(300, 3)) * rng.uniform(0.001, 0.05, size=(300, 1))
    curve = np.vstack([np.zeros(3), np.cumsum(steps, axis=0)])
    centre = curve[rng.integers(0, curve.shape[0])] + rng.normal(size=3) * 0.1
    start = start_frac * (curve.shape[0] - 1)
    want = _scan_every_vertex(curve, centre, radius, start)
    hit = first_crossing_below(curve, centre, radius, start)
    if want is None:
        assert hit is None
    else:
        assert hit is not None
        point, pos = hit
        assert want <= pos <= want + 1
        assert abs(np.linalg.norm(point - centre) - radius) < 1e-9
