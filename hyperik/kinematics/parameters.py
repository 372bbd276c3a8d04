"""What an IK call is asked: the pose target, the backbone setting and the knobs of one modified-modal
solution, and their forms for the compiled kernels (:meth:`BackboneSetting.row`, :class:`ArmShape`)."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import NamedTuple

import numpy as np

from hyperik.errors import InvalidInputError
from hyperik.kinematics.chain import Chain

RHO_MIN = float(np.sqrt(2.0))
RHO_MAX = 2.0
REACH_LENGTH_SLACK = 1.05  # a backbone too short for a target is lengthened to this times its distance
ROW_SIZE = 6  # a backbone setting as the kernels take it: start direction (3), roll, curve length, weight


def trusted(cls: type, **fields) -> object:
    """The frozen dataclass ``cls`` of ``fields`` valid by construction, without its costly checks."""
    new = object.__new__(cls)
    new.__dict__.update(fields)
    return new


def row_norms(v: np.ndarray) -> np.ndarray:
    """Norms (K,) of the rows of ``v`` (K, 3) by ``numpy.linalg.norm``'s dot product: a direction normalized
    alone (:class:`Target`) and in a batch is the same to the last bit."""
    return np.array([np.sqrt(row @ row) for row in v])


@dataclass(frozen=True)
class Target:
    """A pose target: end point ``p_base_tip`` (3,) in metres and end direction ``k_base_tip`` (3,), normalized."""

    p_base_tip: np.ndarray
    k_base_tip: np.ndarray

    def __post_init__(self) -> None:
        # own contiguous copies: the kernels refuse strided views, and the caller's array may change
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
class BackboneSetting:
    """The knobs of the backbone curve that the paper leaves open: ``start_direction`` (its unit tangent at
    the base), ``roll_rad`` about it (0: backbone Z in the plane of it and +Z0), ``curve_length_m`` (None: the
    default), ``end_tangent_weight`` w in [0, 1] (the curve ends along (1 - w) start_direction + w k)."""

    start_direction: tuple[float, float, float] = (1.0, 0.0, 0.0)
    roll_rad: float = 0.0
    curve_length_m: float | None = None
    end_tangent_weight: float = 1.0

    def __post_init__(self) -> None:
        if not np.isfinite(self.roll_rad):
            raise InvalidInputError(f"roll_rad: must be finite, got {self.roll_rad!r}")
        if not (np.isfinite(self.end_tangent_weight) and 0.0 <= self.end_tangent_weight <= 1.0):
            raise InvalidInputError(f"end_tangent_weight: must lie in [0, 1], got {self.end_tangent_weight}")
        if self.curve_length_m is not None and not (np.isfinite(self.curve_length_m) and self.curve_length_m > 0):
            raise InvalidInputError(f"curve_length_m: must be positive, got {self.curve_length_m}")
        d = np.asarray(self.start_direction, dtype=float)
        if d.shape != (3,) or not np.all(np.isfinite(d)) or np.linalg.norm(d) < 1e-12:
            raise InvalidInputError("start_direction: must be a non-zero finite 3-vector")
        object.__setattr__(self, "start_direction", tuple(float(x) for x in d / np.linalg.norm(d)))
        object.__setattr__(self, "roll_rad", float(self.roll_rad))
        object.__setattr__(self, "end_tangent_weight", float(self.end_tangent_weight))

    def row(self, default_length_m: float) -> np.ndarray:
        """The kernels' row (6,): start direction, roll (rad), curve length (m, or ``default_length_m``),
        end-tangent weight."""
        length = default_length_m if self.curve_length_m is None else self.curve_length_m
        return np.array([*self.start_direction, self.roll_rad, length, self.end_tangent_weight], dtype=float)

    @classmethod
    def from_row(cls, row: np.ndarray) -> BackboneSetting:
        """The setting of a kernel row (6,), valid by construction (:func:`trusted`)."""
        return trusted(
            cls, start_direction=(float(row[0]), float(row[1]), float(row[2])), roll_rad=float(row[3]),
            curve_length_m=float(row[4]), end_tangent_weight=float(row[5]),
        )

    def to_dict(self) -> dict:
        return {**asdict(self), "start_direction": list(self.start_direction)}


class ArmShape(NamedTuple):
    """The arm knobs for the kernels: ``psi`` (G,) rad, ``rho0`` (G-1,) and ``rho_target`` in L, adjust."""

    psi: np.ndarray
    rho0: np.ndarray
    rho_target: float
    rho_adjust: bool


@dataclass(frozen=True)
class IKParameters:
    """The knobs of one modified-modal solution.

    - ``psi_rad``: arm angles psi_1..psi_G (rad), one value or one per group.
    - ``rho_target``: the wanted rho_1 = |U1 U3| / L; ``rho``: rho_2..rho_G / L, one value or G-1.
    - ``rho_adjust``: shift rho_2..rho_G by a common Delta until rho_1 = rho_target (else the Delta whose
      rho_1 is nearest it inside [sqrt 2, 2]).
    - ``root``: which coefficient root ``solve_with`` uses, in the order tried (0: the first start's); None
      tries them in order.
    - ``coefficients_guess``: a1, a2, a3 of a solved neighbour: the first Newton start, and its nearest root
      first, so consecutive nodes keep the same backbone.
    """

    psi_rad: float | tuple[float, ...] = 0.0
    rho_target: float = 1.7
    rho: float | tuple[float, ...] = 1.7
    rho_adjust: bool = True
    backbone: BackboneSetting = field(default_factory=BackboneSetting)
    root: int | None = None
    coefficients_guess: tuple[float, float, float] | None = None

    def __post_init__(self) -> None:
        if not np.isfinite(self.rho_target):
            raise InvalidInputError(f"rho_target: must be finite, got {self.rho_target!r}")
        if not RHO_MIN - 1e-12 <= self.rho_target <= RHO_MAX + 1e-12:
            raise InvalidInputError(f"rho_target: must lie in [sqrt 2, 2] (in L), got {self.rho_target}")
        for r in np.atleast_1d(self.rho):
            if not np.isfinite(r) or not RHO_MIN - 1e-12 <= r <= RHO_MAX + 1e-12:
                raise InvalidInputError(f"rho: every value must lie in [sqrt 2, 2] (in L), got {r}")
        if not np.all(np.isfinite(np.atleast_1d(self.psi_rad))):
            raise InvalidInputError("psi: every value must be finite")
        if not isinstance(self.backbone, BackboneSetting):
            raise InvalidInputError(f"backbone: must be a BackboneSetting, got {self.backbone!r}")
        if self.coefficients_guess is not None:
            c = np.asarray(self.coefficients_guess, dtype=float).reshape(-1)
            if c.shape != (3,) or not np.all(np.isfinite(c)):
                raise InvalidInputError("coefficients_guess: must be three finite numbers (a1, a2, a3)")
            object.__setattr__(self, "coefficients_guess", tuple(float(x) for x in c))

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

    def arm_shape(self, n_groups: int) -> ArmShape:
        """The arm knobs for G = ``n_groups``, their counts checked."""
        psi = np.array(self.psi_values(n_groups), dtype=float)
        return ArmShape(psi, np.array(self.rho_values(n_groups), dtype=float), float(self.rho_target),
                        bool(self.rho_adjust))

    def with_backbone(self, backbone: BackboneSetting) -> IKParameters:
        """A copy on another backbone setting (both valid already: no checks run)."""
        return trusted(IKParameters, **{**self.__dict__, "backbone": backbone})


def default_curve_length(chain: Chain, params: IKParameters) -> float:
    """The default curve length (m): ``L (rho_target + sum rho_2..rho_G + the tail links)``."""
    layout = chain.layout
    g = layout.n_groups
    chords = (params.rho_target + float(np.sum(params.rho_values(g)))) if g >= 1 else 0.0
    return chain.link_length_m * (chords + layout.tail_links)


def resolved_length(chain: Chain, params: IKParameters) -> float:
    """The curve length (m) of ``params``' backbone: its own, or the default."""
    own = params.backbone.curve_length_m
    return own if own is not None else default_curve_length(chain, params)


def reaching(chain: Chain, params: IKParameters, p_base_tip: np.ndarray) -> IKParameters:
    """``params``, or where its default curve is shorter than the distance to ``p_base_tip`` (3,) m, a copy
    whose rho_target and rho are the one value in [sqrt 2, 2] that makes it ``REACH_LENGTH_SLACK`` times that
    (2 where none does).  An own curve length, or an arm without equivalent links, is kept."""
    layout = chain.layout
    g = layout.n_groups
    if params.backbone.curve_length_m is not None or g == 0:
        return params
    distance_m = float(np.linalg.norm(p_base_tip))
    if default_curve_length(chain, params) >= distance_m:
        return params
    want_m = REACH_LENGTH_SLACK * distance_m
    rho = float(np.clip((want_m / chain.link_length_m - layout.tail_links) / g, RHO_MIN, RHO_MAX))
    return trusted(IKParameters, **{**params.__dict__, "rho_target": rho, "rho": rho})
