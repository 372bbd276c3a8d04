"""The mode-function backbone curve (paper section 4.2, eqs. 1-4): its frame, its coefficients and its samples.

In the backbone frame {XYZ} the unit tangent is ``u = (sin phi cos mu, cos phi cos mu, sin mu)`` and the curve is
``X(s) = l * integral_0^s u(sigma) d sigma`` for s in [0, 1], l the curve length.  The paper's three modes

    phi(s) = a1 sin(2 pi s) + a2 (1 - cos 2 pi s),    mu(s) = a3 (1 - cos 2 pi s)

start and end along +Y whatever the coefficients.  hyperik adds two end-direction modes with the weight
``w(s) = sin^2(pi s / 2)`` (0 at s = 0, 1 at s = 1, flat at both ends):

    phi(s) += e_phi w(s),    mu(s) += e_mu w(s)

so the curve arrives along the end tangent ``(sin e_phi cos e_mu, cos e_phi cos e_mu, sin e_mu)`` (0, 0: the
paper's backbone).  The end coefficients are set from the wanted end tangent; a1..a3 are then solved from
``X(1) = target`` by Newton's method.
"""

from __future__ import annotations

from functools import lru_cache
from typing import NamedTuple

import numpy as np

from hyperik.jit import njit
from hyperik.kinematics.linalg import solve_into

COEFF_BOUND_RAD = 8.0
# A Newton start is abandoned when its error has not fallen by 3% over 3 iterations (measured, 9,000 of 10,000
# starts never converge).
PROGRESS = 0.97
PROGRESS_WINDOW = 3
ROOT_DEDUP = 1e-6  # roots closer than this (max norm, rad) are the same root
# The two Newton stages: iterations, tolerance and stall (relative to the curve length; below 0: none).
COARSE_ITERATIONS, COARSE_TOL_REL, COARSE_STALL_REL = 30, 1e-6, 1e-2
FINE_ITERATIONS, FINE_TOL_REL, FINE_STALL_REL = 6, 1e-12, -1.0


class Quadrature(NamedTuple):
    """A quadrature on [0, 1] by the mode values at its nodes, ``m1 = sin 2 pi s``, ``m2 = 1 - cos 2 pi s``,
    ``w_end = sin^2(pi s / 2)``, and its weights (for the curve's samples (K, 3) and (3,): one interval's)."""

    m1: np.ndarray
    m2: np.ndarray
    w_end: np.ndarray
    weights: np.ndarray


class Rules(NamedTuple):
    """The quadratures of a solve: Newton's ``coarse`` and ``fine`` rules, the curve's ``intervals``."""

    coarse: Quadrature
    fine: Quadrature
    intervals: Quadrature


def _quadrature(nodes: np.ndarray, weights: np.ndarray) -> Quadrature:
    return Quadrature(np.sin(2 * np.pi * nodes), 1 - np.cos(2 * np.pi * nodes), np.sin(0.5 * np.pi * nodes) ** 2, weights)


def gauss_legendre(count: int) -> Quadrature:
    """The ``count``-point Gauss-Legendre rule on [0, 1]."""
    nodes, weights = np.polynomial.legendre.leggauss(count)
    return _quadrature(0.5 * (nodes + 1.0), 0.5 * weights)


# 64 points integrate the backbone to ~1e-14 for coefficients up to 8 rad; 16 points drive the Newton
# iterations (measured against 32: the same outcomes and coverage at half the cost).
COARSE = gauss_legendre(16)
FINE = gauss_legendre(64)
_FINE_S = 0.5 * (np.polynomial.legendre.leggauss(64)[0] + 1.0)  # the fine rule's nodes on [0, 1]


@lru_cache(maxsize=16)
def interval_rule(samples: int) -> Quadrature:
    """3-point Gauss-Legendre on each of ``samples`` intervals of [0, 1]."""
    g, gw = np.polynomial.legendre.leggauss(3)
    h = 1.0 / samples
    nodes = (np.arange(samples)[:, None] + 0.5 * (g[None, :] + 1)) * h
    return _quadrature(nodes, 0.5 * h * gw)


