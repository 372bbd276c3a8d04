"""The fixed 3-D view the pictures share: its box, the scene's triangles, where points fall on the screen and
where node labels go.  Lengths in m; screen positions in display pixels (origin bottom left)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from mpl_toolkits.mplot3d import proj3d

from hyperik.errors import InvalidInputError
from hyperik.kinematics.chain import Chain

ELEVATION_DEG, AZIMUTH_DEG = 22.0, -58.0  # the view of every 3-D picture (and the 3-D view's start)
MAX_SCENE_FACES = 8000
SCENE_RGB = np.array([0.42, 0.47, 0.56])  # steel grey-blue, light faces lighter
LIGHT = np.array([0.35, -0.45, 0.82]) / np.linalg.norm([0.35, -0.45, 0.82])
# Where a label may go around its point, in order of preference: up right, right, down right, up, down, ...
LABEL_DIRECTIONS = np.array([(1, 1), (1, 0), (1, -1), (0, 1), (0, -1), (-1, 1), (-1, 0), (-1, -1)], float)
LABEL_RINGS = 6  # tries at 1, 2, ... LABEL_RINGS label heights from the point
LABEL_SPACING_PX = 3.0  # kept between two labels, so that "4" and "0" side by side do not read "40"
SCENE_WHOLE_RATIO = 2.5  # a view holds the whole scene where its box is at most this many times the arm's
SCENE_REACH = 0.2  # else the scene up to this share of the arm's length beyond the arm's poses
MIN_SIDE = 0.2  # of the arm's length: the least side of a view
VIEW_PAD = 0.03  # of the view's largest side, on each side of every axis
ARM_COLOUR, NEAR_COLOUR, CLASH_COLOUR = "#2b6cb0", "#dd6b20", "#c53030"


def clearance_colour(clearance_m: float, margin_m: float | None) -> str:
    """The arm's colour: red below the margin (or touching), orange within twice the margin, else blue."""
    if not math.isfinite(clearance_m):
        return ARM_COLOUR
    margin = margin_m if margin_m is not None and margin_m > 0 else 0.0
    if clearance_m <= 0 or clearance_m < margin:
        return CLASH_COLOUR
    return NEAR_COLOUR if clearance_m < 2 * margin else ARM_COLOUR


def clearance_text(clearance_m: float, margin_m: float | None) -> str:
    """``clearance 12.3 mm (margin 10 mm)``, or what stands for it."""
    if math.isinf(clearance_m) and clearance_m > 0:
        return "no environment"
    if not math.isfinite(clearance_m):
        return "clearance n/a"
    text = f"clearance {1e3 * clearance_m:.1f} mm"
    return text + (f" (margin {1e3 * margin_m:.0f} mm)" if margin_m else "")


@dataclass(frozen=True)
class ViewBox:
    """The box a 3-D picture shows: ``centre`` (3,) m and half sides ``half_m`` (3,) m; ``cropped`` says in
    words where the scene goes on beyond it ("" where it holds the whole scene)."""

    centre: np.ndarray
    half_m: np.ndarray
    cropped: str = ""

    def __post_init__(self) -> None:
        for name in ("centre", "half_m"):
            value = np.array(getattr(self, name), dtype=float).reshape(-1)
            if value.shape != (3,) or not np.all(np.isfinite(value)):
                raise InvalidInputError(f"{name}: expected 3 finite numbers, got {getattr(self, name)!r}")
            value.setflags(write=False)
            object.__setattr__(self, name, value)
        if np.any(self.half_m <= 0):
            raise InvalidInputError(f"half_m: must be positive, got {self.half_m}")

    @property
    def half(self) -> float:
        """The largest half side (m)."""
        return float(self.half_m.max())

    @property
    def bounds_m(self) -> np.ndarray:
        """(2, 3) the least and greatest corner (m)."""
        return np.array([self.centre - self.half_m, self.centre + self.half_m])


def view_box(chain: Chain, points: list[np.ndarray | None], scene_vertices: np.ndarray | None) -> ViewBox:
    """The box holding ``points`` (arrays (..., 3); None skipped) and the scene: the whole scene where its box
    is at most ``SCENE_WHOLE_RATIO`` times the points', else the scene within ``SCENE_REACH`` of them."""
    pts = np.vstack([p.reshape(-1, 3) for p in points if p is not None] or [np.zeros((1, 3))])
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    lo, hi = (pts.min(axis=0), pts.max(axis=0)) if len(pts) else (np.zeros(3), np.zeros(3))
    cropped = ""
    if scene_vertices is not None and len(scene_vertices):
        s_lo, s_hi = scene_vertices.min(axis=0), scene_vertices.max(axis=0)
        side = max(float(np.max(hi - lo)), MIN_SIDE * chain.total_length_m)
        if float(np.max(np.maximum(hi, s_hi) - np.minimum(lo, s_lo))) > SCENE_WHOLE_RATIO * side:
            reach = SCENE_REACH * chain.total_length_m
            c_lo, c_hi = np.maximum(s_lo, lo - reach), np.minimum(s_hi, hi + reach)
            if np.all(c_hi >= c_lo):
                lo, hi = np.minimum(lo, c_lo), np.maximum(hi, c_hi)
            cropped = _cropped_words(s_lo, s_hi, lo, hi)
        else:
            lo, hi = np.minimum(lo, s_lo), np.maximum(hi, s_hi)
    side = max(float(np.max(hi - lo)), MIN_SIDE * chain.total_length_m)
    half = np.maximum(0.5 * (hi - lo), 0.5 * MIN_SIDE * chain.total_length_m) + VIEW_PAD * side
    return ViewBox(0.5 * (lo + hi), half, cropped)


