"""The backbone joints below U_M, compiled: one-link fits, equivalent links and the rho adjustment.

``pts`` (M+1, 3) holds U1, U_M and T (:mod:`hyperik.kinematics.layout`) on entry; the joints below are fitted
by first crossings down the sampled backbone.  The rho adjustment shifts rho_2..rho_G by a common Delta until
rho_1 = |U1 U3| / L equals its target: Brent's method in the first bracket of a ``DELTA_GRID``-point grid.
"""

from __future__ import annotations

import numpy as np

from hyperik.jit import njit
from hyperik.kinematics.crossing import fit_joint, longest_segment
from hyperik.kinematics.outcome import Outcome
from hyperik.kinematics.parameters import RHO_MAX, RHO_MIN, ArmShape

DELTA_GRID = 9
ROOT_TOL = 1e-7
RHO_MARGIN = 1e-6  # the adjusted rho keep this far (in L) inside [sqrt 2, 2]
ADJUSTED = 1  # the detail of a RHO outcome where the rho adjustment found no Delta
# Brent's method (scipy's brentq), driven by its caller: state = brent_state(xa, xb, fa, fb), then while
# brent_step(state, xtol): brent_value(state, f(state[X])); the root is state[X].
XTOL = 1e-13
RTOL = 4 * np.finfo(float).eps
MAXITER = 100
X = 1  # the state's current point: the next to evaluate, or the root
_XPRE, _XCUR, _FPRE, _FCUR, _XBLK, _FBLK, _SPRE, _SCUR, _FA, _STEPS = range(10)


@njit
def fit_down(curve: np.ndarray, pts: np.ndarray, link_length_m: float, top: int, rho_m: np.ndarray) -> tuple[int, float]:
    """Fill ``pts`` (M+1, 3) with the one-link fits and the joints of links ``rho_m`` (G-1,) m: (0 or the
    1-based U-joint where the curve ran out, the curve position of the last joint fitted)."""
    step = longest_segment(curve)
    joint, pos = fit_one_links(curve, pts, link_length_m, top, step)
    if joint != 0 or rho_m.shape[0] == 0:
        return joint, pos
    return fit_groups(curve, pts, rho_m, 0.0, 1.0, pos, step)


@njit
def fit_one_links(
    curve: np.ndarray, pts: np.ndarray, link_length_m: float, top: int, step_m: float
) -> tuple[int, float]:
    """The one-link fits below U_M down to ``top``: (0 or the failing U-joint, last curve position)."""
    m = pts.shape[0] - 1
    pos = float(curve.shape[0] - 1) - 1e-9
    for j in range(m - 2, max(top, 1) - 1, -1):
        hit = fit_joint(curve, pts, j, j + 1, link_length_m, pos, step_m)
        if hit < 0:
            return j + 1, pos
        pos = hit
    return 0, pos


@njit
def fit_groups(
    curve: np.ndarray, pts: np.ndarray, rho: np.ndarray, delta: float, scale_m: float, pos: float, step_m: float
) -> tuple[int, float]:
    """The equivalent-link joints (positions 2g, g = G-1 .. 1) below curve position ``pos``, link g + 1
    ``(rho[g - 1] + delta) * scale_m`` m long."""
    for g in range(rho.shape[0], 0, -1):
        hit = fit_joint(curve, pts, 2 * g, 2 * g + 2, (rho[g - 1] + delta) * scale_m, pos, step_m)
        if hit < 0:
            return 2 * g + 1, pos
        pos = hit
    return 0, pos


@njit
def leftover_rho(pts: np.ndarray, n_groups: int, link_length_m: float) -> float:
    """rho_1 = |U1 U3| / L (G >= 1), or |U1 U2| / L where no equivalent link exists."""
    p = pts[2 if n_groups >= 1 else 1]
    return np.sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]) / link_length_m