@lru_cache(maxsize=16)
def rules(samples: int) -> Rules:
    return Rules(COARSE, FINE, interval_rule(samples))


@njit
def mode_angles(c: np.ndarray, m1: float, m2: float, w_end: float) -> tuple[float, float]:
    """phi, mu (rad) of ``c`` (5,) at a node's mode values: the one place the modes are written."""
    return c[0] * m1 + c[1] * m2 + c[3] * w_end, c[2] * m2 + c[4] * w_end


@njit
def tangent(phi: float, mu: float) -> tuple[float, float, float]:
    cm = np.cos(mu)
    return np.sin(phi) * cm, np.cos(phi) * cm, np.sin(mu)


@njit
def end_coefficients(tau_bb: np.ndarray) -> tuple[float, float]:
    """(e_phi, e_mu) that make the backbone end along the vector ``tau_bb`` (3,) of the backbone frame."""
    tau = tau_bb / np.sqrt(tau_bb[0] ** 2 + tau_bb[1] ** 2 + tau_bb[2] ** 2)
    e_mu = np.arcsin(min(max(tau[2], -1.0), 1.0))
    e_phi = np.arctan2(tau[0], tau[1]) if np.hypot(tau[0], tau[1]) > 1e-12 else 0.0
    return e_phi, e_mu


@njit
def frame(start_direction: np.ndarray, roll_rad: float) -> np.ndarray:
    """R_base_bb (3, 3), columns the backbone X, Y, Z in the base frame: Y the start tangent (3,); at roll 0,
    Z the part of +Z0 across it (+Y0 where it is along Z0); a roll turns X and Z right-handedly about Y."""
    y = start_direction / np.sqrt(start_direction[0] ** 2 + start_direction[1] ** 2 + start_direction[2] ** 2)
    zp = np.array([0.0, 0.0, 1.0]) - y[2] * y
    if np.sqrt(zp[0] ** 2 + zp[1] ** 2 + zp[2] ** 2) < 1e-6:
        zp = np.array([0.0, 1.0, 0.0]) - y[1] * y
    zp = zp / np.sqrt(zp[0] ** 2 + zp[1] ** 2 + zp[2] ** 2)
    x = np.array([y[1] * zp[2] - y[2] * zp[1], y[2] * zp[0] - y[0] * zp[2], y[0] * zp[1] - y[1] * zp[0]])
    c, s = np.cos(roll_rad), np.sin(roll_rad)
    R = np.empty((3, 3))
    R[:, 0] = c * x - s * zp
    R[:, 1] = y
    R[:, 2] = s * x + c * zp
    return R


@njit
def frame_problem(
    row: np.ndarray, k_base_tip: np.ndarray, p_base_tip: np.ndarray
) -> tuple[np.ndarray, float, float, np.ndarray]:
    """The coefficient problem of setting ``row`` (6,) for a target: R_base_bb (3, 3), (e_phi, e_mu) for the
    end tangent ``(1 - w) t0 + w k``, the target point in the backbone frame (3,)."""
    R = frame(row[0:3].copy(), row[3])
    t0 = R[:, 1]
    w = row[5]
    tau = (1 - w) * t0 + w * k_base_tip
    if np.sqrt(tau[0] ** 2 + tau[1] ** 2 + tau[2] ** 2) < 1e-6:
        tau = t0.copy()
    tau_bb = np.zeros(3)
    p_bb = np.zeros(3)
    for i in range(3):
        for j in range(3):
            tau_bb[i] += R[j, i] * tau[j]
            p_bb[i] += R[j, i] * p_base_tip[j]
    e_phi, e_mu = end_coefficients(tau_bb)
    return R, e_phi, e_mu, p_bb


