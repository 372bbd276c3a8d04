"""The backbone joints below U_M, compiled: one-link fits, equivalent links and the rho adjustment.

Positions follow :mod:`hyperik.kinematics.layout`: ``pts`` (M+1, 3) holds U1 at the origin, T at M and U_M at M-1 on entry;
:func:`fit_down` fills the one-link fits (down to position ``top``) and the equivalent-link joints (positions
``2g`` for g = G-1 .. 1) by first crossings (:func:`hyperik.kinematics.crossing.crossing_below`) down the sampled backbone.
:func:`fit_adjusted` does the rho adjustment: rho_2..rho_G shifted by a common Delta until rho_1 = |U1 U3| / L
equals its target, a Brent root-find on Delta inside brackets found on a grid of ``DELTA_GRID`` points.
"""

from __future__ import annotations

import numpy as np

from hyperik.jit import njit
from hyperik.kinematics.crossing import fit_joint, longest_segment

DELTA_GRID = 9
DELTA_XTOL = 1e-13
DELTA_RTOL = 4 * np.finfo(float).eps
DELTA_MAXITER = 100
ROOT_TOL = 1e-7

# fit_adjusted outcomes
FOUND = 0  # rho_1 equals its target
NEAREST = 1  # no Delta gives the target: the grid Delta whose rho_1 is nearest it inside [sqrt 2, 2]
FIT_FAILED = 2  # the backbone ran out at every Delta
RHO_OUT = 3  # fits exist but rho_1 lies outside [sqrt 2, 2] at all of them


@njit
def fit_down(
    curve: np.ndarray, pts: np.ndarray, link_length_m: float, top: int, n_groups: int, rho_m: np.ndarray,
    tail_only: bool,
) -> tuple[int, float]:
    """Fill ``pts`` (M+1, 3) in place; returns (0 or the 1-based U-joint where the curve ran out, the curve
    position of the last joint fitted).  ``rho_m`` (G-1,): rho_2..rho_G in metres; ``tail_only`` stops after
    the one-link fits."""
    step = longest_segment(curve)
    joint, pos = _fit_one_links(curve, pts, link_length_m, top, step)
    if joint != 0 or tail_only:
        return joint, pos
    return _fit_groups(curve, pts, n_groups, rho_m, 0.0, 1.0, pos, step)


@njit
def _fit_one_links(
    curve: np.ndarray, pts: np.ndarray, link_length_m: float, top: int, step_m: float
) -> tuple[int, float]:
    """The one-link fits below U_M down to position ``top``: (0 or the failing U-joint, last curve position);
    ``step_m`` is the curve's :func:`hyperik.kinematics.crossing.longest_segment`."""
    m = pts.shape[0] - 1
    pos = float(curve.shape[0] - 1) - 1e-9
    for j in range(m - 2, max(top, 1) - 1, -1):
        hit = fit_joint(curve, pts, j, j + 1, link_length_m, pos, step_m)
        if hit < 0:
            return j + 1, pos
        pos = hit
    return 0, pos


@njit
def _fit_groups(
    curve: np.ndarray, pts: np.ndarray, n_groups: int, rho: np.ndarray, delta: float, scale_m: float, pos: float,
    step_m: float,
) -> tuple[int, float]:
    """The equivalent-link joints (positions 2g, g = G-1 .. 1) below curve position ``pos``, the link of group
    g + 1 ``(rho[g - 1] + delta) * scale_m`` metres long."""
    for g in range(n_groups - 1, 0, -1):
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
def _residual(
    delta: float, curve: np.ndarray, tail: np.ndarray, tail_pos: float, link_length_m: float, n_groups: int,
    rho0: np.ndarray, rho_target: float, out: np.ndarray, step_m: float,
) -> tuple[float, int]:
    """rho_1 - target for the shift ``delta`` (NaN where the fit fails), the failing joint; fills ``out``.
    ``tail`` (M+1, 3) holds the one-link fits (the same at every Delta), ``tail_pos`` the curve position of
    the last of them."""
    out[:] = tail
    joint, _ = _fit_groups(curve, out, n_groups, rho0, delta, link_length_m, tail_pos, step_m)
    if joint != 0:
        return np.nan, joint
    return leftover_rho(out, n_groups, link_length_m) - rho_target, 0


