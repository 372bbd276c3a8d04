"""The arms of many trials on one backbone, compiled: the clearance search's trials of psi and rho, each an
exact modified-modal solution by the kernels of every attempt.  A trial that cannot be built gets its distance
from feasible: rho_1 outside [sqrt 2, 2] (L); 2 plus the group and the shortfall (L) where the backbone runs
out; the worst joint beyond its limit (rad).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from hyperik.jit import njit
from hyperik.kinematics.arm_angles import place_arm_joints
from hyperik.kinematics.chain import ArmSpec
from hyperik.kinematics.crossing import curve_reach, fit_joint, longest_segment
from hyperik.kinematics.joint_angles import JointReference, close_chain
from hyperik.kinematics.odd_joints import leftover_rho
from hyperik.kinematics.parameters import RHO_MAX, RHO_MIN

RHO_SHORTFALL = 1e-6  # added to a trial's rho_1 distance from [sqrt 2, 2], so that feasible means exactly 0


class TrialSpace(NamedTuple):
    """The trials of one backbone: its ``curve`` (K+1, 3) m; the joints every trial shares (M+1, 3) (U1,
    U_M, T, the one-link fits) and the curve position of the last; ``fitted`` (M+1, 3) the joints where no rho
    varies; ``psi_fixed`` (G,) where no psi does; how many of each a trial holds (G or 0, G - 1 or 0)."""

    curve: np.ndarray
    shared: np.ndarray
    shared_pos: float
    fitted: np.ndarray
    psi_fixed: np.ndarray
    n_psi: int
    n_rho: int


@njit
def trial_arms(
    space: TrialSpace, x: np.ndarray, arm: ArmSpec, ref: JointReference
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The arms of trials ``x`` (B, n_psi + n_rho): joints (B, M+1, 3) m, q (B, n) rad, infeasibility (B,)."""
    n_arms = x.shape[0]
    L = arm.link_length_m
    g = arm.n_groups
    m1 = space.shared.shape[0]
    pts = np.full((n_arms, m1, 3), np.nan)
    q = np.full((n_arms, 2 * (m1 - 1)), np.nan)
    infeasible = np.zeros(n_arms)
    step = longest_segment(space.curve)
    psi = np.empty(g)
    for b in range(n_arms):
        p = pts[b]
        if space.n_rho:
            p[:] = space.shared
            pos = space.shared_pos
            for k in range(g - 1, 0, -1):
                radius = x[b, space.n_psi + k - 1] * L
                hit = fit_joint(space.curve, p, 2 * k, 2 * k + 2, radius, pos, step)
                if hit < 0:
                    reach = curve_reach(space.curve, p[2 * k + 2], radius, pos)
                    infeasible[b] = 2.0 + k + max(-reach, 0.0) / L
                    break
                pos = hit
            if infeasible[b] == 0.0:
                rho1 = leftover_rho(p, g, L)
                off = max(RHO_MIN - rho1, 0.0) + max(rho1 - RHO_MAX, 0.0)
                if off > 0.0:
                    infeasible[b] = off + RHO_SHORTFALL
        else:
            p[:] = space.fitted
        if infeasible[b] > 0.0:
            continue
        for k in range(g):
            psi[k] = x[b, k] if space.n_psi else space.psi_fixed[k]
        place_arm_joints(p, psi, L)
        qb, inside = close_chain(p, arm, ref)
        q[b] = qb
        if not inside:
            infeasible[b] = np.max(np.abs(qb)) - arm.limit_rad
    return pts, q, infeasible
