"""The masses of a free-floating servicer and its arm (kg, m, kg m^2).

The base is one rigid body: its mass, its centre of mass in the base frame (origin U1, the DH frame 0) and its
inertia about that centre, in base axes.  Link j of the arm (j = 1..M, from U_j to U_j+1) is one rigid body
centred at the link's middle, its inertia given in the DH frame 2j, whose x axis runs along the link (a solid
cylinder unless given).  The payload is a point mass at the end point T.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import NamedTuple

import numpy as np

from hyperik.errors import InvalidInputError

INERTIA_TOLERANCE = 1e-9  # relative slack of the symmetry and triangle-inequality checks of an inertia


class Bodies(NamedTuple):
    """The masses as the compiled kernels take them: ``base_com_m`` (3,), ``base_inertia_kgm2`` (3, 3),
    ``link_mass_kg`` (M,), ``link_inertia_kgm2`` (M, 3, 3)."""

    base_mass_kg: float
    base_com_m: np.ndarray
    base_inertia_kgm2: np.ndarray
    link_mass_kg: np.ndarray
    link_inertia_kgm2: np.ndarray
    payload_kg: float


def cylinder_inertia(mass_kg: float, radius_m: float, length_m: float) -> np.ndarray:
    """(3, 3) inertia of a solid cylinder about its centre, its axis along x: ``m r^2 / 2`` about the axis,
    ``m (3 r^2 + l^2) / 12`` across it."""
    axial = 0.5 * mass_kg * radius_m**2
    across = mass_kg * (3.0 * radius_m**2 + length_m**2) / 12.0
    return np.diag([axial, across, across])


def inertia_matrix(name: str, value) -> np.ndarray:
    """``value`` (3 principal moments, or a 3 x 3 matrix) as a symmetric (3, 3) inertia; raise naming
    ``name`` where it is not one a rigid body can have (positive moments obeying the triangle inequality)."""
    a = np.array(value, dtype=float)
    if a.shape == (3,):
        a = np.diag(a)
    if a.shape != (3, 3) or not np.all(np.isfinite(a)):
        raise InvalidInputError(f"{name}: must be 3 principal moments or a 3 x 3 matrix (kg m^2), got {value!r}")
    scale = float(np.max(np.abs(a))) or 1.0
    if np.max(np.abs(a - a.T)) > INERTIA_TOLERANCE * scale:
        r, c = np.unravel_index(int(np.argmax(np.abs(a - a.T))), (3, 3))
        raise InvalidInputError(
            f"{name}: must be a symmetric matrix, but row {r + 1} column {c + 1} is {a[r, c]:g} and row {c + 1} "
            f"column {r + 1} is {a[c, r]:g}"
        )
    a = 0.5 * (a + a.T)
    moments = np.linalg.eigvalsh(a)
    if moments[0] <= 0:
        raise InvalidInputError(f"{name}: its principal moments must be positive, got {moments.tolist()}")
    if moments[0] + moments[1] < moments[2] * (1.0 - INERTIA_TOLERANCE):
        raise InvalidInputError(
            f"{name}: no rigid body has these principal moments: the two smaller ({moments[0]:.6g}, "
            f"{moments[1]:.6g}) must add up to at least the largest ({moments[2]:.6g})"
        )
    return a


@dataclass(frozen=True, eq=False)
class MassModel:
    """The masses of a servicer with an M-link arm, shaped as :class:`Bodies`; the arrays are read-only."""

    base_mass_kg: float
    base_inertia_kgm2: np.ndarray
    base_com_m: np.ndarray
    link_mass_kg: np.ndarray
    link_inertia_kgm2: np.ndarray
    payload_kg: float = 0.0

    def __post_init__(self) -> None:
        mass = float(self.base_mass_kg)
        if not np.isfinite(mass) or mass <= 0:
            raise InvalidInputError(f"base mass_kg: must be a positive finite number, got {self.base_mass_kg!r}")
        links = np.array(self.link_mass_kg, dtype=float).reshape(-1)
        if links.size < 1 or not np.all(np.isfinite(links)) or np.any(links <= 0):
            raise InvalidInputError(f"link_mass_kg: every link mass must be positive, got {self.link_mass_kg!r}")
        inertias = np.array(self.link_inertia_kgm2, dtype=float)
        if inertias.shape != (links.size, 3, 3):
            why = f"expected shape ({links.size}, 3, 3), got {inertias.shape}"
            raise InvalidInputError(f"link_inertia_kgm2: {why}")
        inertias = np.array([inertia_matrix(f"link_inertia_kgm2[{j}]", m) for j, m in enumerate(inertias)])
        com = np.array(self.base_com_m, dtype=float)
        if com.shape != (3,) or not np.all(np.isfinite(com)):
            raise InvalidInputError(f"base com_m: must be a finite 3-vector, got {self.base_com_m!r}")
        payload = float(self.payload_kg)
        if not np.isfinite(payload) or payload < 0:
            raise InvalidInputError(f"payload_kg: must be a finite number >= 0, got {self.payload_kg!r}")
        for name, value in (
            ("base_inertia_kgm2", inertia_matrix("base inertia_kgm2", self.base_inertia_kgm2)),
            ("base_com_m", com), ("link_mass_kg", links), ("link_inertia_kgm2", inertias),
        ):
            value.setflags(write=False)
            object.__setattr__(self, name, value)
        object.__setattr__(self, "base_mass_kg", mass)
        object.__setattr__(self, "payload_kg", payload)

    @classmethod
    def of(cls, n_links: int, link_length_m: float, link_radius_m: float, base_mass_kg: float,
           base_inertia_kgm2, base_com_m=(0.0, 0.0, 0.0), link_mass_kg=1.0, link_inertia_kgm2=None,
           payload_kg: float = 0.0) -> MassModel:
        """The masses of a base and an ``n_links``-link arm: ``link_mass_kg`` one mass for every link or one
        per link; ``link_inertia_kgm2`` (3 moments or 3 x 3, the same for every link) or, where None, each
        link a solid cylinder of ``link_radius_m`` and ``link_length_m``."""
        if np.size(link_mass_kg) not in (1, n_links):
            why = f"expected one mass or {n_links} (one per link), got {np.size(link_mass_kg)}"
            raise InvalidInputError(f"link_mass_kg: {why}")
        masses = np.broadcast_to(np.array(link_mass_kg, dtype=float).reshape(-1), (n_links,))
        if link_inertia_kgm2 is None:
            inertias = np.array([cylinder_inertia(m, link_radius_m, link_length_m) for m in masses])
        else:
            inertias = np.broadcast_to(inertia_matrix("link_inertia_kgm2", link_inertia_kgm2), (n_links, 3, 3))
        return cls(base_mass_kg, base_inertia_kgm2, base_com_m, masses.copy(), inertias.copy(), payload_kg)

    @property
    def n_links(self) -> int:
        return int(self.link_mass_kg.size)

    @property
    def arm_mass_kg(self) -> float:
        """The arm's links and the payload."""
        return float(self.link_mass_kg.sum() + self.payload_kg)

    @property
    def total_mass_kg(self) -> float:
        return self.base_mass_kg + self.arm_mass_kg

    @cached_property
    def bodies(self) -> Bodies:
        """Writable contiguous copies, so that each kernel compiles once."""
        return Bodies(self.base_mass_kg, self.base_com_m.copy(), self.base_inertia_kgm2.copy(),
                      self.link_mass_kg.copy(), self.link_inertia_kgm2.copy(), self.payload_kg)
