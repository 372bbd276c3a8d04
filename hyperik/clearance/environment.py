"""What surrounds the arm, as plain specifications (a generated truss, mesh files, primitives): the contract
between the mission files, the geometry built from them and the collision model.  Poses are an origin (m) and
roll-pitch-yaw angles (rad, applied as ``Rz(yaw) Ry(pitch) Rx(roll)``) in the base frame.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hyperik.errors import InvalidInputError


def _vec3(name: str, value, positive: bool = False) -> tuple[float, float, float]:
    v = np.asarray(value, dtype=float).reshape(-1)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise InvalidInputError(f"{name}: must be a finite 3-vector, got {value!r}")
    if positive and np.any(v <= 0):
        raise InvalidInputError(f"{name}: every component must be positive, got {value!r}")
    return (float(v[0]), float(v[1]), float(v[2]))


def positive_number(name: str, value) -> float:
    """``value`` as a float, or InvalidInputError naming ``name`` where it is not a positive finite number."""
    v = float(value)
    if not np.isfinite(v) or v <= 0:
        raise InvalidInputError(f"{name}: must be a positive finite number, got {value!r}")
    return v


@dataclass(frozen=True)
class Pose:
    """A rigid pose in the base frame: ``origin_m`` (3,) and ``rpy_rad`` (3,) roll, pitch, yaw."""

    origin_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy_rad: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "origin_m", _vec3("origin_m", self.origin_m))
        object.__setattr__(self, "rpy_rad", _vec3("rpy", self.rpy_rad))

    @property
    def T_base_local(self) -> np.ndarray:
        """(4, 4) homogeneous transform mapping local coordinates to the base frame."""
        r, p, y = self.rpy_rad
        cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
        R = np.array(
            [
                [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                [-sp, cp * sr, cp * cr],
            ]
        )
        T = np.eye(4)
        T[:3, :3] = R
        T[:3, 3] = self.origin_m
        return T


@dataclass(frozen=True)
class TrussSpec:
    """A space-station style square truss of ``bays`` = (nx, ny, nz) cubic bays of edge ``bay_size_m``: round
    struts of ``strut_radius_m`` along every bay edge and, with ``diagonals``, across every outer bay face."""

    bay_size_m: float = 0.4
    bays: tuple[int, int, int] = (3, 1, 1)
    strut_radius_m: float = 0.01
    diagonals: bool = True
    pose: Pose = field(default_factory=Pose)

    def __post_init__(self) -> None:
        object.__setattr__(self, "bay_size_m", positive_number("bay_size_m", self.bay_size_m))
        object.__setattr__(self, "strut_radius_m", positive_number("strut_radius_m", self.strut_radius_m))
        bays = tuple(int(b) for b in self.bays)
        if len(bays) != 3 or any(b < 1 for b in bays):
            raise InvalidInputError(f"bays: must be three whole numbers >= 1, got {self.bays!r}")
        object.__setattr__(self, "bays", bays)
        if self.strut_radius_m * 2 >= self.bay_size_m:
            raise InvalidInputError("strut_radius_m: a strut must be thinner than half a bay")


UNIT_M = {"m": 1.0, "mm": 1e-3, "in": 0.0254}  # the length units a mesh file may be in, in metres


@dataclass(frozen=True)
class MeshSpec:
    """Any mesh file trimesh reads (STL, OBJ, PLY, GLB), its coordinates in ``unit`` (a key of :data:`UNIT_M`),
    placed by ``pose`` (the origin in metres)."""

    path: Path
    pose: Pose = field(default_factory=Pose)
    unit: str = "m"

    def __post_init__(self) -> None:
        if self.unit not in UNIT_M:
            raise InvalidInputError(f"unit: must be one of {', '.join(UNIT_M)}, got {self.unit!r}")


@dataclass(frozen=True)
class PrimitiveSpec:
    """A box (``size_m`` full edge lengths), sphere (``radius_m``) or cylinder (``radius_m``, ``length_m`` along
    its local z, centred) placed by ``pose``."""

    kind: str
    size_m: tuple[float, float, float] | None = None
    radius_m: float | None = None
    length_m: float | None = None
    pose: Pose = field(default_factory=Pose)
    name: str | None = None

    def __post_init__(self) -> None:
        kinds = ("box", "sphere", "cylinder")
        if self.kind not in kinds:
            raise InvalidInputError(f"kind: must be one of {', '.join(kinds)}, got {self.kind!r}")
        if self.kind == "box":
            if self.size_m is None:
                raise InvalidInputError("size_m: a box needs its three edge lengths")
            object.__setattr__(self, "size_m", _vec3("size_m", self.size_m, positive=True))
        else:
            if self.radius_m is None:
                raise InvalidInputError(f"radius_m: a {self.kind} needs a radius")
            object.__setattr__(self, "radius_m", positive_number("radius_m", self.radius_m))
        if self.kind == "cylinder":
            if self.length_m is None:
                raise InvalidInputError("length_m: a cylinder needs a length")
            object.__setattr__(self, "length_m", positive_number("length_m", self.length_m))


@dataclass(frozen=True)
class EnvironmentSpec:
    """Everything around the arm; empty means free space.  ``clearance_margin_m`` is the clearance the plan
    must keep between the arm's surface and any obstacle (and between non-adjacent links)."""

    truss: TrussSpec | None = None
    meshes: tuple[MeshSpec, ...] = ()
    primitives: tuple[PrimitiveSpec, ...] = ()
    clearance_margin_m: float = 0.01

    def __post_init__(self) -> None:
        m = float(self.clearance_margin_m)
        if not np.isfinite(m) or m < 0:
            raise InvalidInputError(f"clearance_margin_m: must be a finite number >= 0, got {self.clearance_margin_m!r}")
        object.__setattr__(self, "clearance_margin_m", m)
        object.__setattr__(self, "meshes", tuple(self.meshes))
        object.__setattr__(self, "primitives", tuple(self.primitives))

    @property
    def is_empty(self) -> bool:
        return self.truss is None and not self.meshes and not self.primitives
