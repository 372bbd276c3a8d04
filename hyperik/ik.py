"""The modified modal inverse kinematics: one attempt with explicit parameters, and the search over the freedoms
the method leaves open.

A target is an end point T and an end direction k.  One attempt (:func:`solve_with`) follows the paper's steps:
backbone coefficients from ``X(1) = T`` (:mod:`hyperik.backbone`), U_M released to ``T - L k``, one-link fitting,
equivalent links fitted down the backbone with the rho adjustment done as a root-find on the common shift
Delta, arm-angle joints, closed-form joint angles.  Its knobs are an :class:`IKParameters`.  :func:`solve` keeps
the user's psi and rho and, when the attempt fails, turns the backbone freedoms (start direction, roll, curve
length, end-tangent weight, coefficient root) in a fixed order; each answer is verified by forward kinematics
before it is called a success (:mod:`hyperik.result`).
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import brentq

from hyperik import backbone as bb
from hyperik.armangle import arm_angle_of, place_arm_joint
from hyperik.chain import Chain
from hyperik.errors import InvalidInputError
from hyperik.fitting import at_distance, first_crossing_below
from hyperik.joint_angles import joint_angles_from_points
from hyperik.layout import Layout
from hyperik.result import Failure, IKResult, SolvedParameters, verify

RHO_MIN = float(np.sqrt(2.0))
RHO_MAX = 2.0
X0 = np.array([1.0, 0.0, 0.0])
Z0 = np.array([0.0, 0.0, 1.0])
RHO_MARGIN = 1e-6
CURVE_SAMPLES = 512


@dataclass(frozen=True)
class Target:
    """A pose target: end point ``p_base_tip`` (3,) in metres and end direction ``k_base_tip`` (3,), normalized."""

    p_base_tip: np.ndarray
    k_base_tip: np.ndarray

    def __post_init__(self) -> None:
        p = np.asarray(self.p_base_tip, dtype=float).reshape(-1)
        k = np.asarray(self.k_base_tip, dtype=float).reshape(-1)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise InvalidInputError(f"position: must be a finite 3-vector, got {self.p_base_tip!r}")
        if k.shape != (3,) or not np.all(np.isfinite(k)):
            raise InvalidInputError(f"direction: must be a finite 3-vector, got {self.k_base_tip!r}")
        norm = np.linalg.norm(k)
        if norm < 1e-12:
            raise InvalidInputError("direction: must be a non-zero 3-vector")
        object.__setattr__(self, "p_base_tip", p)
        object.__setattr__(self, "k_base_tip", k / norm)


@dataclass(frozen=True)
class IKParameters:
    """The knobs of one modified-modal solution.

    - ``psi_rad``: arm angles psi_1..psi_G (rad), one value for all groups or one per group; default 0.  The
      convention is in :mod:`hyperik.armangle`.
    - ``rho_target``: the wanted rho_1 = |U1 U3| over L (default 1.7, the paper's text).
    - ``rho``: rho_2..rho_G over L before the adjustment, one value or G-1 values (default 1.7).
    - ``rho_adjust``: shift rho_2..rho_G by a common Delta, found by a root-find, until rho_1 = rho_target; where
      no Delta reaches it exactly, the Delta whose rho_1 is nearest the target inside [sqrt 2, 2] is kept.
    - ``start_direction``: the backbone's tangent at the base (base frame, default +X0, the straight arm).
    - ``roll_rad``: rotation of the backbone frame about that tangent (0: the backbone Z axis in the plane of
      the tangent and +Z0).
    - ``curve_length_m``: backbone length l; None takes ``L (rho_target + sum rho + tail links)``.
    - ``end_tangent_weight``: w in [0, 1]; the backbone ends along unit((1 - w) start_direction + w k): 0 is the
      paper's three-mode backbone, 1 arrives along the tool direction.
    - ``root``: which coefficient root (ordered by bending energy) to use; None tries them in order.
    """

    psi_rad: float | tuple[float, ...] = 0.0
    rho_target: float = 1.7
    rho: float | tuple[float, ...] = 1.7
    rho_adjust: bool = True
    start_direction: tuple[float, float, float] = (1.0, 0.0, 0.0)
    roll_rad: float = 0.0
    curve_length_m: float | None = None
    end_tangent_weight: float = 1.0
    root: int | None = None

    def __post_init__(self) -> None:
        for name in ("rho_target", "roll_rad", "end_tangent_weight"):
            v = getattr(self, name)
            if not np.isfinite(v):
                raise InvalidInputError(f"{name}: must be finite, got {v!r}")
        if not RHO_MIN - 1e-12 <= self.rho_target <= RHO_MAX + 1e-12:
            raise InvalidInputError(f"rho_target: must lie in [sqrt 2, 2] (in L), got {self.rho_target}")
        for r in np.atleast_1d(self.rho):
            if not np.isfinite(r) or not RHO_MIN - 1e-12 <= r <= RHO_MAX + 1e-12:
                raise InvalidInputError(f"rho: every value must lie in [sqrt 2, 2] (in L), got {r}")
        if not np.all(np.isfinite(np.atleast_1d(self.psi_rad))):
            raise InvalidInputError("psi: every value must be finite")
        d = np.asarray(self.start_direction, dtype=float)
        if d.shape != (3,) or not np.all(np.isfinite(d)) or np.linalg.norm(d) < 1e-12:
            raise InvalidInputError("start_direction: must be a non-zero finite 3-vector")
        if not 0.0 <= self.end_tangent_weight <= 1.0:
            raise InvalidInputError(f"end_tangent_weight: must lie in [0, 1], got {self.end_tangent_weight}")
        if self.curve_length_m is not None and not (np.isfinite(self.curve_length_m) and self.curve_length_m > 0):
            raise InvalidInputError(f"curve_length_m: must be positive, got {self.curve_length_m}")
        object.__setattr__(self, "start_direction", tuple(float(x) for x in d / np.linalg.norm(d)))

    def psi_values(self, n_groups: int) -> np.ndarray:
        psi = np.atleast_1d(np.asarray(self.psi_rad, dtype=float))
        if psi.size == 1:
            return np.full(n_groups, psi[0])
        if psi.size != n_groups:
            raise InvalidInputError(f"psi: expected 1 or {n_groups} values for this arm, got {psi.size}")
        return psi

    def rho_values(self, n_groups: int) -> np.ndarray:
        """rho_2..rho_G (G-1,) in L, before the adjustment."""
        rho = np.atleast_1d(np.asarray(self.rho, dtype=float))
        want = max(n_groups - 1, 0)
        if rho.size == 1:
            return np.full(want, rho[0])
        if rho.size != want:
            raise InvalidInputError(f"rho: expected 1 or {want} values (rho_2..rho_G) for this arm, got {rho.size}")
        return rho


def backbone_frame(start_direction: np.ndarray, roll_rad: float) -> np.ndarray:
    """R_base_bb (3, 3): columns are the backbone frame's X, Y, Z axes in the base frame.

    Y is the start tangent; with roll 0, Z is the part of +Z0 perpendicular to it (+Y0 where the tangent is
    along Z0); a roll turns X and Z right-handedly about Y.
    """
    y = np.asarray(start_direction, dtype=float)
    y = y / np.linalg.norm(y)
    zp = Z0 - (Z0 @ y) * y
    if np.linalg.norm(zp) < 1e-6:
        zp = np.array([0.0, 1.0, 0.0]) - y[1] * y
    zp = zp / np.linalg.norm(zp)
    x = np.cross(y, zp)
    c, s = np.cos(roll_rad), np.sin(roll_rad)
    return np.stack([c * x - s * zp, y, s * x + c * zp], axis=1)


@dataclass
class _Closed:
    """The outcome of fitting and closing one backbone: joint positions, angles, or why not."""

    points: np.ndarray | None
    failure: Failure | None
    delta: float | None = None
    reason: str | None = None
    q: np.ndarray | None = None


@dataclass
class _Fit:
    points: np.ndarray | None  # (M+1, 3); arm-angle positions not yet placed
    failure: Failure | None
    joint: int | None = None  # U-joint number (1-based) where fitting failed


def _fit_backbone_joints(
    chain: Chain, layout: Layout, target: Target, curve: np.ndarray, rho_m: np.ndarray
) -> _Fit:
    """Released joint, one-link fits and equivalent links, from the tip down to position 2 (or 1)."""
    L = chain.link_length_m
    m = chain.n_ujoints
    pts = np.zeros((m + 1, 3))
    pts[m] = target.p_base_tip
    pts[m - 1] = target.p_base_tip - L * target.k_base_tip
    pos = float(curve.shape[0] - 1) - 1e-9
    for j in range(m - 2, max(layout.top, 1) - 1, -1):
        hit = first_crossing_below(curve, pts[j + 1], L, pos)
        if hit is None:
            return _Fit(None, Failure.FIT, j + 1)
        pts[j] = at_distance(pts[j + 1], hit[0], L)
        pos = hit[1]
    for g in range(layout.n_groups - 1, 0, -1):
        hit = first_crossing_below(curve, pts[2 * g + 2], rho_m[g - 1], pos)
        if hit is None:
            return _Fit(None, Failure.FIT, 2 * g + 1)
        pts[2 * g] = at_distance(pts[2 * g + 2], hit[0], rho_m[g - 1])
        pos = hit[1]
    return _Fit(pts, None)


def _leftover(layout: Layout, pts: np.ndarray, link_length_m: float) -> float:
    """rho_1 = |U1 U3| over L (G >= 1), or |U1 U2| over L where no equivalent link exists."""
    return float(np.linalg.norm(pts[2 if layout.n_groups >= 1 else 1])) / link_length_m


def default_curve_length(chain: Chain, params: IKParameters) -> float:
    layout = Layout(chain.n_ujoints)
    g = layout.n_groups
    rhos = params.rho_values(g)
    chords = (params.rho_target + float(np.sum(rhos))) if g >= 1 else 0.0
    return chain.link_length_m * (chords + layout.tail_links)


def solve_with(
    chain: Chain,
    target: Target,
    params: IKParameters = IKParameters(),
    q_reference: np.ndarray | None = None,
) -> IKResult:
    """One modified-modal attempt with explicit parameters, verified.  Tries the coefficient roots in order of
    bending energy unless ``params.root`` names one."""
    t_start = time.perf_counter()
    result = _attempt(chain, target, params, q_reference)
    return replace(result, solve_time_s=time.perf_counter() - t_start)


def _attempt(chain: Chain, target: Target, params: IKParameters, q_reference: np.ndarray | None) -> IKResult:
    layout = Layout(chain.n_ujoints)
    L = chain.link_length_m
    reach = _reach_failure(chain, target)
    if reach is not None:
        return IKResult.failed(Failure.OUT_OF_REACH, reach, params)
    g_count = layout.n_groups
    psi = params.psi_values(g_count)
    rho0 = params.rho_values(g_count)
    R = backbone_frame(np.asarray(params.start_direction), params.roll_rad)
    length = params.curve_length_m or default_curve_length(chain, params)
    if length < np.linalg.norm(target.p_base_tip) * (1 + 1e-6):
        return IKResult.failed(
            Failure.BACKBONE, f"curve length {length:.4g} m is shorter than the distance to the target", params
        )
    t0 = R[:, 1]
    w = params.end_tangent_weight
    tau = (1 - w) * t0 + w * target.k_base_tip
    if np.linalg.norm(tau) < 1e-6:
        tau = t0
    e_phi, e_mu = bb.end_direction_coefficients(R.T @ tau)
    roots = bb.solve_coefficients(R.T @ target.p_base_tip, length, e_phi, e_mu)
    if roots.shape[0] == 0:
        return IKResult.failed(Failure.BACKBONE, "no backbone coefficients reach the target", params)
    order = range(roots.shape[0]) if params.root is None else [params.root]
    last: IKResult | None = None
    for r in order:
        if r >= roots.shape[0]:
            return IKResult.failed(Failure.BACKBONE, f"root {r} does not exist ({roots.shape[0]} found)", params)
        coeffs = roots[r]
        if g_count == 0 and chain.n_ujoints >= 3 and params.curve_length_m is None:
            # No equivalent link to adjust: only the curve length can put U2 one link from U1.
            found = _length_for_one_link_chain(chain, layout, target, R, length, coeffs)
            if found is not None:
                length, coeffs = found
        curve = bb.sample_curve(coeffs, length, CURVE_SAMPLES) @ R.T
        closed = _fit_and_close(chain, layout, target, curve, psi, rho0, params, q_reference)
        solved = SolvedParameters.from_points(
            psi=psi,
            points=closed.points,
            link_length_m=L,
            layout=layout,
            delta=closed.delta,
            curve_length_m=length,
            coefficients=coeffs,
            root=r,
            params=params,
        )
        if closed.failure is None:
            return verify(chain, target, closed.q, solved, closed.points)
        last = IKResult.failed(closed.failure, closed.reason, params, solved)
    assert last is not None
    return last


def _length_for_one_link_chain(
    chain: Chain, layout: Layout, target: Target, R: np.ndarray, length0: float, coeffs0: np.ndarray
) -> tuple[float, np.ndarray] | None:
    """Curve length (and coefficients, followed by continuation from ``coeffs0``) at which one-link fitting
    down the backbone leaves U2 exactly one link from U1; None if no length in a range around ``length0``
    does."""
    L = chain.link_length_m
    p_bb = R.T @ target.p_base_tip

    def residual(length: float) -> tuple[float, np.ndarray | None]:
        roots = bb.solve_coefficients(p_bb, length, coeffs0[3], coeffs0[4], starts=coeffs0[None, :3])
        if roots.shape[0] == 0:
            return np.nan, None
        curve = bb.sample_curve(roots[0], length, CURVE_SAMPLES) @ R.T
        fit = _fit_backbone_joints(chain, layout, target, curve, np.zeros(0))
        if fit.points is None:
            return np.nan, None
        return _leftover(layout, fit.points, L) - 1.0, roots[0]

    dist = float(np.linalg.norm(target.p_base_tip))
    grid = np.linspace(max(dist * 1.001, length0 - 1.5 * L), length0 + 1.5 * L, 13)
    vals = np.array([residual(x)[0] for x in grid])
    for i in range(len(grid) - 1):
        if np.isfinite(vals[i]) and np.isfinite(vals[i + 1]) and vals[i] * vals[i + 1] <= 0:
            fb = vals[i]
            x = brentq(lambda v, fb=fb: _nan_to(residual(v)[0], fb), grid[i], grid[i + 1], xtol=1e-14)
            f, c = residual(x)
            if c is not None and abs(f) < 1e-10:
                return x, c
    return None


def _reach_failure(chain: Chain, target: Target) -> str | None:
    L = chain.link_length_m
    m = chain.n_ujoints
    dist = float(np.linalg.norm(target.p_base_tip))
    if dist > m * L * (1 + 1e-12):
        return f"the target is {dist:.4g} m from the base, beyond the arm's length {m * L:.4g} m"
    wrist = float(np.linalg.norm(target.p_base_tip - L * target.k_base_tip))
    if wrist > (m - 1) * L * (1 + 1e-12):
        return (
            f"the last U-joint would sit {wrist:.4g} m from the base, beyond the {(m - 1) * L:.4g} m "
            "the other links reach"
        )
    return None


def _fit_and_close(
    chain: Chain,
    layout: Layout,
    target: Target,
    curve: np.ndarray,
    psi: np.ndarray,
    rho0: np.ndarray,
    params: IKParameters,
    q_reference: np.ndarray | None,
) -> _Closed:
    """Fit the backbone joints with the rho adjustment, place the arm-angle joints, solve the angles."""
    L = chain.link_length_m
    g_count = layout.n_groups
    delta = 0.0
    if g_count >= 2 and params.rho_adjust:
        # Keep off the ends of the range: rho = 2 L is the straight, singular pair whose arm angle means nothing.
        lo = RHO_MIN - float(np.min(rho0)) + RHO_MARGIN
        hi = RHO_MAX - float(np.max(rho0)) - RHO_MARGIN

        def residual(d: float) -> tuple[float, _Fit]:
            fit = _fit_backbone_joints(chain, layout, target, curve, (rho0 + d) * L)
            if fit.points is None:
                return np.nan, fit
            return _leftover(layout, fit.points, L) - params.rho_target, fit

        grid = np.linspace(lo, hi, 9)
        evals = [residual(d) for d in grid]
        vals = np.array([e[0] for e in evals])
        fit = None
        for i in range(len(grid) - 1):
            if np.isfinite(vals[i]) and np.isfinite(vals[i + 1]) and vals[i] * vals[i + 1] <= 0:
                fallback = vals[i]
                d = brentq(lambda x, fb=fallback: _nan_to(residual(x)[0], fb), grid[i], grid[i + 1], xtol=1e-13)
                f, cand = residual(d)
                if np.isfinite(f) and abs(f) < 1e-7:
                    delta, fit = d, cand
                    break
        if fit is None:
            # rho_1 cannot equal the target: keep the Delta whose rho_1 is nearest it inside the range.
            best = None
            for d, (f, cand) in zip(grid, evals):
                if not np.isfinite(f):
                    continue
                r1 = f + params.rho_target
                if RHO_MIN <= r1 <= RHO_MAX and (best is None or abs(f) < abs(best[1])):
                    best = (d, f, cand)
            if best is None:
                failed = [e[1] for e in evals if e[1].points is None]
                if failed and len(failed) == len(evals):
                    return _Closed(None, Failure.FIT, reason=f"fitting failed at U{failed[0].joint}")
                return _Closed(None, Failure.RHO, reason="no rho adjustment brings rho_1 into [sqrt 2, 2] L")
            delta, _, fit = best
    else:
        fit = _fit_backbone_joints(chain, layout, target, curve, rho0 * L)
        if fit.points is None:
            return _Closed(None, Failure.FIT, reason=f"fitting failed at U{fit.joint}")
    pts = fit.points
    leftover = _leftover(layout, pts, L)
    if g_count >= 1:
        if not RHO_MIN - 1e-12 <= leftover <= RHO_MAX:
            return _Closed(pts, Failure.RHO, delta, f"rho_1 = {leftover:.4f} L lies outside [sqrt 2, 2] L")
        for g in range(g_count):
            pts[2 * g + 1] = place_arm_joint(pts[2 * g], pts[2 * g + 2], psi[g], L, pts[0])
    elif abs(leftover - 1.0) > 1e-9 * max(1.0, chain.n_ujoints):
        return _Closed(pts, Failure.FIT, delta, f"|U1 U2| = {leftover:.6f} L, not one link")
    q, in_limits = joint_angles_from_points(chain, pts, q_reference)
    if not in_limits:
        over = np.flatnonzero(np.abs(q) > chain.joint_limit_rad)
        j = int(over[0]) if over.size else 0
        reason = (
            f"joint {j + 1} (U{j // 2 + 1}) needs {np.degrees(q[j]):.2f} deg, beyond the "
            f"{np.degrees(chain.joint_limit_rad):.4g} deg limit"
        )
        return _Closed(pts, Failure.JOINT_LIMIT, delta, reason)
    return _Closed(pts, None, delta, None, q)


def _nan_to(x: float, fallback: float) -> float:
    return x if np.isfinite(x) else fallback


def _start_directions(target: Target, first: np.ndarray) -> Iterator[np.ndarray]:
    yield first
    perp = target.p_base_tip - (target.p_base_tip @ X0) * X0
    if np.linalg.norm(perp) > 1e-9:
        perp = perp / np.linalg.norm(perp)
        for a_deg in (40.0, 65.0):
            a = np.radians(a_deg)
            yield np.cos(a) * X0 + np.sin(a) * perp


def candidate_parameters(chain: Chain, target: Target, params: IKParameters) -> Iterator[IKParameters]:
    """The deterministic sequence of backbone settings :func:`solve` tries, the user's own first."""
    yield params
    L = chain.link_length_m
    l0 = params.curve_length_m or default_curve_length(chain, params)
    dist = float(np.linalg.norm(target.p_base_tip))
    lengths = [l0 + L * o for o in (0.0, 0.6, -0.6, 1.2, -1.2, 1.8)]
    lengths = [x for x in lengths if x > dist * 1.02]
    if not lengths:
        lengths = [dist * 1.05, dist * 1.15]
    weights = [params.end_tangent_weight] + [w for w in (0.5, 0.0) if w != params.end_tangent_weight]
    for t0 in _start_directions(target, np.asarray(params.start_direction)):
        for roll in (0.0, 0.5 * np.pi, np.pi, -0.5 * np.pi):
            for length in lengths:
                for w in weights:
                    cand = replace(
                        params,
                        start_direction=tuple(t0),
                        roll_rad=params.roll_rad + roll,
                        curve_length_m=length,
                        end_tangent_weight=w,
                    )
                    if cand != params:
                        yield cand


def solve(
    chain: Chain,
    target: Target,
    params: IKParameters = IKParameters(),
    q_reference: np.ndarray | None = None,
    search: bool = True,
    warm: IKParameters | None = None,
) -> IKResult:
    """Solve a pose target, keeping the user's psi and rho.

    With ``search`` the backbone freedoms are turned (:func:`candidate_parameters`) until an attempt succeeds;
    ``warm`` (the parameters of a solved neighbour, e.g. the previous node) is tried first.  The result of the
    first success, or of the most informative failure, is returned with the number of attempts made.
    """
    t_start = time.perf_counter()
    first = solve_with(chain, target, warm if warm is not None else params, q_reference)
    attempts = 1
    best = first
    if not first.success and search:
        for cand in candidate_parameters(chain, target, params):
            if first.failure is Failure.OUT_OF_REACH:
                break
            res = _attempt(chain, target, cand, q_reference)
            attempts += 1
            if res.success:
                best = res
                break
            if res.failure.rank > best.failure.rank:
                best = res
    return replace(best, solve_time_s=time.perf_counter() - t_start, attempts=attempts)


def arm_angles_of_points(chain: Chain, points: np.ndarray) -> np.ndarray:
    """psi_1..psi_G (G,) of a solved arm's joint positions (M+1, 3)."""
    layout = Layout(chain.n_ujoints)
    return np.array(
        [arm_angle_of(points[2 * g], points[2 * g + 2], points[2 * g + 1], points[0]) for g in range(layout.n_groups)]
    )
