"""Brent's root-finding on a bracket, compiled, driven by its caller (reverse communication):

    state = brent_state(xa, xb, fa, fb)
    while brent_step(state, xtol):
        brent_value(state, f(state[X]))
    root = state[X]
"""

from __future__ import annotations

import numpy as np

from hyperik.jit import njit

XTOL = 1e-13
RTOL = 4 * np.finfo(float).eps
MAXITER = 100
X = 1  # the state's current point: the next to evaluate, or the root
_XPRE, _XCUR, _FPRE, _FCUR, _XBLK, _FBLK, _SPRE, _SCUR, _FA, _STEPS = range(10)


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
