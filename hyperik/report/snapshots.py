"""``snapshots.png``: the arm at each node, a panel each on the plan's still view
(:mod:`hyperik.report.stage`), in a grid under a strip with the title, the key and, where cropped, how."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from mpl_toolkits.mplot3d.art3d import Line3DCollection

from hyperik.errors import InvalidInputError
from hyperik.report import floating
from hyperik.report import stage as st
from hyperik.report.plan_files import PlanFiles, check_shapes
from hyperik.report.png import figure, rendered
from hyperik.report.view3d import ARM_COLOUR, CLASH_COLOUR, NEAR_COLOUR, clearance_colour, clearance_text

TITLE_IN, KEY_ROW_IN, NOTE_IN = 0.42, 0.26, 0.24  # the strip above the panels: title, key rows, crop note
DIRECTION_COLOUR, TIP_COLOUR, JOINT_COLOUR = "#b7791f", "#e53e3e", "#1a365d"
MAX_PANELS = 12
TRIM_KEEP_PX = 10  # white kept above and below a panel's view when its empty rows are cut
KEY_PT = 9


class Picture(NamedTuple):
    """Pixels (H, W, 3) uint8, the title, the key its strip shows and the strip's height (px)."""

    rgb: np.ndarray
    title: str
    keys: tuple
    strip_px: int


@dataclass(frozen=True)
class NodeViews:
    """What the panels show at K nodes, in the still view's frame (m): ``arms_m`` (K, M+1, 3) the points
    U1..UM, T (NaN rows: no solution), ``base_m`` (K, 3), ``p_target``, ``k_target`` (K, 3), ``labels`` (K,),
    ``t_s`` (K,) s, ``inserted`` (K,) bool, ``clearance_m`` (K,) m (the arm's colour) and ``margin_m``."""

    arms_m: np.ndarray
    base_m: np.ndarray
    p_target: np.ndarray
    k_target: np.ndarray
    labels: tuple[str, ...]
    t_s: np.ndarray
    inserted: np.ndarray
    clearance_m: np.ndarray
    margin_m: float | None = None

    def __post_init__(self) -> None:
        arms = np.asarray(self.arms_m, dtype=float)
        if arms.ndim != 3 or arms.shape[2] != 3 or arms.shape[0] == 0:
            raise InvalidInputError(f"arms_m: expected shape (K, M+1, 3) with K >= 1, got {arms.shape}")
        k = arms.shape[0]
        object.__setattr__(self, "arms_m", arms)
        for name in ("base_m", "p_target", "k_target", "t_s", "clearance_m"):
            object.__setattr__(self, name, np.asarray(getattr(self, name), dtype=float))
        object.__setattr__(self, "inserted", np.asarray(self.inserted, dtype=bool))
        object.__setattr__(self, "labels", tuple(self.labels))
        check_shapes(self, {"base_m": (k, 3), "p_target": (k, 3), "k_target": (k, 3), "t_s": (k,),
                            "inserted": (k,), "clearance_m": (k,), "labels": (k,)})

    @property
    def count(self) -> int:
        return int(self.arms_m.shape[0])

    @property
    def solved(self) -> np.ndarray:
        """(K,) bool: the nodes with a solution."""
        return np.all(np.isfinite(self.arms_m.reshape(self.count, -1)), axis=1)


def node_views(plan: PlanFiles) -> NodeViews:
    """The nodes of a plan as the panels show them (the inertial frame where the base floats)."""
    nodes = plan.nodes
    targets, directions = floating.node_targets(plan)
    return NodeViews(floating.node_arms(plan), floating.base_marks(plan, floating.node_rows(plan), 0.0)[:, 0],
                     targets, directions, nodes.label, nodes.t_s, nodes.inserted, nodes.clearance_m,
                     plan.number("clearance_margin_m"))


def _arrow_segments(start: np.ndarray, direction: np.ndarray, length: float) -> np.ndarray:
    """The shaft and the two strokes of an arrow head (3, 2, 3) from ``start`` along ``direction``."""
    k = direction / max(float(np.linalg.norm(direction)), 1e-300)
    tip = start + length * k
    side = np.cross(k, [0.0, 0.0, 1.0] if abs(k[2]) < 0.9 else [1.0, 0.0, 0.0])
    side /= np.linalg.norm(side)
    back = tip - 0.3 * length * k
    return np.array([[start, tip], [tip, back + 0.15 * length * side], [tip, back - 0.15 * length * side]])