def _cropped_words(scene_lo: np.ndarray, scene_hi: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> str:
    """Where the scene's box goes on beyond the view's, in words."""
    axes = [f"{name} {a:.2f} to {b:.2f} m" for name, a, b, va, vb in zip("xyz", scene_lo, scene_hi, lo, hi)
            if a < va - 1e-9 or b > vb + 1e-9]
    shown = ", ".join(f"{name} {a:.2f} to {b:.2f} m" for name, a, b in zip("xyz", lo, hi))
    return f"view cropped to the arm's surroundings ({shown}); the scene spans {', '.join(axes)}" if axes else ""


def near_faces(vertices: np.ndarray, faces: np.ndarray, centre: np.ndarray, half, most: int) -> np.ndarray:
    """The rows of ``faces`` (F, 3) with a corner within ``half`` (m, on each axis) of ``centre`` (3,) m,
    evenly subsampled to at most ``most``."""
    faces = faces[np.all(np.abs(vertices[faces] - centre) <= half, axis=2).any(axis=1)]
    return faces[np.linspace(0, len(faces) - 1, most).astype(int)] if len(faces) > most else faces


def scene_polygons(vertices: np.ndarray, faces: np.ndarray, centre: np.ndarray, half: float, alpha: float):
    """Triangles (F', 3, 3) m of the scene inside the view cube, at most ``MAX_SCENE_FACES``, and their RGBA
    colours (F', 4), shaded by the angle to a fixed light."""
    tri = vertices[near_faces(vertices, faces, centre, half * 1.02, MAX_SCENE_FACES)]
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-300)
    shade = 0.75 + 0.5 * np.abs(normal @ LIGHT)
    rgba = np.empty((len(tri), 4))
    rgba[:, :3] = np.clip(SCENE_RGB * shade[:, None], 0.0, 1.0)
    rgba[:, 3] = alpha
    return tri, rgba


def on_screen(ax, points_m: np.ndarray) -> np.ndarray:
    """Display pixels (K, 2) of ``points_m`` (K, 3) in the 3-D axes ``ax`` as last drawn."""
    pts = np.asarray(points_m, dtype=float).reshape(-1, 3)
    x, y, _ = proj3d.proj_transform(pts[:, 0], pts[:, 1], pts[:, 2], ax.get_proj())
    return ax.transData.transform(np.column_stack([x, y]))


def place_labels(anchors_px: np.ndarray, sizes_px: np.ndarray, keep_out_px: np.ndarray, keep_out_radius_px: float,
                 bounds_px: tuple[float, float, float, float]) -> tuple[np.ndarray, np.ndarray]:
    """Where to put K labels (``sizes_px`` (K, 2)) of the points ``anchors_px`` (K, 2) so that none covers
    another, a marker of ``keep_out_px`` (P, 2) (within ``keep_out_radius_px``) or leaves ``bounds_px``.  Each
    in turn takes the first free place of ``LABEL_DIRECTIONS`` one label height away, then two, ...; where
    none is free, the one that overlaps least.  Returns the lower-left corners (K, 2) and whether each stands
    off its point (K,) bool (those get a leader line)."""
    corners = np.zeros_like(anchors_px)
    away = np.zeros(len(anchors_px), bool)
    placed: list[np.ndarray] = []  # boxes (x0, y0, x1, y1)
    for k, (anchor, (w, h)) in enumerate(zip(anchors_px, sizes_px)):
        best, best_cost = None, np.inf
        for ring in range(1, LABEL_RINGS + 1):
            gap = ring * h * 0.8
            for d in LABEL_DIRECTIONS:
                centre = anchor + d * (gap + 0.5 * np.array([w, h]))
                box = np.array([centre[0] - w / 2, centre[1] - h / 2, centre[0] + w / 2, centre[1] + h / 2])
                cost = _overlap(box, placed, keep_out_px, keep_out_radius_px, bounds_px)
                if cost < best_cost:
                    best, best_cost = (box, ring), cost
                if cost == 0:
                    break
            if best_cost == 0:
                break
        box, ring = best
        placed.append(box + [-LABEL_SPACING_PX, -LABEL_SPACING_PX, LABEL_SPACING_PX, LABEL_SPACING_PX])
        corners[k] = box[:2]
        away[k] = ring > 1
    return corners, away


def _overlap(box: np.ndarray, placed: list[np.ndarray], keep_out: np.ndarray, radius: float,
             bounds: tuple[float, float, float, float]) -> float:
    """The area (px^2) ``box`` shares with the boxes ``placed`` and the squares of half side ``radius`` about
    the ``keep_out`` points, and has outside ``bounds`` (0: a free place)."""
    x0, y0, x1, y1 = box
    cost = (x1 - x0) * (y1 - y0) - _shared(box, np.array(bounds, dtype=float))
    for other in placed:
        cost += _shared(box, other)
    if len(keep_out):
        marks = np.column_stack([keep_out - radius, keep_out + radius])
        cost += sum(_shared(box, m) for m in marks)
    return float(cost)


def _shared(a: np.ndarray, b: np.ndarray) -> float:
    """The area two boxes (x0, y0, x1, y1) share."""
    w = min(a[2], b[2]) - max(a[0], b[0])
    h = min(a[3], b[3]) - max(a[1], b[1])
    return max(w, 0.0) * max(h, 0.0)
