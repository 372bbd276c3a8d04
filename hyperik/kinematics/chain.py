"""The PY-YP hyper-redundant chain: its Denavit-Hartenberg model and forward kinematics.

Standard DH rows ``A_i = Rz(theta_i) Tx(a_i) Rx(alpha_i)`` repeating every four: ``alpha = +90, 0, -90, 0``
deg, ``a = 0, L, 0, L``.  U-joint j (of M = n/2) owns rows 2j-1 and 2j, U1 at the base origin; the end point T
is the origin of frame n, the end direction k its x-axis; all thetas zero is the straight arm along +X0.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import NamedTuple

import numpy as np

from hyperik.errors import InvalidInputError
from hyperik.jit import njit
from hyperik.kinematics.layout import Layout

MIN_DOF = 4
MAX_DOF = 400


class ArmSpec(NamedTuple):
    """A chain as the kernels take it: L (m), the joint limit (rad), the layout's ``top`` and ``n_groups``,
    the DH ``alpha`` (n,) rad and ``a`` (n,) m, and the cosines and sines of alpha."""

    link_length_m: float
    limit_rad: float
    top: int
    n_groups: int
    alpha: np.ndarray
    a: np.ndarray
    cos_alpha: np.ndarray
    sin_alpha: np.ndarray


@dataclass(frozen=True)
class Chain:
    """An n-DOF PY-YP chain of M = n/2 universal joints, each followed by a link of ``link_length_m``, every
    joint within ``|theta_i| <= joint_limit_rad``."""

    dof: int
    link_length_m: float
    joint_limit_rad: float = np.pi / 2

    def __post_init__(self) -> None:
        if isinstance(self.dof, bool) or not isinstance(self.dof, (int, np.integer)):
            raise InvalidInputError(f"dof: must be an integer, got {self.dof!r}")
        if self.dof % 2 or not MIN_DOF <= self.dof <= MAX_DOF:
            raise InvalidInputError(f"dof: must be even and between {MIN_DOF} and {MAX_DOF}, got {self.dof}")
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
        return self.dof // 2

    @property
    def total_length_m(self) -> float:
        return self.n_ujoints * self.link_length_m

    @cached_property
    def dh_alpha_rad(self) -> np.ndarray:
        """(n,) DH twists (read only)."""
        alpha = np.resize(np.array([np.pi / 2, 0.0, -np.pi / 2, 0.0]), self.dof)
        alpha.flags.writeable = False
        return alpha

    @cached_property
    def dh_a_m(self) -> np.ndarray:
        """(n,) DH link lengths (read only)."""
        a = np.resize(np.array([0.0, 1.0, 0.0, 1.0]), self.dof) * self.link_length_m
        a.flags.writeable = False
        return a

    @cached_property
    def layout(self) -> Layout:
        return Layout(self.n_ujoints)

    @cached_property
    def spec(self) -> ArmSpec:
        """The chain for the kernels (writable copies: every kernel takes writable arrays, compiled once)."""
        layout = self.layout
        alpha = self.dh_alpha_rad.copy()
        return ArmSpec(
            self.link_length_m, self.joint_limit_rad, layout.top, layout.n_groups, alpha, self.dh_a_m.copy(),
            np.cos(alpha), np.sin(alpha),
        )

    def check_joints(self, q: np.ndarray) -> np.ndarray:
        """``q`` as a float array (n,) or (B, n), or raise naming the problem."""
        q = np.asarray(q, dtype=float)
        if q.ndim not in (1, 2) or q.shape[-1] != self.dof:
            raise InvalidInputError(f"joints: expected {self.dof} values per joint vector, got shape {q.shape}")
        if not np.all(np.isfinite(q)):
            raise InvalidInputError("joints: every joint value must be finite")
        return q


@dataclass(frozen=True)
class ChainPose:
    """Forward kinematics of joint vectors (B absent for one): ``T_base_frame`` (B, n+1, 4, 4) from frame 0,
    ``p_base_ujoint`` (B, M, 3) U1..UM, ``p_base_tip`` (B, 3) T, ``k_base_tip`` (B, 3) unit k.  Metres."""

    T_base_frame: np.ndarray
    p_base_ujoint: np.ndarray
    p_base_tip: np.ndarray
    k_base_tip: np.ndarray

    @property
    def p_base_points(self) -> np.ndarray:
        """(B, M+1, 3): U1..UM then T, the arm's axis."""
        return np.concatenate([self.p_base_ujoint, self.p_base_tip[..., None, :]], axis=-2)


def dh_transform(theta_rad: float, alpha_rad: float, a_m: float) -> np.ndarray:
    """The DH matrix ``Rz(theta) Tx(a) Rx(alpha)`` (4, 4)."""
    out = np.empty((4, 4))
    ct, st = np.cos(theta_rad), np.sin(theta_rad)
    dh_step(np.eye(4), (ct, st, np.cos(alpha_rad), np.sin(alpha_rad)), float(a_m), out)
    return out