def plot_snapshots(views: NodeViews, stage: st.Stage, title: str = "The arm at the nodes") -> Picture:
    """The arm at each node of ``views`` (at most ``MAX_PANELS``, evenly chosen) on ``stage``, coloured by its
    clearance, with its tool point, the node's tool direction (an arrow) and the base, under a heading with
    the node's name, time and clearance."""
    ax, width = stage.ax, stage.arm_width_pt
    arm, = ax.plot([], [], [], lw=width, solid_capstyle="round", solid_joinstyle="round", alpha=0.95,
                   marker="o", ms=max(3.0, 0.5 * width), mfc=JOINT_COLOUR, mec="none", animated=True)
    tip, = ax.plot([], [], [], ls="none", marker="o", ms=5, color=TIP_COLOUR, animated=True)
    base, = ax.plot([], [], [], ls="none", marker="s", ms=7, color=st.BASE_COLOUR, animated=True)
    arrow = Line3DCollection([], colors=DIRECTION_COLOUR, linewidths=2.0, animated=True)
    ax.add_collection3d(arrow, autolim=False)

    k_nodes, solved = views.count, views.solved
    pick = np.unique(np.round(np.linspace(0, k_nodes - 1, min(k_nodes, MAX_PANELS))).astype(int))
    panels = []
    try:
        for i in pick:
            arrow.set_segments(_arrow_segments(views.p_target[i], views.k_target[i], 0.25 * stage.box.half))
            base.set_data_3d(*views.base_m[i, None].T)
            drawn = [arrow, base]
            if solved[i]:
                clearance = float(views.clearance_m[i])
                colour = clearance_colour(clearance, views.margin_m)
                arm.set_data_3d(*views.arms_m[i].T)
                arm.set_color(colour)
                arm.set_markerfacecolor(JOINT_COLOUR)
                tip.set_data_3d(*views.arms_m[i][-1:].T)
                drawn += [arm, tip]
                line = clearance_text(clearance, views.margin_m) if np.isfinite(clearance) else ""
            else:
                colour, line = "#c0392b", "no solution at this node"
            heading = f"node {views.labels[i]}{' (inserted)' if views.inserted[i] else ''}, t = {views.t_s[i]:.2f} s"
            picture = stage.picture(drawn, heading, line, colour if colour != ARM_COLOUR else "#262626")
            panels.append(np.asarray(picture))
    finally:
        for artist in (arm, tip, base, arrow):
            artist.remove()

    panels = _trimmed(panels, round(st.TEXT_BOTTOM * panels[0].shape[0]))
    ncols = 2 if len(pick) in (2, 4) else min(3, len(pick))
    nrows = math.ceil(len(pick) / ncols)
    full_title = title + (f" ({len(pick)} of {k_nodes} nodes)" if len(pick) < k_nodes else "")
    h, w = panels[0].shape[:2]
    grid = np.full((nrows * h, ncols * w, 3), 255, np.uint8)
    for slot, panel in enumerate(panels):
        r, c = divmod(slot, ncols)
        grid[r * h:(r + 1) * h, c * w:(c + 1) * w] = panel
    keys = (*stage.keys, *_moving_keys(views.margin_m, width))
    strip = _heading(full_title, ncols * w, keys, stage.box.cropped)
    return Picture(np.vstack([strip, grid]), full_title, keys, strip.shape[0])


def _trimmed(panels: list[np.ndarray], text_px: int) -> list[np.ndarray]:
    """The panels (H, W, 3) without the rows below their text (``text_px``) that are white in every panel, but
    ``TRIM_KEEP_PX`` of them above and below what is drawn (a wide scene leaves white above and below it)."""
    stack = np.stack(panels)
    drawn = np.flatnonzero(np.any(stack[:, text_px:] != 255, axis=(0, 2, 3)))
    if not drawn.size:
        return panels
    top, bottom = max(0, drawn[0] - TRIM_KEEP_PX), min(stack.shape[1] - text_px, drawn[-1] + 1 + TRIM_KEEP_PX)
    return [np.concatenate([p[:text_px], p[text_px + top: text_px + bottom]]) for p in panels]


def _moving_keys(margin_m: float | None, arm_width_pt: float) -> tuple[st.Key, ...]:
    arm = {"lw": min(arm_width_pt, 6.0), "solid_capstyle": "round"}
    keys = [st.Key("arm, clear", {**arm, "color": ARM_COLOUR})]
    if margin_m:
        keys += [st.Key("arm within twice the margin", {**arm, "color": NEAR_COLOUR}),
                 st.Key("arm below the margin", {**arm, "color": CLASH_COLOUR})]
    return (*keys,
            st.Key("tool point", {"ls": "none", "marker": "o", "ms": 5, "color": TIP_COLOUR}),
            st.Key("tool direction", {"color": DIRECTION_COLOUR, "lw": 2.0}),
            st.Key("base", {"ls": "none", "marker": "s", "ms": 7, "color": st.BASE_COLOUR}))


def _heading(title: str, width_px: int, keys: tuple[st.Key, ...], cropped: str) -> np.ndarray:
    """The strip above the panels (H, ``width_px``, 3): the title, the key, the words on the view's crop."""
    per_row = max(1, int(width_px / st.DPI / 2.05))  # about two inches an entry
    rows = math.ceil(len(keys) / per_row)
    height_in = TITLE_IN + rows * KEY_ROW_IN + (NOTE_IN if cropped else 0.0) + 0.08
    fig = figure(width_px / st.DPI, height_in, dpi=st.DPI)
    fig.text(0.5, 1 - 0.5 * TITLE_IN / height_in, title, ha="center", va="center", fontsize=13, fontweight="bold")
    if keys:
        fig.legend(handles=[key.line() for key in keys], loc="upper center", ncols=min(per_row, len(keys)),
                   bbox_to_anchor=(0.5, 1 - TITLE_IN / height_in), frameon=False, fontsize=KEY_PT,
                   handlelength=2.2, columnspacing=1.6, borderaxespad=0.0, borderpad=0.1, labelspacing=0.45)
    if cropped:
        fig.text(0.5, 0.5 * (NOTE_IN + 0.08) / height_in, cropped[0].upper() + cropped[1:] + ".", ha="center",
                 va="center", fontsize=KEY_PT, color="#9c4221")
    return rendered(fig)[:, :width_px]
