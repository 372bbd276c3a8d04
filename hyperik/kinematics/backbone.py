"""The mode-function backbone curve (paper section 4.2, eqs. 1-4) and the solve for its coefficients.

In the backbone frame {XYZ} the unit tangent is ``u = (sin phi cos mu, cos phi cos mu, sin mu)`` and the curve is
``X(s) = l * integral_0^s u(sigma) d sigma`` for s in [0, 1], l the curve length.  The paper's three modes

    phi(s) = a1 sin(2 pi s) + a2 (1 - cos 2 pi s),    mu(s) = a3 (1 - cos 2 pi s)

start and end along +Y whatever the coefficients.  hyperik adds two end-direction modes with the weight
``w(s) = sin^2(pi s / 2)`` (0 at s = 0, 1 at s = 1, flat at both ends):

    phi(s) += e_phi w(s),    mu(s) += e_mu w(s)

so the curve can arrive along any chosen end tangent ``(sin e_phi cos e_mu, cos e_phi cos e_mu, sin e_mu)``.
With ``e_phi = e_mu = 0`` it is the paper's backbone.  The end coefficients are set from the wanted end
tangent; a1..a3 are then solved from ``X(1) = target`` by Newton's method from several starts at once.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hyperik.jit import njit


def _gauss_legendre(count: int) -> tuple[np.ndarray, np.ndarray]:
    nodes, weights = np.polynomial.legendre.leggauss(count)
    return 0.5 * (nodes + 1.0), 0.5 * weights


# 64 points integrate the backbone to ~1e-14 for coefficients up to 8 rad; 16 points drive the Newton
# iterations (relative errors ~1e-5 at coefficients of 1.5 rad, 3e-3 at 3 rad), which 64 points then polish.
# Measured against 32 points: the same outcome for every setting of the first pass on 300 targets at 12, 20 and
# 40 DOF, the same coverage (3 x 1000 targets, 13 x 100 from 12 to 200 DOF), joint angles within 3e-11 rad,
# the Newton iterations at half the cost.
GL_S, GL_W = _gauss_legendre(64)
_COARSE_S, _COARSE_W = _gauss_legendre(16)
COEFF_BOUND_RAD = 8.0
# A Newton start is abandoned when its error has not fallen by 3% over 3 iterations (damped steps that make no
# headway wander until the iteration limit otherwise: measured, 9,000 of 10,000 starts never converge).
PROGRESS = 0.97
# Roots closer than this (max norm, rad) are the same root.
ROOT_DEDUP = 1e-6
PROGRESS_WINDOW = 3


@dataclass(frozen=True)
class ModeCoefficients:
    """Mode coefficients (rad): the paper's a1, a2, a3 and the end-direction pair e_phi, e_mu."""

    a1: float
    a2: float
    a3: float
    e_phi: float = 0.0
    e_mu: float = 0.0

    def as_array(self) -> np.ndarray:
        return np.array([self.a1, self.a2, self.a3, self.e_phi, self.e_mu])


