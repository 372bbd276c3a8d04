"""The PY-YP hyper-redundant chain: its Denavit-Hartenberg model and forward kinematics.

Convention (standard DH, ``A_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``), rows repeating every four:
``alpha = +90, 0, -90, 0`` deg, ``a = 0, L, 0, L``, ``d = 0``.  The n = 2M joints form M universal joints
U1..UM; U-joint j owns rows 2j-1 and 2j.  U1 sits at the base origin, every U-joint is followed by one link of
length L, the end point T is the origin of frame n and the end direction k is its x-axis.  All thetas zero is
the straight arm along the base x-axis.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from hyperik.errors import InvalidInputError
from hyperik.jit import njit

MIN_DOF = 4
MAX_DOF = 400


@dataclass(frozen=True)
class Chain:
    """An n-DOF PY-YP chain of M = n/2 universal joints, each followed by a link of ``link_length_m``.

    ``joint_limit_rad`` bounds every revolute axis symmetrically: ``|theta_i| <= joint_limit_rad``.
    """

    dof: int
    link_length_m: float
    joint_limit_rad: float = np.pi / 2

    def __post_init__(self) -> None:
        if isinstance(self.dof, bool) or not isinstance(self.dof, (int, np.integer)):
            raise InvalidInputError(f"dof: must be an integer, got {self.dof!r}")
        if self.dof % 2 or not MIN_DOF <= self.dof <= MAX_DOF:
            raise InvalidInputError(
                f"dof: must be even and between {MIN_DOF} and {MAX_DOF}, got {self.dof}"
            )
        length = float(self.link_length_m)
        if not np.isfinite(length) or length <= 0:
            raise InvalidInputError(f"link_length_m: must be a positive finite number, got {self.link_length_m!r}")
        limit = float(self.joint_limit_rad)
        if not np.isfinite(limit) or not 0 < limit <= np.pi:
            raise InvalidInputError(
                f"joint_limit: must lie in (0, 180] deg, got {np.degrees(limit) if np.isfinite(limit) else limit}"
            )
        object.__setattr__(self, "dof", int(self.dof))
        object.__setattr__(self, "link_length_m", length)
        object.__setattr__(self, "joint_limit_rad", limit)

    @property
    def n_ujoints(self) -> int:
        """M, the number of universal joints."""
        return self.dof // 2

    @property
    def total_length_m(self) -> float:
        return self.n_ujoints * self.link_length_m

    @cached_property
    def dh_alpha_rad(self) -> np.ndarray:
        """(n,) DH twist of every row (read only)."""
        alpha = np.resize(np.array([np.pi / 2, 0.0, -np.pi / 2, 0.0]), self.dof)
        alpha.flags.writeable = False
        return alpha

    @cached_property
    def dh_a_m(self) -> np.ndarray:
        """(n,) DH link length of every row (read only)."""
        a = np.resize(np.array([0.0, 1.0, 0.0, 1.0]), self.dof) * self.link_length_m
        a.flags.writeable = False
        return a

    def check_joints(self, q: np.ndarray) -> np.ndarray:
        """Return ``q`` as a float array of shape (n,) or (B, n), or raise naming the problem."""
        q = np.asarray(q, dtype=float)
        if q.ndim not in (1, 2) or q.shape[-1] != self.dof:
            raise InvalidInputError(f"joints: expected {self.dof} values per joint vector, got shape {q.shape}")
        if not np.all(np.isfinite(q)):
            raise InvalidInputError("joints: every joint value must be finite")
        return q


@dataclass(frozen=True)
class ChainPose:
    """Forward kinematics of a batch of joint vectors.

    Shapes, with B the batch size (absent for a single joint vector), n the DOF and M = n/2:
    ``T_base_frame`` (B, n+1, 4, 4), frame 0 (the base) first; ``p_base_ujoint`` (B, M, 3), U1..UM;
    ``p_base_tip`` (B, 3), the end point T; ``k_base_tip`` (B, 3), the unit end direction.  Metres.
    """

    T_base_frame: np.ndarray
    p_base_ujoint: np.ndarray
    p_base_tip: np.ndarray
    k_base_tip: np.ndarray

    @property
    def p_base_points(self) -> np.ndarray:
        """(B, M+1, 3): U1..UM then T, the polyline of the arm's axis."""
        return np.concatenate([self.p_base_ujoint, self.p_base_tip[..., None, :]], axis=-2)