def end_point_jacobian(
    coeffs: np.ndarray, length_m: float, quadrature: Quadrature = FINE
) -> tuple[np.ndarray, np.ndarray]:
    """X(1) (..., 3) and its Jacobian (..., 3, 3) in a1, a2, a3 of rows ``coeffs`` (..., 5), as Newton has."""
    c = np.asarray(coeffs, dtype=float)
    rows = np.ascontiguousarray(c.reshape(-1, 5))
    x, jac = np.empty((rows.shape[0], 3)), np.empty((rows.shape[0], 3, 3))
    for i in range(rows.shape[0]):
        end_point_and_jacobian_into(rows[i], quadrature, quadrature.weights * float(length_m), x[i], jac[i])
    return x.reshape(c.shape[:-1] + (3,)), jac.reshape(c.shape[:-1] + (3, 3))


def end_point(coeffs: np.ndarray, length_m: float) -> np.ndarray:
    """X(1) (..., 3) in the backbone frame (64-point Gauss-Legendre)."""
    return end_point_jacobian(coeffs, length_m)[0]


@njit
def end_point_and_jacobian_into(c: np.ndarray, q: Quadrature, wl: np.ndarray, x: np.ndarray, jac: np.ndarray) -> None:
    """X(1) into ``x`` (3,), dX(1)/d(a1, a2, a3) into ``jac`` (3, 3) of ``c`` (5,); ``wl``: weights * l."""
    x0 = x1 = x2 = 0.0
    j00 = j01 = j10 = j11 = j02 = j12 = j22 = 0.0
    for k in range(q.m1.shape[0]):
        phi, mu = mode_angles(c, q.m1[k], q.m2[k], q.w_end[k])
        sp, cp, sm, cm = np.sin(phi), np.cos(phi), np.sin(mu), np.cos(mu)
        spcm, cpcm = sp * cm * wl[k], cp * cm * wl[k]
        x0 += spcm
        x1 += cpcm
        x2 += sm * wl[k]
        j00 += cpcm * q.m1[k]
        j10 -= spcm * q.m1[k]
        j01 += cpcm * q.m2[k]
        j11 -= spcm * q.m2[k]
        j02 -= sp * sm * wl[k] * q.m2[k]
        j12 -= cp * sm * wl[k] * q.m2[k]
        j22 += cm * wl[k] * q.m2[k]
    x[0], x[1], x[2] = x0, x1, x2
    jac[0, 0], jac[0, 1], jac[0, 2] = j00, j01, j02
    jac[1, 0], jac[1, 1], jac[1, 2] = j10, j11, j12
    jac[2, 0], jac[2, 1], jac[2, 2] = 0.0, 0.0, j22


def default_starts() -> np.ndarray:
    """(27, 3) starts for a1..a3, each of 0 and +/-1.5 rad (measured: 75 starts' coverage, half the time)."""
    return _DEFAULT_STARTS.copy()


_START_VALUES = np.array([0.0, -1.5, 1.5])
_DEFAULT_STARTS = np.stack(np.meshgrid(_START_VALUES, _START_VALUES, _START_VALUES, indexing="ij"), axis=-1).reshape(-1, 3)