def mode_angles(coeffs: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """phi(s), mu(s) for coefficient rows ``coeffs`` (..., 5) at parameters ``s`` (S,): each (..., S)."""
    c = np.asarray(coeffs, dtype=float)[..., None]
    two_pi_s = 2 * np.pi * s
    w = np.sin(0.5 * np.pi * s) ** 2
    one_minus_cos = 1 - np.cos(two_pi_s)
    phi = c[..., 0, :] * np.sin(two_pi_s) + c[..., 1, :] * one_minus_cos + c[..., 3, :] * w
    mu = c[..., 2, :] * one_minus_cos + c[..., 4, :] * w
    return phi, mu


def tangent(phi: np.ndarray, mu: np.ndarray) -> np.ndarray:
    """Unit tangent (..., 3) in the backbone frame from the angles phi, mu (...)."""
    cm = np.cos(mu)
    return np.stack([np.sin(phi) * cm, np.cos(phi) * cm, np.sin(mu)], axis=-1)


def end_direction_coefficients(tau_bb: np.ndarray) -> tuple[float, float]:
    """(e_phi, e_mu) that make the backbone end along the unit vector ``tau_bb`` (3,) of the backbone frame."""
    return end_coefficients(np.asarray(tau_bb, dtype=float))


@njit
def end_coefficients(tau_bb: np.ndarray) -> tuple[float, float]:
    """:func:`end_direction_coefficients`, compiled."""
    tau = tau_bb / np.sqrt(tau_bb[0] ** 2 + tau_bb[1] ** 2 + tau_bb[2] ** 2)
    e_mu = np.arcsin(min(max(tau[2], -1.0), 1.0))
    e_phi = np.arctan2(tau[0], tau[1]) if np.hypot(tau[0], tau[1]) > 1e-12 else 0.0
    return e_phi, e_mu


def end_point(coeffs: np.ndarray, length_m: float) -> np.ndarray:
    """X(1) (..., 3) in the backbone frame by 64-point Gauss-Legendre quadrature."""
    phi, mu = mode_angles(coeffs, GL_S)
    return length_m * np.einsum("...sk,s->...k", tangent(phi, mu), GL_W)



def end_point_jacobian(
    coeffs: np.ndarray, length_m: float, nodes: np.ndarray = GL_S, weights: np.ndarray = GL_W
) -> tuple[np.ndarray, np.ndarray]:
    """X(1) (..., 3) and its Jacobian (..., 3, 3) with respect to a1, a2, a3 (quadrature ``nodes``,
    ``weights`` on [0, 1], default 64-point Gauss-Legendre): :func:`end_point_and_jacobian`, the evaluation
    the Newton solve makes, for every row of ``coeffs`` (..., 5)."""
    c = np.asarray(coeffs, dtype=float)
    rows = c.reshape(-1, 5)
    m1, m2, w_end, _ = _modes(np.asarray(nodes, dtype=float), np.asarray(weights, dtype=float))
    wl = np.asarray(weights, dtype=float) * length_m
    x = np.empty((rows.shape[0], 3))
    jac = np.empty((rows.shape[0], 3, 3))
    for i, row in enumerate(rows):
        x[i], jac[i] = end_point_and_jacobian(row[0], row[1], row[2], row[3], row[4], m1, m2, w_end, wl)
    return x.reshape(c.shape[:-1] + (3,)), jac.reshape(c.shape[:-1] + (3, 3))


@njit
def end_point_and_jacobian(
    a1: float, a2: float, a3: float, e_phi: float, e_mu: float, m1: np.ndarray, m2: np.ndarray,
    w_end: np.ndarray, wl: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """X(1) (3,) and dX(1)/d(a1, a2, a3) (3, 3) by the quadrature whose nodes carry the mode values ``m1``,
    ``m2``, ``w_end`` and whose weights times the curve length are ``wl``."""
    x = np.empty(3)
    jac = np.empty((3, 3))
    _end_point_and_jacobian_into(a1, a2, a3, e_phi, e_mu, m1, m2, w_end, wl, x, jac)
    return x, jac


@njit
def _end_point_and_jacobian_into(
    a1: float, a2: float, a3: float, e_phi: float, e_mu: float, m1: np.ndarray, m2: np.ndarray,
    w_end: np.ndarray, wl: np.ndarray, x: np.ndarray, jac: np.ndarray,
) -> None:
    """:func:`end_point_and_jacobian` into ``x`` (3,) and ``jac`` (3, 3): the Newton loop allocates nothing."""
    x0 = x1 = x2 = 0.0
    j00 = j01 = j10 = j11 = j02 = j12 = j22 = 0.0
    for k in range(m1.shape[0]):
        phi = a1 * m1[k] + a2 * m2[k] + e_phi * w_end[k]
        mu = a3 * m2[k] + e_mu * w_end[k]
        sp, cp, sm, cm = np.sin(phi), np.cos(phi), np.sin(mu), np.cos(mu)
        spcm, cpcm = sp * cm * wl[k], cp * cm * wl[k]
        x0 += spcm
        x1 += cpcm
        x2 += sm * wl[k]
        j00 += cpcm * m1[k]
        j10 -= spcm * m1[k]
        j01 += cpcm * m2[k]
        j11 -= spcm * m2[k]
        j02 -= sp * sm * wl[k] * m2[k]
        j12 -= cp * sm * wl[k] * m2[k]
        j22 += cm * wl[k] * m2[k]
    x[0], x[1], x[2] = x0, x1, x2
    jac[0, 0], jac[0, 1], jac[0, 2] = j00, j01, j02
    jac[1, 0], jac[1, 1], jac[1, 2] = j10, j11, j12
    jac[2, 0], jac[2, 1], jac[2, 2] = 0.0, 0.0, j22


def default_starts() -> np.ndarray:
    """(27, 3) starting guesses for a1..a3: every combination of 0 and +/-1.5 rad (a fresh copy).

    Measured on 100 random targets at 12, 20 and 40 DOF: the same coverage as a 75-start grid with values up
    to +/-2.5 rad, in half the time.
    """
    return _DEFAULT_STARTS.copy()


def _grid_starts() -> np.ndarray:
    vals = np.array([0.0, -1.5, 1.5])
    return np.stack(np.meshgrid(vals, vals, vals, indexing="ij"), axis=-1).reshape(-1, 3)


@njit
def _newton_rows(
    c: np.ndarray, targets: np.ndarray, lengths_m: np.ndarray, m1: np.ndarray, m2: np.ndarray,
    w_end: np.ndarray, weights: np.ndarray, iters: int, tol_rel: float, stall_rel: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Damped Newton on a1..a3 of every row of ``c`` (S, 5), compiled; each row runs on its own, towards its
    own target ``targets[i]`` (3,) with its own curve length ``lengths_m[i]``.

    The quadrature is given by its mode values at the nodes, ``m1 = sin 2 pi s``, ``m2 = 1 - cos 2 pi s``,
    ``w_end = sin^2(pi s / 2)``, and its weights.  Tolerances are relative to each row's curve length:
    ``tol_m = tol_rel * l``, ``stall_m = stall_rel * l``.  Returns the rows after the
    iterations, per row the iteration at which it converged to ``tol_m`` (-1: dropped or not converged), and
    per row the number of residual evaluations made.
    With ``stall_m > 0`` a row is dropped once it has not cut its error by ``PROGRESS`` over the last
    ``PROGRESS_WINDOW`` iterations, and from half the iterations on whenever its error exceeds ``stall_m``.
    """
    rows = c.copy()
    n_rows = rows.shape[0]
    n_nodes = m1.shape[0]
    converged_at = np.full(n_rows, -1, dtype=np.int64)
    evaluations = np.zeros(n_rows, dtype=np.int64)
    history = np.empty(PROGRESS_WINDOW)
    r = np.empty(3)
    x = np.empty(3)
    jac = np.empty((3, 3))
    step = np.empty(3)
    wl = np.empty(n_nodes)
    for i in range(n_rows):
        a1, a2, a3, e_phi, e_mu = rows[i, 0], rows[i, 1], rows[i, 2], rows[i, 3], rows[i, 4]
        length_m = lengths_m[i]
        target = targets[i]
        tol_m = tol_rel * length_m
        stall_m = stall_rel * length_m
        for k in range(n_nodes):
            wl[k] = weights[k] * length_m
        history[:] = np.inf
        for it in range(iters):
            evaluations[i] += 1
            _end_point_and_jacobian_into(a1, a2, a3, e_phi, e_mu, m1, m2, w_end, wl, x, jac)
            r[0], r[1], r[2] = x[0] - target[0], x[1] - target[1], x[2] - target[2]
            err = np.sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2])
            if err < tol_m:
                converged_at[i] = it
                break
            if stall_m > 0.0:
                if not err < PROGRESS * history[0]:
                    break
                if it >= iters // 2 and not err < stall_m:
                    break
            for h in range(PROGRESS_WINDOW - 1):
                history[h] = history[h + 1]
            history[PROGRESS_WINDOW - 1] = err
            det = jac[2, 2] * (jac[0, 0] * jac[1, 1] - jac[0, 1] * jac[1, 0])
            if not abs(det) > 1e-14 * length_m**3:
                break
            step[0], step[1], step[2] = -r[0], -r[1], -r[2]
            _solve3_into(jac, step)
            norm = np.sqrt(step[0] ** 2 + step[1] ** 2 + step[2] ** 2)
            if norm > 0.5:
                step *= 0.5 / norm
            a1 += step[0]
            a2 += step[1]
            a3 += step[2]
            rows[i, 0], rows[i, 1], rows[i, 2] = a1, a2, a3
            if abs(a1) > COEFF_BOUND_RAD or abs(a2) > COEFF_BOUND_RAD or abs(a3) > COEFF_BOUND_RAD:
                break
    return rows, converged_at, evaluations


@njit
def _solve3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """x (3,) with ``a x = b`` for a (3, 3) by Gaussian elimination with partial pivoting."""
    x = b.copy()
    _solve3_into(a.copy(), x)
    return x


@njit
def _solve3_into(m: np.ndarray, x: np.ndarray) -> None:
    """:func:`_solve3` in place: ``m`` (3, 3) is overwritten by its elimination, ``x`` (3,) by the solution."""
    for col in range(3):
        piv = col
        for row in range(col + 1, 3):
            if abs(m[row, col]) > abs(m[piv, col]):
                piv = row
        if piv != col:
            for k in range(3):
                m[col, k], m[piv, k] = m[piv, k], m[col, k]
            x[col], x[piv] = x[piv], x[col]
        for row in range(col + 1, 3):
            f = m[row, col] / m[col, col]
            for k in range(col, 3):
                m[row, k] -= f * m[col, k]
            x[row] -= f * x[col]
    for row in range(2, -1, -1):
        acc = x[row]
        for k in range(row + 1, 3):
            acc -= m[row, k] * x[k]
        x[row] = acc / m[row, row]


def _modes(nodes: np.ndarray, weights: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    return np.sin(2 * np.pi * nodes), 1 - np.cos(2 * np.pi * nodes), np.sin(0.5 * np.pi * nodes) ** 2, weights


# (m1, m2, w_end, weights) of the 16-point rule the Newton iterations use and of the 64-point polish
COARSE_MODES = _modes(_COARSE_S, _COARSE_W)
FINE_MODES = _modes(GL_S, GL_W)


_DEFAULT_STARTS = _grid_starts()


def _newton(
    c: np.ndarray, target: np.ndarray, length_m: float, modes: tuple, iters: int, tol_m: float,
    stall_m: float | None = None,
) -> np.ndarray:
    """The rows of ``c`` (S, 5) that converge to ``tol_m``, in the order they converged (then row order)."""
    m1, m2, w_end, weights = modes
    n = c.shape[0]
    rows, at, _ = _newton_rows(
        np.ascontiguousarray(c, dtype=float), np.tile(np.asarray(target, dtype=float), (n, 1)),
        np.full(n, float(length_m)), m1, m2, w_end, weights, int(iters), tol_m / length_m,
        -1.0 if stall_m is None else stall_m / length_m,
    )
    ok = np.flatnonzero(at >= 0)
    return rows[ok[np.argsort(at[ok], kind="stable")]]


def first_roots(
    targets_bb: np.ndarray, lengths_m: np.ndarray, end_coeffs: np.ndarray, starts: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """One Newton start per problem, C problems at once: target ``targets_bb`` (C, 3) m, curve length
    ``lengths_m`` (C,), (e_phi, e_mu) ``end_coeffs`` (C, 2), start ``starts`` (C, 3).  Returns the roots
    (C, 5) and which were found (C,); each row is what :func:`solve_coefficients` gives from that start alone.
    """
    c = np.ascontiguousarray(np.concatenate([starts, end_coeffs], axis=1), dtype=float)
    return first_roots_rows(
        c, np.ascontiguousarray(targets_bb, dtype=float), np.ascontiguousarray(lengths_m, dtype=float),
        *COARSE_MODES, *FINE_MODES,
    )


@njit
def first_roots_rows(
    c: np.ndarray, targets: np.ndarray, lengths_m: np.ndarray, cm1: np.ndarray, cm2: np.ndarray,
    cw: np.ndarray, cweights: np.ndarray, fm1: np.ndarray, fm2: np.ndarray, fw: np.ndarray,
    fweights: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`first_roots`, compiled: rows ``c`` (C, 5) are the starts with their end coefficients; the
    coarse and the fine quadrature are given by their mode values and weights."""
    coarse, at, _ = _newton_rows(c, targets, lengths_m, cm1, cm2, cw, cweights, 30, 1e-6, 1e-2)
    ok = np.flatnonzero(at >= 0)
    found = np.zeros(c.shape[0], dtype=np.bool_)
    roots = np.full(c.shape, np.nan)
    if ok.size:
        fine, at_fine, _ = _newton_rows(
            coarse[ok], targets[ok], lengths_m[ok], fm1, fm2, fw, fweights, 6, 1e-12, -1.0
        )
        for j in range(ok.size):
            if at_fine[j] >= 0:
                roots[ok[j]] = fine[j]
                found[ok[j]] = True
    return roots, found


def solve_coefficients(
    target_bb: np.ndarray,
    length_m: float,
    e_phi: float = 0.0,
    e_mu: float = 0.0,
    starts: np.ndarray | None = None,
    tol_m: float | None = None,
) -> np.ndarray:
    """All distinct roots (R, 5) of ``X(1) = target_bb`` found by damped Newton from ``starts`` (S, 3).

    Newton runs on a 16-point quadrature, then polishes on the 64-point one to ``tol_m`` (default 1e-12 of the
    curve length).  Rows are ordered by bending energy ``integral (phi'^2 + mu'^2) ds`` (the gentlest curve
    first); an empty array when no start converged.  ``target_bb`` (3,) is in the backbone frame, metres.
    """
    a = np.array(default_starts() if starts is None else starts, dtype=float).reshape(-1, 3)
    c = np.concatenate([a, np.tile([e_phi, e_mu], (a.shape[0], 1))], axis=1)
    target = np.asarray(target_bb, dtype=float)
    tol = 1e-12 * length_m if tol_m is None else tol_m
    coarse = _newton(c, target, length_m, COARSE_MODES, 30, 1e-6 * length_m, stall_m=1e-2 * length_m)
    if coarse.shape[0] == 0:
        return coarse
    # Deduplicate before the polish: many starts find the same root.
    coarse = _unique_rows(coarse, 1e-4)
    roots = _newton(coarse, target, length_m, FINE_MODES, 6, tol)
    if roots.shape[0] == 0:
        return roots
    roots = _unique_rows(roots[np.argsort(bending_energy(roots), kind="stable")], ROOT_DEDUP)
    return roots


def _unique_rows(rows: np.ndarray, tol: float) -> np.ndarray:
    keep: list[np.ndarray] = []
    for row in rows:
        if all(np.max(np.abs(row - k)) > tol for k in keep):
            keep.append(row)
    return np.array(keep)


def bending_energy(coeffs: np.ndarray) -> np.ndarray:
    """integral_0^1 (phi'(s)^2 + mu'(s)^2) ds for coefficient rows (..., 5): (...)."""
    c = np.asarray(coeffs, dtype=float)[..., None]
    s = GL_S
    dphi = (
        c[..., 0, :] * 2 * np.pi * np.cos(2 * np.pi * s)
        + c[..., 1, :] * 2 * np.pi * np.sin(2 * np.pi * s)
        + c[..., 3, :] * 0.5 * np.pi * np.sin(np.pi * s)
    )
    dmu = c[..., 2, :] * 2 * np.pi * np.sin(2 * np.pi * s) + c[..., 4, :] * 0.5 * np.pi * np.sin(np.pi * s)
    return np.einsum("...s,s->...", dphi**2 + dmu**2, GL_W)


def sample_curve(coeffs: np.ndarray, length_m: float, samples: int = 1024) -> np.ndarray:
    """The backbone as a polyline (samples+1, 3) in its own frame, X(0) = 0, at s = j / samples.

    Each interval is integrated with 3-point Gauss-Legendre, so the polyline vertices lie on the curve to
    quadrature accuracy.
    """
    return _polyline(np.asarray(coeffs, dtype=float), float(length_m), *interval_rule(int(samples)))


_INTERVAL_RULES: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = {}


def interval_rule(samples: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Mode values m1, m2, w_end (samples, 3) at the 3-point Gauss-Legendre nodes of every interval, and the
    node weights (3,) scaled to an interval."""
    if samples not in _INTERVAL_RULES:
        g, gw = np.polynomial.legendre.leggauss(3)
        h = 1.0 / samples
        nodes = (np.arange(samples)[:, None] + 0.5 * (g[None, :] + 1)) * h
        m1, m2, w_end, _ = _modes(nodes, gw)
        _INTERVAL_RULES[samples] = (m1, m2, w_end, 0.5 * h * gw)
    return _INTERVAL_RULES[samples]


@njit
def _polyline(
    c: np.ndarray, length_m: float, m1: np.ndarray, m2: np.ndarray, w_end: np.ndarray, weights: np.ndarray
) -> np.ndarray:
    return polyline_in_frame(c, length_m, np.eye(3), m1, m2, w_end, weights)


@njit
def polyline_in_frame(
    c: np.ndarray, length_m: float, R: np.ndarray, m1: np.ndarray, m2: np.ndarray, w_end: np.ndarray,
    weights: np.ndarray,
) -> np.ndarray:
    """The sampled curve (K+1, 3) m of coefficients ``c`` (5,), integrated in the backbone frame by the interval
    rule (:func:`interval_rule`) and mapped by ``R`` (3, 3) as it goes (``R`` = identity: the backbone frame)."""
    samples = m1.shape[0]
    pts = np.zeros((samples + 1, 3))
    bx = by = bz = 0.0
    for j in range(samples):
        sx = sy = sz = 0.0
        for q in range(weights.shape[0]):
            phi = c[0] * m1[j, q] + c[1] * m2[j, q] + c[3] * w_end[j, q]
            mu = c[2] * m2[j, q] + c[4] * w_end[j, q]
            cm = np.cos(mu)
            sx += weights[q] * np.sin(phi) * cm
            sy += weights[q] * np.cos(phi) * cm
            sz += weights[q] * np.sin(mu)
        bx, by, bz = bx + length_m * sx, by + length_m * sy, bz + length_m * sz
        for r in range(3):
            pts[j + 1, r] = R[r, 0] * bx + R[r, 1] * by + R[r, 2] * bz
    return pts