@njit
def _residual(delta: float, ctx: tuple, out: np.ndarray) -> tuple[float, int]:
    """(rho_1 - target, NaN where the fit fails; the failing joint) at ``delta``, fitted into ``out``;
    ``ctx`` = (curve, one-link fits, their curve position, L, rho0, rho_target, step)."""
    curve, tail, tail_pos, link_length_m, rho0, rho_target, step_m = ctx
    out[:] = tail
    joint, _ = fit_groups(curve, out, rho0, delta, link_length_m, tail_pos, step_m)
    if joint != 0:
        return np.nan, joint
    return leftover_rho(out, rho0.shape[0] + 1, link_length_m) - rho_target, 0


@njit
def fit_adjusted(
    curve: np.ndarray, base: np.ndarray, link_length_m: float, top: int, shape: ArmShape, lo: float, hi: float
) -> tuple[int, float, np.ndarray, int]:
    """The rho adjustment on Delta in [lo, hi]: (outcome, Delta, points (M+1, 3), failing joint).  SOLVED:
    rho_1 on target, else the grid Delta nearest it inside [sqrt 2, 2]; FIT: no fit at any Delta (the first
    grid point's joint); RHO: rho_1 outside [sqrt 2, 2] at every fit, the nearest kept."""
    pts = np.empty_like(base)
    tail = base.copy()
    step = longest_segment(curve)
    joint, tail_pos = fit_one_links(curve, tail, link_length_m, top, step)
    if joint != 0:
        return Outcome.FIT, np.nan, pts, joint  # (at every Delta)
    grid = np.linspace(lo, hi, DELTA_GRID)
    vals = np.empty(DELTA_GRID)
    joints = np.zeros(DELTA_GRID, dtype=np.int64)
    fits = np.empty((DELTA_GRID, base.shape[0], 3))
    rho0, rho_target = shape.rho0, shape.rho_target
    # each bracket root-found as soon as both its ends are known: the first with a root is the answer
    ctx = (curve, tail, tail_pos, link_length_m, rho0, rho_target, step)
    vals[0], joints[0] = _residual(grid[0], ctx, fits[0])
    for i in range(DELTA_GRID - 1):
        vals[i + 1], joints[i + 1] = _residual(grid[i + 1], ctx, fits[i + 1])
        if bracket(vals[i], vals[i + 1]):
            state = brent_state(grid[i], grid[i + 1], vals[i], vals[i + 1])
            while brent_step(state, XTOL):
                brent_value(state, _residual(state[X], ctx, pts)[0])
            f, _ = _residual(state[X], ctx, pts)
            if np.isfinite(f) and abs(f) < ROOT_TOL:
                return Outcome.SOLVED, state[X], pts, 0
    best = -1
    for i in range(DELTA_GRID):
        inside = np.isfinite(vals[i]) and RHO_MIN <= vals[i] + rho_target <= RHO_MAX
        if inside and (best < 0 or abs(vals[i]) < abs(vals[best])):
            best = i
    if best >= 0:
        return Outcome.SOLVED, grid[best], fits[best].copy(), 0
    nearest, miss = -1, np.inf  # the fit whose rho_1 comes nearest [sqrt 2, 2]
    for i in range(DELTA_GRID):
        if joints[i] == 0:
            rho1 = vals[i] + rho_target
            off = max(RHO_MIN - rho1, 0.0) + max(rho1 - RHO_MAX, 0.0)
            if off < miss:
                nearest, miss = i, off
    if nearest >= 0:
        return Outcome.RHO, grid[nearest], fits[nearest].copy(), 0
    return Outcome.FIT, np.nan, pts, joints[0]


