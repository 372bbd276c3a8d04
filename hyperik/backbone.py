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


def _gauss_legendre(count: int) -> tuple[np.ndarray, np.ndarray]:
    nodes, weights = np.polynomial.legendre.leggauss(count)
    return 0.5 * (nodes + 1.0), 0.5 * weights


# 64 points integrate the backbone to ~1e-14 for coefficients up to 8 rad; 32 points (errors up to ~1e-3 at
# such amplitudes) drive the Newton iterations, which 64 points then polish.
GL_S, GL_W = _gauss_legendre(64)
_COARSE_S, _COARSE_W = _gauss_legendre(32)
COEFF_BOUND_RAD = 8.0
# A Newton start is abandoned when its error has not fallen by 3% over 3 iterations (damped steps that make no
# headway wander until the iteration limit otherwise: measured, 9,000 of 10,000 starts never converge).
PROGRESS = 0.97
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
    tau = np.asarray(tau_bb, dtype=float)
    tau = tau / np.linalg.norm(tau)
    e_mu = float(np.arcsin(np.clip(tau[2], -1.0, 1.0)))
    e_phi = float(np.arctan2(tau[0], tau[1])) if np.hypot(tau[0], tau[1]) > 1e-12 else 0.0
    return e_phi, e_mu


def end_point(coeffs: np.ndarray, length_m: float) -> np.ndarray:
    """X(1) (..., 3) in the backbone frame by 64-point Gauss-Legendre quadrature."""
    phi, mu = mode_angles(coeffs, GL_S)
    return length_m * np.einsum("...sk,s->...k", tangent(phi, mu), GL_W)



def end_point_jacobian(
    coeffs: np.ndarray, length_m: float, nodes: np.ndarray = GL_S, weights: np.ndarray = GL_W
) -> tuple[np.ndarray, np.ndarray]:
    """X(1) (..., 3) and its Jacobian (..., 3, 3) with respect to a1, a2, a3 (quadrature ``nodes``,
    ``weights`` on [0, 1], default 64-point Gauss-Legendre)."""
    phi, mu = mode_angles(coeffs, nodes)
    sp, cp, sm, cm = np.sin(phi), np.cos(phi), np.sin(mu), np.cos(mu)
    wl = weights * length_m
    m1 = np.sin(2 * np.pi * nodes)
    m2 = 1 - np.cos(2 * np.pi * nodes)
    spcm, cpcm = sp * cm, cp * cm
    x = np.stack([spcm @ wl, cpcm @ wl, sm @ wl], axis=-1)
    w1, w2 = wl * m1, wl * m2
    zero = np.zeros(x.shape[:-1])
    d1 = np.stack([cpcm @ w1, -spcm @ w1, zero], axis=-1)
    d2 = np.stack([cpcm @ w2, -spcm @ w2, zero], axis=-1)
    d3 = np.stack([-(sp * sm) @ w2, -(cp * sm) @ w2, cm @ w2], axis=-1)
    return x, np.stack([d1, d2, d3], axis=-1)


def default_starts() -> np.ndarray:
    """(27, 3) starting guesses for a1..a3: every combination of 0 and +/-1.5 rad.

    Measured on 100 random targets at 12, 20 and 40 DOF: the same coverage as a 75-start grid with values up
    to +/-2.5 rad, in half the time.
    """
    vals = np.array([0.0, -1.5, 1.5])
    return np.stack(np.meshgrid(vals, vals, vals, indexing="ij"), axis=-1).reshape(-1, 3)