def forward_kinematics(chain: Chain, q: np.ndarray) -> ChainPose:
    """Every frame of the chain for joint vector(s) ``q`` (rad), shape (n,) or (B, n)."""
    q = chain.check_joints(q)
    qb = np.array(np.atleast_2d(q), order="C")  # (a writable copy: the kernel compiles for one kind of array)
    frames = chain_frames(qb, chain.spec.alpha, chain.spec.a)
    if q.ndim == 1:
        frames = frames[0]
    return ChainPose(frames, frames[..., 0 : chain.dof : 2, :3, 3], frames[..., -1, :3, 3].copy(),
                     frames[..., -1, :3, 0].copy())


@njit
def tip_errors(
    q: np.ndarray, alpha: np.ndarray, a: np.ndarray, p_tip: np.ndarray, k_tip: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Position (m) and direction (rad) errors (B,) of ``q`` (B, n) against ``p_tip``, unit ``k_tip`` (B, 3):
    ``|T - p|`` and ``atan2(|k x t|, k . t)``."""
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
    """:func:`tip_errors` of one ``q`` (n,) and target (3,), and the largest |q_i| rad."""
    worst = 0.0
    for i in range(q.shape[0]):
        worst = max(worst, abs(q[i]))
    pos, ang = tip_errors(q.reshape(1, -1), alpha, a, p_tip.reshape(1, 3), k_tip.reshape(1, 3))
    return pos[0], ang[0], worst


@njit
def _dh_row(p: tuple, trig: tuple, a: float) -> tuple:
    """Row ``p`` (4 values) of ``prev`` times the DH matrix of ``trig`` = (cos, sin of theta, cos, sin of
    alpha) and ``a``: the one place the DH product is written, each entry summed from 0 in turn."""
    ct, st, ca, sa = trig
    w0 = (ct, -st * ca, st * sa, a * ct)
    w1 = (st, ct * ca, -ct * sa, a * st)
    return ((((0.0 + p[0] * w0[0]) + p[1] * w1[0]) + p[2] * 0.0) + p[3] * 0.0,
            (((0.0 + p[0] * w0[1]) + p[1] * w1[1]) + p[2] * sa) + p[3] * 0.0,
            (((0.0 + p[0] * w0[2]) + p[1] * w1[2]) + p[2] * ca) + p[3] * 0.0,
            (((0.0 + p[0] * w0[3]) + p[1] * w1[3]) + p[2] * 0.0) + p[3] * 1.0)


@njit
def dh_step(prev: np.ndarray, trig: tuple, a: float, out: np.ndarray) -> None:
    """``out = prev A`` (4, 4) for the DH matrix ``A`` of ``trig`` and ``a``."""
    for r in range(3):
        out[r, 0], out[r, 1], out[r, 2], out[r, 3] = _dh_row((prev[r, 0], prev[r, 1], prev[r, 2], prev[r, 3]), trig, a)
    out[3, 0], out[3, 1], out[3, 2], out[3, 3] = 0.0, 0.0, 0.0, 1.0


@njit
def chain_frames(q: np.ndarray, alpha: np.ndarray, a: np.ndarray) -> np.ndarray:
    """(B, n+1, 4, 4) frames ``A_1 ... A_i`` of ``q`` (B, n), DH ``alpha`` (n,) rad, ``a`` (n,) m."""
    n_batch, n = q.shape
    out = np.zeros((n_batch, n + 1, 4, 4))
    ca, sa = np.cos(alpha), np.sin(alpha)
    for b in range(n_batch):
        frames_into(q[b], ca, sa, a, out[b])
    return out


@njit
def frames_into(q: np.ndarray, cos_alpha: np.ndarray, sin_alpha: np.ndarray, a: np.ndarray, out: np.ndarray) -> None:
    """The frames (n+1, 4, 4) of one ``q`` (n,) into ``out``, indexed in place: a reference-counted view in
    this loop was a sixth of a motion check's time."""
    for r in range(4):
        for c in range(4):
            out[0, r, c] = 1.0 if r == c else 0.0
    for i in range(q.shape[0]):
        trig = (np.cos(q[i]), np.sin(q[i]), cos_alpha[i], sin_alpha[i])
        for r in range(3):
            row = (out[i, r, 0], out[i, r, 1], out[i, r, 2], out[i, r, 3])
            out[i + 1, r, 0], out[i + 1, r, 1], out[i + 1, r, 2], out[i + 1, r, 3] = _dh_row(row, trig, a[i])
        out[i + 1, 3, 0], out[i + 1, 3, 1], out[i + 1, 3, 2], out[i + 1, 3, 3] = 0.0, 0.0, 0.0, 1.0