@njit
def fit_odd(
    curve: np.ndarray, base: np.ndarray, link_length_m: float, top: int, shape: ArmShape
) -> tuple[int, float, np.ndarray, int, float]:
    """All the backbone joints (the rho adjusted where ``shape.rho_adjust`` and G >= 2): (outcome, Delta,
    points (M+1, 3), joint, rho_1), the detail and value of :mod:`hyperik.kinematics.attempt`."""
    m = base.shape[0] - 1
    n_groups = shape.psi.shape[0]
    delta = 0.0
    if n_groups >= 2 and shape.rho_adjust:
        # off the ends: rho = 2 L is the straight pair whose arm angle means nothing
        lo = RHO_MIN - np.min(shape.rho0) + RHO_MARGIN
        hi = RHO_MAX - np.max(shape.rho0) - RHO_MARGIN
        outcome, delta, pts, joint = fit_adjusted(curve, base, link_length_m, top, shape, lo, hi)
        if outcome == Outcome.RHO:
            return outcome, delta, pts, ADJUSTED, leftover_rho(pts, n_groups, link_length_m)
        if outcome != Outcome.SOLVED:
            return outcome, np.nan, pts, joint, np.nan
    else:
        pts = base.copy()
        joint, _ = fit_down(curve, pts, link_length_m, top, shape.rho0 * link_length_m)
        if joint != 0:
            return Outcome.FIT, np.nan, pts, joint, np.nan
    leftover = leftover_rho(pts, n_groups, link_length_m)
    if n_groups >= 1 and not RHO_MIN - 1e-12 <= leftover <= RHO_MAX:
        return Outcome.RHO, delta, pts, 0, leftover
    if n_groups == 0 and abs(leftover - 1.0) > 1e-9 * max(1.0, m):
        return Outcome.FIT, delta, pts, 0, leftover
    return Outcome.SOLVED, delta, pts, 0, leftover


@njit
def bracket(fa: float, fb: float) -> bool:
    """Whether ``fa``, ``fb`` at an interval's ends bracket a root (finite, opposite signs or a zero)."""
    return np.isfinite(fa) and np.isfinite(fb) and fa * fb <= 0


@njit
def brent_state(xa: float, xb: float, fa: float, fb: float) -> np.ndarray:
    """The state (10,) of Brent's method on [xa, xb], where the equation takes the values ``fa``, ``fb``."""
    s = np.zeros(10)
    s[_XPRE], s[_XCUR], s[_FPRE], s[_FCUR], s[_FA] = xa, xb, fa, fb, fa
    if fa == 0.0:
        s[_XCUR], s[_FCUR] = xa, 0.0
    return s


@njit
def brent_value(s: np.ndarray, value: float) -> None:
    """The equation's value at the current point (one not finite counts as the first end's)."""
    s[_FCUR] = value if np.isfinite(value) else s[_FA]


@njit
def brent_step(s: np.ndarray, xtol: float) -> bool:
    """One step of scipy's ``brentq`` to ``xtol + RTOL |x|``: True where ``s[X]`` is the next point to
    evaluate, False where it is the root (or ``MAXITER`` steps are made)."""
    if s[_STEPS] >= MAXITER:
        return False
    s[_STEPS] += 1
    xpre, xcur, fpre, fcur = s[_XPRE], s[_XCUR], s[_FPRE], s[_FCUR]
    xblk, fblk, spre, scur = s[_XBLK], s[_FBLK], s[_SPRE], s[_SCUR]
    if fpre != 0.0 and fcur != 0.0 and (fpre < 0.0) != (fcur < 0.0):
        xblk, fblk = xpre, fpre
        spre = scur = xcur - xpre
    if abs(fblk) < abs(fcur):
        xpre, xcur, xblk = xcur, xblk, xcur
        fpre, fcur, fblk = fcur, fblk, fcur
    tol = 0.5 * (xtol + RTOL * abs(xcur))
    sbis = 0.5 * (xblk - xcur)
    done = fcur == 0.0 or abs(sbis) < tol
    if not done:
        if abs(spre) > tol and abs(fcur) < abs(fpre):
            if xpre == xblk:
                stry = -fcur * (xcur - xpre) / (fcur - fpre)
            else:
                dpre = (fpre - fcur) / (xpre - xcur)
                dblk = (fblk - fcur) / (xblk - xcur)
                stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
            if 2 * abs(stry) < min(abs(spre), 3 * abs(sbis) - tol):
                spre, scur = scur, stry
            else:
                spre = scur = sbis
        else:
            spre = scur = sbis
        xpre, fpre = xcur, fcur
        xcur += scur if abs(scur) > tol else (tol if sbis > 0 else -tol)
    s[_XPRE], s[_XCUR], s[_FPRE], s[_FCUR] = xpre, xcur, fpre, fcur
    s[_XBLK], s[_FBLK], s[_SPRE], s[_SCUR] = xblk, fblk, spre, scur
    return not done