@njit
def newton_rows(
    c: np.ndarray, targets: np.ndarray, lengths_m: np.ndarray, q: Quadrature, iters: int, tol_rel: float,
    stall_rel: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Damped Newton on a1..a3 of each row of ``c`` (S, 5) towards ``targets[i]`` (3,) on ``lengths_m[i]``.

    Returns the rows and the iteration each converged at to ``tol_rel * l`` (-1: not).  With a stall above 0 a
    row is dropped once its error has not fallen by ``PROGRESS`` over ``PROGRESS_WINDOW`` iterations, and from
    half the iterations on whenever it exceeds ``stall_rel * l``.
    """
    rows = c.copy()
    n_rows = rows.shape[0]
    converged_at = np.full(n_rows, -1, dtype=np.int64)
    history = np.empty(PROGRESS_WINDOW)
    x = np.empty(3)
    jac = np.empty((3, 3))
    step = np.empty(3)
    wl = np.empty(q.weights.shape[0])
    for i in range(n_rows):
        row = rows[i]
        length_m = lengths_m[i]
        target = targets[i]
        tol_m = tol_rel * length_m
        stall_m = stall_rel * length_m
        for k in range(wl.shape[0]):
            wl[k] = q.weights[k] * length_m
        history[:] = np.inf
        for it in range(iters):
            end_point_and_jacobian_into(row, q, wl, x, jac)
            r0, r1, r2 = x[0] - target[0], x[1] - target[1], x[2] - target[2]
            err = np.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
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
            step[0], step[1], step[2] = -r0, -r1, -r2
            solve_into(jac, step)
            norm = np.sqrt(step[0] ** 2 + step[1] ** 2 + step[2] ** 2)
            if norm > 0.5:
                step *= 0.5 / norm
            row[0] += step[0]
            row[1] += step[1]
            row[2] += step[2]
            if abs(row[0]) > COEFF_BOUND_RAD or abs(row[1]) > COEFF_BOUND_RAD or abs(row[2]) > COEFF_BOUND_RAD:
                break
    return rows, converged_at


@njit
def first_roots(
    c: np.ndarray, targets: np.ndarray, lengths_m: np.ndarray, rules: Rules
) -> tuple[np.ndarray, np.ndarray]:
    """Each start of ``c`` (C, 5) solved alone by the two Newton stages: roots (C, 5), which found (C,)."""
    # (the counts as np.int64: a literal would compile newton_rows once for each)
    coarse, at = newton_rows(c, targets, lengths_m, rules.coarse, np.int64(COARSE_ITERATIONS), COARSE_TOL_REL,
                             COARSE_STALL_REL)
    ok = np.flatnonzero(at >= 0)
    found = np.zeros(c.shape[0], dtype=np.bool_)
    roots = np.full(c.shape, np.nan)
    if ok.size:
        fine, at_fine = newton_rows(coarse[ok], targets[ok], lengths_m[ok], rules.fine, np.int64(FINE_ITERATIONS),
                                    FINE_TOL_REL, FINE_STALL_REL)
        for j in range(ok.size):
            if at_fine[j] >= 0:
                roots[ok[j]] = fine[j]
                found[ok[j]] = True
    return roots, found


def solve_coefficients(
    target_bb: np.ndarray, length_m: float, e_phi: float = 0.0, e_mu: float = 0.0, starts: np.ndarray | None = None,
) -> np.ndarray:
    """The distinct roots (R, 5) of ``X(1) = target_bb`` (3,) m, backbone frame, from ``starts`` (S, 3)
    (default :func:`default_starts`), the gentlest (:func:`bending_energy`) first; (0, 5) where none."""
    a = np.ascontiguousarray(_DEFAULT_STARTS if starts is None else starts, dtype=float).reshape(-1, 3)
    roots = converged_roots(a, float(e_phi), float(e_mu), np.asarray(target_bb, dtype=float), float(length_m),
                            COARSE, FINE)
    if roots.shape[0] == 0:
        return roots
    return _distinct(roots[np.argsort(bending_energy(roots), kind="stable")], ROOT_DEDUP)


@njit
def converged_roots(starts: np.ndarray, e_phi: float, e_mu: float, target: np.ndarray, length_m: float,
                    coarse: Quadrature, fine: Quadrature) -> np.ndarray:
    """The roots (R, 5) Newton reaches from ``starts`` (S, 3) towards ``target`` (3,): the coarse stage from
    every start, its distinct ends (1e-4 apart) by the fine one, each in the order they converged."""
    n = starts.shape[0]
    c = np.empty((n, 5))
    targets = np.empty((n, 3))
    for i in range(n):
        c[i, 0], c[i, 1], c[i, 2], c[i, 3], c[i, 4] = starts[i, 0], starts[i, 1], starts[i, 2], e_phi, e_mu
        targets[i, 0], targets[i, 1], targets[i, 2] = target[0], target[1], target[2]
    lengths = np.full(n, length_m)
    rows, at = newton_rows(c, targets, lengths, coarse, np.int64(COARSE_ITERATIONS), COARSE_TOL_REL, COARSE_STALL_REL)
    ends = _distinct(_in_converged_order(rows, at, COARSE_ITERATIONS), 1e-4)
    m = ends.shape[0]
    if m == 0:
        return ends
    rows, at = newton_rows(ends, targets[:m], lengths[:m], fine, np.int64(FINE_ITERATIONS), FINE_TOL_REL,
                           FINE_STALL_REL)
    return _in_converged_order(rows, at, FINE_ITERATIONS)


@njit
def _in_converged_order(rows: np.ndarray, at: np.ndarray, iterations: int) -> np.ndarray:
    """The rows that converged (``at`` >= 0, the iteration they converged at), by that iteration, then row."""
    out = np.empty((rows.shape[0], rows.shape[1]))
    count = 0
    for it in range(iterations):
        for i in range(rows.shape[0]):
            if at[i] == it:
                out[count] = rows[i]
                count += 1
    return out[:count]


@njit
def _distinct(rows: np.ndarray, tol: float) -> np.ndarray:
    """The rows farther than ``tol`` (max norm) from every row kept before them, in order."""
    keep = np.empty(rows.shape[0], dtype=np.int64)
    count = 0
    for i in range(rows.shape[0]):
        new = True
        for k in range(count):
            far = False
            for v in range(rows.shape[1]):
                if abs(rows[i, v] - rows[keep[k], v]) > tol:
                    far = True
                    break
            if not far:
                new = False
                break
        if new:
            keep[count] = i
            count += 1
    out = np.empty((count, rows.shape[1]))
    for k in range(count):
        out[k] = rows[keep[k]]
    return out


def bending_energy(coeffs: np.ndarray) -> np.ndarray:
    """integral_0^1 (phi'(s)^2 + mu'(s)^2) ds for coefficient rows (..., 5): (...)."""
    c = np.asarray(coeffs, dtype=float)[..., None]
    s = _FINE_S
    dphi = (
        c[..., 0, :] * 2 * np.pi * np.cos(2 * np.pi * s)
        + c[..., 1, :] * 2 * np.pi * np.sin(2 * np.pi * s)
        + c[..., 3, :] * 0.5 * np.pi * np.sin(np.pi * s)
    )
    dmu = c[..., 2, :] * 2 * np.pi * np.sin(2 * np.pi * s) + c[..., 4, :] * 0.5 * np.pi * np.sin(np.pi * s)
    return np.einsum("...s,s->...", dphi**2 + dmu**2, FINE.weights)


def sample_curve(coeffs: np.ndarray, length_m: float, samples: int = 1024) -> np.ndarray:
    """The backbone as a polyline (samples+1, 3) m in its own frame at s = j / samples, X(0) = 0."""
    return polyline_in_frame(np.asarray(coeffs, dtype=float), float(length_m), np.eye(3), interval_rule(int(samples)))


@njit
def polyline_in_frame(c: np.ndarray, length_m: float, R: np.ndarray, q: Quadrature) -> np.ndarray:
    """The sampled curve (K+1, 3) m of ``c`` (5,) by the interval rule ``q``, mapped by ``R`` (3, 3)."""
    samples = q.m1.shape[0]
    pts = np.zeros((samples + 1, 3))
    bx = by = bz = 0.0
    for j in range(samples):
        sx = sy = sz = 0.0
        for k in range(q.weights.shape[0]):
            phi, mu = mode_angles(c, q.m1[j, k], q.m2[j, k], q.w_end[j, k])
            tx, ty, tz = tangent(phi, mu)
            sx += q.weights[k] * tx
            sy += q.weights[k] * ty
            sz += q.weights[k] * tz
        bx, by, bz = bx + length_m * sx, by + length_m * sy, bz + length_m * sz
        for r in range(3):
            pts[j + 1, r] = R[r, 0] * bx + R[r, 1] * by + R[r, 2] * bz
    return pts