@njit
def fit_adjusted(
    curve: np.ndarray, base: np.ndarray, link_length_m: float, top: int, n_groups: int, rho0: np.ndarray,
    rho_target: float, rho_min: float, rho_max: float, lo: float, hi: float,
) -> tuple[int, float, np.ndarray, int]:
    """The rho adjustment on Delta in [lo, hi]: (outcome, Delta, points (M+1, 3), failing joint).

    ``base`` (M+1, 3) holds U1, U_M and T; the outcome is one of FOUND, NEAREST, FIT_FAILED, RHO_OUT (points
    are only meaningful for the first two; the joint only for FIT_FAILED, the first grid point's)."""
    pts = np.empty_like(base)
    tail = base.copy()
    step = longest_segment(curve)
    joint, tail_pos = _fit_one_links(curve, tail, link_length_m, top, step)
    if joint != 0:
        return FIT_FAILED, np.nan, pts, joint  # (at every Delta: the one-link fits do not depend on it)
    grid = np.linspace(lo, hi, DELTA_GRID)
    vals = np.empty(DELTA_GRID)
    joints = np.zeros(DELTA_GRID, dtype=np.int64)
    fits = np.empty((DELTA_GRID, base.shape[0], 3))
    # The grid is evaluated point by point, each bracket root-found as soon as both its ends are known: the
    # first bracket (in grid order) with a root is the answer, as if the whole grid had been evaluated first.
    vals[0], joints[0] = _residual(grid[0], curve, tail, tail_pos, link_length_m, n_groups, rho0, rho_target, fits[0], step)
    for i in range(DELTA_GRID - 1):
        vals[i + 1], joints[i + 1] = _residual(
            grid[i + 1], curve, tail, tail_pos, link_length_m, n_groups, rho0, rho_target, fits[i + 1], step
        )
        if np.isfinite(vals[i]) and np.isfinite(vals[i + 1]) and vals[i] * vals[i + 1] <= 0:
            d = _brent(grid[i], grid[i + 1], vals[i], vals[i + 1], curve, tail, tail_pos, link_length_m, n_groups,
                       rho0, rho_target, pts, step)
            f, _ = _residual(d, curve, tail, tail_pos, link_length_m, n_groups, rho0, rho_target, pts, step)
            if np.isfinite(f) and abs(f) < ROOT_TOL:
                return FOUND, d, pts, 0
    best = -1
    for i in range(DELTA_GRID):
        inside = np.isfinite(vals[i]) and rho_min <= vals[i] + rho_target <= rho_max
        if inside and (best < 0 or abs(vals[i]) < abs(vals[best])):
            best = i
    if best >= 0:
        return NEAREST, grid[best], fits[best].copy(), 0
    for i in range(DELTA_GRID):
        if joints[i] == 0:
            return RHO_OUT, np.nan, pts, 0
    return FIT_FAILED, np.nan, pts, joints[0]


@njit
def _brent(
    xa: float, xb: float, fa: float, fb: float, curve: np.ndarray, tail: np.ndarray, tail_pos: float,
    link_length_m: float, n_groups: int, rho0: np.ndarray, rho_target: float, work: np.ndarray, step_m: float,
) -> float:
    """Brent's root-find of the Delta residual on the bracket [xa, xb] (values fa, fb there); a failed fit
    inside the bracket counts as the value at xa."""
    xpre, xcur, fpre, fcur = xa, xb, fa, fb
    if fpre == 0.0:
        return xpre
    if fcur == 0.0:
        return xcur
    xblk = fblk = spre = scur = 0.0
    for _ in range(DELTA_MAXITER):
        if fpre != 0.0 and fcur != 0.0 and (fpre < 0.0) != (fcur < 0.0):
            xblk, fblk = xpre, fpre
            spre = scur = xcur - xpre
        if abs(fblk) < abs(fcur):
            xpre, xcur, xblk = xcur, xblk, xcur
            fpre, fcur, fblk = fcur, fblk, fcur
        tol = 0.5 * (DELTA_XTOL + DELTA_RTOL * abs(xcur))
        sbis = 0.5 * (xblk - xcur)
        if fcur == 0.0 or abs(sbis) < tol:
            return xcur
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
        f, _ = _residual(xcur, curve, tail, tail_pos, link_length_m, n_groups, rho0, rho_target, work, step_m)
        fcur = f if np.isfinite(f) else fa
    return xcur


# fit_odd outcomes
FIT_OK = 0
FIT_RAN_OUT = 1  # the backbone ran out (at the joint returned)
FIT_NO_RHO = 2  # no rho adjustment brings rho_1 into [sqrt 2, 2]
FIT_LEFTOVER_OUT = 3  # rho_1 (the leftover) lies outside [sqrt 2, 2]
FIT_NOT_ONE_LINK = 4  # no equivalent link: |U1 U2| is not one link
RHO_MARGIN = 1e-6


@njit
def fit_odd(
    curve: np.ndarray, base: np.ndarray, link_length_m: float, top: int, n_groups: int, rho0: np.ndarray,
    rho_target: float, rho_adjust: bool, rho_min: float, rho_max: float,
) -> tuple[int, float, np.ndarray, int, float]:
    """All the backbone joints for the set rho (with the rho adjustment where ``rho_adjust`` and G >= 2):
    (outcome FIT_*, Delta, points (M+1, 3), the joint where the backbone ran out, rho_1).

    ``base`` (M+1, 3) holds U1, U_M and T (it is not changed)."""
    m = base.shape[0] - 1
    delta = 0.0
    if n_groups >= 2 and rho_adjust:
        # Keep off the ends of the range: rho = 2 L is the straight, singular pair whose arm angle means nothing.
        lo = rho_min - np.min(rho0) + RHO_MARGIN
        hi = rho_max - np.max(rho0) - RHO_MARGIN
        outcome, delta, pts, joint = fit_adjusted(
            curve, base, link_length_m, top, n_groups, rho0, rho_target, rho_min, rho_max, lo, hi
        )
        if outcome == FIT_FAILED:
            return FIT_RAN_OUT, np.nan, pts, joint, np.nan
        if outcome == RHO_OUT:
            return FIT_NO_RHO, np.nan, pts, 0, np.nan
    else:
        pts = base.copy()
        joint, _ = fit_down(curve, pts, link_length_m, top, n_groups, rho0 * link_length_m, False)
        if joint != 0:
            return FIT_RAN_OUT, np.nan, pts, joint, np.nan
    leftover = leftover_rho(pts, n_groups, link_length_m)
    if n_groups >= 1 and not rho_min - 1e-12 <= leftover <= rho_max:
        return FIT_LEFTOVER_OUT, delta, pts, 0, leftover
    if n_groups == 0 and abs(leftover - 1.0) > 1e-9 * max(1.0, m):
        return FIT_NOT_ONE_LINK, delta, pts, 0, leftover
    return FIT_OK, delta, pts, 0, leftover
