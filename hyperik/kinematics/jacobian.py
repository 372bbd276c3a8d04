"""Jacobians of the chain, compiled: joint i turns about the z axis of frame i (origin ``o_i``), so a point
``p`` beyond it moves at ``z_i x (p - o_i)`` per unit rate and the tool turns at ``z_i``.  The axis points
U1..UM, T are the origins of frames 0, 2, .., n-2 and n."""

from __future__ import annotations

import numpy as np

from hyperik.jit import njit
from hyperik.kinematics.chain import Chain, chain_frames


@njit
def cross_into(z: np.ndarray, o: np.ndarray, p: np.ndarray, out: np.ndarray) -> None:
    """``out = z x (p - o)`` (3,): the velocity of ``p`` about the axis ``z`` through ``o``."""
    d0, d1, d2 = p[0] - o[0], p[1] - o[1], p[2] - o[2]
    out[0] = z[1] * d2 - z[2] * d1
    out[1] = z[2] * d0 - z[0] * d2
    out[2] = z[0] * d1 - z[1] * d0


@njit
def point_jacobians_into(frames: np.ndarray, out: np.ndarray) -> None:
    """The Jacobians ``out`` (M+1, 3, n) m/rad of the axis points of an arm's ``frames`` (n+1, 4, 4)."""
    n = frames.shape[0] - 1
    n_points = out.shape[0]
    v = np.empty(3)
    out[:] = 0.0
    for j in range(n_points):
        f = min(2 * j, n)
        p = frames[f, :3, 3]
        for i in range(f):
            cross_into(frames[i, :3, 2], frames[i, :3, 3], p, v)
            out[j, 0, i], out[j, 1, i], out[j, 2, i] = v[0], v[1], v[2]


@njit
def tool_jacobian_into(frames: np.ndarray, out: np.ndarray) -> None:
    """The tool's Jacobian ``out`` (6, n) of ``frames`` (n+1, 4, 4): tip velocity (m/rad), angular rate."""
    n = frames.shape[0] - 1
    tip = frames[n, :3, 3]
    v = np.empty(3)
    for i in range(n):
        z = frames[i, :3, 2]
        cross_into(z, frames[i, :3, 3], tip, v)
        out[0, i], out[1, i], out[2, i] = v[0], v[1], v[2]
        out[3, i], out[4, i], out[5, i] = z[0], z[1], z[2]


def point_jacobians(chain: Chain, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The axis points (M+1, 3) m of joints ``q`` (n,) rad and their Jacobians (M+1, 3, n) m/rad."""
    frames = _frames(chain, q)
    out = np.empty((chain.n_ujoints + 1, 3, chain.dof))
    point_jacobians_into(frames, out)
    return np.concatenate([frames[0 : chain.dof : 2, :3, 3], frames[-1:, :3, 3]]), out


def tool_jacobian(chain: Chain, q: np.ndarray) -> np.ndarray:
    """The tool's Jacobian (6, n) at joints ``q`` (n,) rad: tip velocity (m/rad), then angular velocity."""
    out = np.empty((6, chain.dof))
    tool_jacobian_into(_frames(chain, q), out)
    return out


def _frames(chain: Chain, q: np.ndarray) -> np.ndarray:
    q = np.array(chain.check_joints(q), dtype=float).reshape(1, -1)
    return chain_frames(q, chain.spec.alpha, chain.spec.a)[0]
