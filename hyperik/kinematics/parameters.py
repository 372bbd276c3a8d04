"""What an IK call is asked: the pose target and the knobs of one modified-modal solution."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hyperik.errors import InvalidInputError

RHO_MIN = float(np.sqrt(2.0))
RHO_MAX = 2.0


def row_norms(v: np.ndarray) -> np.ndarray:
    """Euclidean norms (K,) of the rows of ``v`` (K, 3), each by the same dot product ``numpy.linalg.norm``
    takes: a direction normalized alone (:class:`Target`) and in a batch (:func:`hyperik.kinematics.batch.solve_batch`)
    is the same to the last bit."""
    return np.array([np.sqrt(row @ row) for row in v])


@dataclass(frozen=True)
class Target:
    """A pose target: end point ``p_base_tip`` (3,) in metres and end direction ``k_base_tip`` (3,), normalized."""

    p_base_tip: np.ndarray
    k_base_tip: np.ndarray

    def __post_init__(self) -> None:
        # Own contiguous copies: a column of a 4x4 pose is a strided view, which the compiled kernels refuse, and
        # a frozen target must not change with the caller's array.
        p = np.array(self.p_base_tip, dtype=float).reshape(-1)
        k = np.array(self.k_base_tip, dtype=float).reshape(-1)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise InvalidInputError(f"position: must be a finite 3-vector, got {self.p_base_tip!r}")
        if k.shape != (3,) or not np.all(np.isfinite(k)):
            raise InvalidInputError(f"direction: must be a finite 3-vector, got {self.k_base_tip!r}")
        norm = row_norms(k[None, :])[0]
        if norm < 1e-12:
            raise InvalidInputError("direction: must be a non-zero 3-vector")
        object.__setattr__(self, "p_base_tip", p)
        object.__setattr__(self, "k_base_tip", k / norm)


@dataclass(frozen=True)
class IKParameters:
    """The knobs of one modified-modal solution.

    - ``psi_rad``: arm angles psi_1..psi_G (rad), one value for all groups or one per group; default 0.  The
      convention is in :mod:`hyperik.kinematics.arm_angles`.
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
    - ``root``: which coefficient root to use, numbered in the order tried (0: the root reached from the first
      start, the coefficients guess or a = 0; then by bending energy, or nearest the guess); None tries them in
      order.
    - ``coefficients_guess``: a1, a2, a3 of a solved neighbour (the previous node); Newton also starts there
      and, with ``root`` None, the root nearest it is tried first, so consecutive nodes keep the same backbone.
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
    coefficients_guess: tuple[float, float, float] | None = None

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
        if self.coefficients_guess is not None:
            c = np.asarray(self.coefficients_guess, dtype=float).reshape(-1)
            if c.shape != (3,) or not np.all(np.isfinite(c)):
                raise InvalidInputError("coefficients_guess: must be three finite numbers (a1, a2, a3)")
            object.__setattr__(self, "coefficients_guess", tuple(float(x) for x in c))

    def with_checked_knobs(
        self, start_direction: tuple[float, float, float], roll_rad: float, curve_length_m: float,
        end_tangent_weight: float,
    ) -> IKParameters:
        """A copy with new backbone knobs that are known to be valid (a unit start direction of floats, a
        finite roll, a positive curve length, a weight in [0, 1]): the search's candidates, made without
        running the checks again (they cost more than the rest of an attempt's bookkeeping)."""
        new = object.__new__(IKParameters)
        new.__dict__.update(self.__dict__)
        new.__dict__.update(
            start_direction=start_direction, roll_rad=roll_rad, curve_length_m=curve_length_m,
            end_tangent_weight=end_tangent_weight,
        )
        return new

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