def dh_transforms(theta: np.ndarray, alpha: np.ndarray, a: np.ndarray) -> np.ndarray:
    """Standard DH matrices ``Rz(theta) Tx(a) Rx(alpha)`` (d = 0), broadcast over leading axes.

    theta, alpha, a: (..., ) radians and metres.  Returns (..., 4, 4).
    """
    ct, st = np.cos(theta), np.sin(theta)
    ca, sa = np.cos(alpha), np.sin(alpha)
    ca, sa, a = (np.broadcast_to(x, ct.shape) for x in (ca, sa, a))
    out = np.zeros(ct.shape + (4, 4))
    out[..., 0, 0] = ct
    out[..., 0, 1] = -st * ca
    out[..., 0, 2] = st * sa
    out[..., 0, 3] = a * ct
    out[..., 1, 0] = st
    out[..., 1, 1] = ct * ca
    out[..., 1, 2] = -ct * sa
    out[..., 1, 3] = a * st
    out[..., 2, 1] = sa
    out[..., 2, 2] = ca
    out[..., 3, 3] = 1.0
    return out


def forward_kinematics(chain: Chain, q: np.ndarray) -> ChainPose:
    """Every frame of the chain for joint vector(s) ``q`` (rad), shape (n,) or (B, n)."""
    q = chain.check_joints(q)
    single = q.ndim == 1
    qb = np.ascontiguousarray(np.atleast_2d(q))
    frames = chain_frames(qb, chain.dh_alpha_rad, chain.dh_a_m)
    p_ujoint = frames[:, 0 : chain.dof : 2, :3, 3]
    pose = ChainPose(
        T_base_frame=frames,
        p_base_ujoint=p_ujoint,
        p_base_tip=frames[:, -1, :3, 3].copy(),
        k_base_tip=frames[:, -1, :3, 0].copy(),
    )
    if single:
        pose = ChainPose(*(x[0] for x in (pose.T_base_frame, pose.p_base_ujoint, pose.p_base_tip, pose.k_base_tip)))
    return pose


@njit
def tip_errors(
    q: np.ndarray, alpha: np.ndarray, a: np.ndarray, p_tip: np.ndarray, k_tip: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Position (m) and end-direction (rad) errors (B,) of the end frames of ``q`` (B, n) against the targets
    ``p_tip``, ``k_tip`` (B, 3) (unit directions): ``|T - p|`` and ``atan2(|k x t|, k . t)``."""
    frames = chain_frames(q, alpha, a)
    n_batch = q.shape[0]
    pos = np.empty(n_batch)
    ang = np.empty(n_batch)
    for b in range(n_batch):
        T = frames[b, -1]
        e0, e1, e2 = T[0, 3] - p_tip[b, 0], T[1, 3] - p_tip[b, 1], T[2, 3] - p_tip[b, 2]
        pos[b] = np.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
        k0, k1, k2 = T[0, 0], T[1, 0], T[2, 0]
        t0, t1, t2 = k_tip[b, 0], k_tip[b, 1], k_tip[b, 2]
        cx, cy, cz = k1 * t2 - k2 * t1, k2 * t0 - k0 * t2, k0 * t1 - k1 * t0
        ang[b] = np.arctan2(np.sqrt(cx * cx + cy * cy + cz * cz), k0 * t0 + k1 * t1 + k2 * t2)
    return pos, ang


@njit
def pose_check(
    q: np.ndarray, alpha: np.ndarray, a: np.ndarray, p_tip: np.ndarray, k_tip: np.ndarray
) -> tuple[float, float, float]:
    """One joint vector ``q`` (n,) against one target ``p_tip``, ``k_tip`` (3,): (position error m, direction
    error rad as :func:`tip_errors`, the largest |q_i| rad)."""
    worst = 0.0
    for i in range(q.shape[0]):
        worst = max(worst, abs(q[i]))
    pos, ang = tip_errors(q.reshape(1, -1), alpha, a, p_tip.reshape(1, 3), k_tip.reshape(1, 3))
    return pos[0], ang[0], worst


@njit
def chain_frames(q: np.ndarray, alpha: np.ndarray, a: np.ndarray) -> np.ndarray:
    """(B, n+1, 4, 4) frames ``A_1 ... A_i`` for joint vectors ``q`` (B, n), DH ``alpha`` (n,) rad, ``a`` (n,) m;
    the products of :func:`dh_transforms`, compiled."""
    n_batch, n = q.shape
    out = np.zeros((n_batch, n + 1, 4, 4))
    ca, sa = np.cos(alpha), np.sin(alpha)
    A = np.zeros((4, 4))
    A[3, 3] = 1.0
    for b in range(n_batch):
        for k in range(4):
            out[b, 0, k, k] = 1.0
        for i in range(n):
            ct, st = np.cos(q[b, i]), np.sin(q[b, i])
            A[0, 0], A[0, 1], A[0, 2], A[0, 3] = ct, -st * ca[i], st * sa[i], a[i] * ct
            A[1, 0], A[1, 1], A[1, 2], A[1, 3] = st, ct * ca[i], -ct * sa[i], a[i] * st
            A[2, 1], A[2, 2] = sa[i], ca[i]
            prev = out[b, i]
            cur = out[b, i + 1]
            for r in range(3):
                for c in range(4):
                    acc = 0.0
                    for k in range(4):
                        acc += prev[r, k] * A[k, c]
                    cur[r, c] = acc
            cur[3, 3] = 1.0
    return out
