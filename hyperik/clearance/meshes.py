"""The mesh files a mission brings: read once, cleaned, scaled to metres, posed, with their tree, kept per
process (reading a big mesh and building its tree takes seconds) by the digest of the file, the pose and the
unit.  Cleaning drops the triangles without area and the repeated ones (of a group the same way round one is
kept; a pair facing opposite ways, the wall between two parts that touch, cancels).  A surface is closed when
every edge is used as often each way (then inside is exact); one that is not gets its orientations made
consistent (trimesh's ``fix_winding``), and one still open a warning.
"""

from __future__ import annotations

import hashlib
from collections import OrderedDict
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

from hyperik.clearance.bvh import TriangleTree, build_tree
from hyperik.clearance.environment import UNIT_M, MeshSpec
from hyperik.errors import InvalidInputError

CACHED_FILES = 4
CACHED_MODELS = 4

_files: OrderedDict[str, trimesh.Trimesh] = OrderedDict()
_models: OrderedDict[tuple, MeshModel] = OrderedDict()


class MeshReadError(InvalidInputError):
    """A mesh file that cannot be read (``why`` says why) or holds no triangles (``why`` None)."""

    def __init__(self, path: Path, why: str | None) -> None:
        problem = "holds no triangles" if why is None else f"could not be read as a mesh ({why})"
        super().__init__(f"mesh path: file {str(path)!r} {problem}")
        self.why = why


@dataclass(frozen=True)
class MeshModel:
    """One mesh of a mission in the base frame (m): ``mesh`` (cleaned, posed), its ``tree``, the triangles the
    file holds (``file_triangles``) and those kept (``triangles``), whether the surface is ``closed`` and any
    ``warnings`` about it (each naming the file)."""

    path: Path
    unit: str
    mesh: trimesh.Trimesh
    tree: TriangleTree
    file_triangles: int
    triangles: int
    closed: bool
    warnings: tuple[str, ...]

    def record(self) -> dict:
        """What summary.json says of the mesh."""
        return {
            "path": str(self.path), "unit": self.unit, "triangles": self.triangles,
            "file_triangles": self.file_triangles, "closed": self.closed, "warnings": list(self.warnings),
        }


def read_mesh(path: Path) -> tuple[trimesh.Trimesh, str]:
    """The mesh in the file at ``path`` as written (its own unit and frame; shared: do not change it) and its
    digest.  InvalidInputError naming the path where the file is missing, unreadable, or without triangles."""
    path = Path(path)
    if not path.is_file():
        raise InvalidInputError(f"mesh path: file {str(path)!r} does not exist")
    with open(path, "rb") as f:
        key = hashlib.file_digest(f, "sha256").hexdigest()
    if key in _files:
        _files.move_to_end(key)
        return _files[key], key
    try:
        mesh = trimesh.load(path, force="mesh")
    except Exception as exc:  # trimesh raises many kinds of errors for unreadable files
        raise MeshReadError(path, f"{type(exc).__name__}: {exc}") from exc
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise MeshReadError(path, None)
    _remember(_files, key, mesh, CACHED_FILES)
    return mesh, key


def mesh_model(spec: MeshSpec, base_dir: Path) -> MeshModel:
    """The model of the mesh ``spec`` names (its path taken from ``base_dir`` unless absolute): read, cleaned,
    scaled from ``spec.unit`` to metres and posed, or the cached one of the same file, pose and unit."""
    path = Path(spec.path).expanduser()
    path = path if path.is_absolute() else Path(base_dir) / path
    raw, digest = read_mesh(path)
    key = (digest, spec.pose.origin_m, spec.pose.rpy_rad, spec.unit)
    if key in _models:
        _models.move_to_end(key)
        return _models[key]
    mesh = raw.copy()
    file_triangles = len(mesh.faces)
    mesh.update_faces(mesh.nondegenerate_faces())
    mesh.update_faces(_unrepeated(mesh.faces))
    mesh.remove_unreferenced_vertices()
    if len(mesh.faces) == 0:
        raise InvalidInputError(f"mesh path: file {str(path)!r} holds no triangle with an area")
    closed = closed_surface(mesh.faces)
    if not closed:
        repaired = mesh.copy()
        trimesh.repair.fix_winding(repaired)
        if closed_surface(repaired.faces):
            mesh, closed = repaired, True
    warnings: tuple[str, ...] = ()
    if not closed:
        open_edges = int(np.count_nonzero(_edge_balance(mesh.faces)))
        message = (
            f"mesh {spec.path}: the surface is open ({open_edges} edges are not bounded by its triangles both ways): "
            "it has an inside only where it encloses a point more than halfway (winding number above 1/2), so a "
            "solid given this way may be measured as a shell; close it to have it measured as a solid"
        )
        warnings = (message,)
    mesh.apply_scale(UNIT_M[spec.unit])
    mesh.apply_transform(spec.pose.T_base_local)
    model = MeshModel(path, spec.unit, mesh, build_tree(mesh.triangles, closed), file_triangles, len(mesh.faces),
                      closed, warnings)
    _remember(_models, key, model, CACHED_MODELS)
    return model


def _unrepeated(faces: np.ndarray) -> np.ndarray:
    """(F,) bool: the faces (F, 3) to keep of the groups with the same three corners: the first of a group that
    goes the way round most of them go, none where as many go each way."""
    lowest = np.argmin(faces, axis=1)
    turned = np.take_along_axis(faces, (lowest[:, None] + np.arange(3)) % 3, axis=1)  # smallest corner first
    sign = np.where(turned[:, 1] < turned[:, 2], 1, -1)
    key = np.column_stack([turned[:, 0], np.minimum(turned[:, 1], turned[:, 2]), np.maximum(turned[:, 1], turned[:, 2])])
    inverse = np.unique(key, axis=0, return_inverse=True)[1].reshape(-1)
    net = np.bincount(inverse, weights=sign)
    # of each group, in the order of the faces, the first that goes the net way round (none where net is 0)
    order = np.lexsort((np.arange(len(faces)), inverse))
    candidates = order[sign[order] == np.sign(net[inverse[order]])]
    pick = candidates[np.unique(inverse[candidates], return_index=True)[1]]
    keep = np.zeros(len(faces), bool)
    keep[pick] = True
    return keep


def _edge_balance(faces: np.ndarray) -> np.ndarray:
    """For every edge the faces use, how many more times from its lower vertex to its higher than back."""
    a = faces.reshape(-1)
    b = np.roll(faces, -1, axis=1).reshape(-1)
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    keys = lo.astype(np.int64) * (int(faces.max()) + 1) + hi
    _, inverse = np.unique(keys, return_inverse=True)
    return np.bincount(inverse.reshape(-1), weights=np.where(a < b, 1.0, -1.0))


def closed_surface(faces: np.ndarray) -> bool:
    """Whether the triangles ``faces`` (F, 3) (vertex indices) bound: every edge used equally often both ways."""
    return bool(np.all(_edge_balance(np.asarray(faces)) == 0.0))


def _remember(cache: OrderedDict, key, value, size: int) -> None:
    cache[key] = value
    cache.move_to_end(key)
    while len(cache) > size:
        cache.popitem(last=False)