def _newton(
    c: np.ndarray, target: np.ndarray, length_m: float, nodes: np.ndarray, weights: np.ndarray, iters: int,
    tol_m: float, stall_m: float | None = None,
) -> np.ndarray:
    """Damped Newton on a1..a3 for rows ``c`` (S, 5); returns the rows that converged to ``tol_m``.

    With ``stall_m``, a row is dropped once it has not cut its error by ``PROGRESS`` over the last
    ``PROGRESS_WINDOW`` iterations, and from half the iterations on whenever its error exceeds ``stall_m``.
    """
    active = c.copy()
    history = np.full((c.shape[0], PROGRESS_WINDOW), np.inf)  # the last errors of every active row
    done = []
    for it in range(iters):
        if active.shape[0] == 0:
            break
        x, jac = end_point_jacobian(active, length_m, nodes, weights)
        r = x - target
        err = np.linalg.norm(r, axis=-1)
        conv = err < tol_m
        if np.any(conv):
            done.append(active[conv])
        keep = ~conv
        if stall_m is not None:
            keep &= err < PROGRESS * history[:, 0]
            if it >= iters // 2:
                keep &= err < stall_m
        history = np.concatenate([history[:, 1:], err[:, None]], axis=1)
        active, jac, r, history = active[keep], jac[keep], r[keep], history[keep]
        if active.shape[0] == 0:
            break
        det = np.linalg.det(jac)
        ok = np.abs(det) > 1e-14 * length_m**3
        active, jac, r, history = active[ok], jac[ok], r[ok], history[ok]
        if active.shape[0] == 0:
            break
        step = np.linalg.solve(jac, -r[..., None])[..., 0]
        norm = np.linalg.norm(step, axis=-1, keepdims=True)
        step = np.where(norm > 0.5, step * (0.5 / np.maximum(norm, 1e-300)), step)
        active[:, :3] += step
        inside = np.all(np.abs(active[:, :3]) <= COEFF_BOUND_RAD, axis=1)
        active, history = active[inside], history[inside]
    return np.concatenate(done) if done else np.zeros((0, c.shape[1]))


def solve_coefficients(
    target_bb: np.ndarray,
    length_m: float,
    e_phi: float = 0.0,
    e_mu: float = 0.0,
    starts: np.ndarray | None = None,
    tol_m: float | None = None,
) -> np.ndarray:
    """All distinct roots (R, 5) of ``X(1) = target_bb`` found by damped Newton from ``starts`` (S, 3).

    Newton runs on a 32-point quadrature, then polishes on the 64-point one to ``tol_m`` (default 1e-12 of the
    curve length).  Rows are ordered by bending energy ``integral (phi'^2 + mu'^2) ds`` (the gentlest curve
    first); an empty array when no start converged.  ``target_bb`` (3,) is in the backbone frame, metres.
    """
    a = np.array(default_starts() if starts is None else starts, dtype=float).reshape(-1, 3)
    c = np.concatenate([a, np.tile([e_phi, e_mu], (a.shape[0], 1))], axis=1)
    target = np.asarray(target_bb, dtype=float)
    tol = 1e-12 * length_m if tol_m is None else tol_m
    coarse = _newton(c, target, length_m, _COARSE_S, _COARSE_W, 30, 1e-6 * length_m, stall_m=1e-2 * length_m)
    if coarse.shape[0] == 0:
        return coarse
    # Deduplicate before the polish: many starts find the same root.
    coarse = _unique_rows(coarse, 1e-4)
    roots = _newton(coarse, target, length_m, GL_S, GL_W, 6, tol)
    if roots.shape[0] == 0:
        return roots
    roots = _unique_rows(roots[np.argsort(bending_energy(roots), kind="stable")], 1e-6)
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
    g, gw = np.polynomial.legendre.leggauss(3)
    h = 1.0 / samples
    s = (np.arange(samples)[:, None] + 0.5 * (g[None, :] + 1)) * h
    phi, mu = mode_angles(coeffs, s.ravel())
    u = tangent(phi, mu).reshape(samples, 3, 3)
    steps = length_m * 0.5 * h * np.einsum("jqk,q->jk", u, gw)
    pts = np.zeros((samples + 1, 3))
    np.cumsum(steps, axis=0, out=pts[1:])
    return pts
