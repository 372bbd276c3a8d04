"""Read a plan folder (``trajectory.csv``, ``nodes.csv``, ``summary.json``, ``mission.yaml``, ``scene.stl``),
each problem raised as :class:`~hyperik.errors.InvalidInputError` naming the file and what is wrong."""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from hyperik.errors import InvalidInputError
from hyperik.kinematics.chain import Chain

TRAJECTORY_CSV = "trajectory.csv"
NODES_CSV = "nodes.csv"
SUMMARY_JSON = "summary.json"
MISSION_YAML = "mission.yaml"
SCENE_STL = "scene.stl"
MISSION_PHASE = "mission"
PHASES = ("approach", MISSION_PHASE, "retreat")
BASE_COLUMNS = ("base_x", "base_y", "base_z", "base_qw", "base_qx", "base_qy", "base_qz")
INERTIAL_TOOL_COLUMNS = ("ee_inertial_x", "ee_inertial_y", "ee_inertial_z", "ee_inertial_kx", "ee_inertial_ky",
                         "ee_inertial_kz")
_AXES = ("x", "y", "z", "kx", "ky", "kz")
TARGET_COLUMNS = tuple(f"target_{a}" for a in _AXES)  # nodes.csv of a fixed base: the targets (base frame)
BASE_TARGET_COLUMNS = tuple(f"target_base_{a}" for a in _AXES)  # of a floating base: the base-frame targets solved
INERTIAL_TARGET_COLUMNS = tuple(f"target_inertial_{a}" for a in _AXES)  # ... and the mission's inertial ones


def check_shapes(owner: object, shapes: dict[str, tuple[int, ...]]) -> None:
    """Raise InvalidInputError naming the first field of ``owner`` whose shape is not ``shapes[name]`` (-1: any
    length there); a field that is None is left out."""
    for name, want in shapes.items():
        value = getattr(owner, name)
        got = np.shape(value)
        if value is not None and (len(got) != len(want) or any(w not in (-1, g) for w, g in zip(want, got))):
            raise InvalidInputError(f"{name}: expected shape {want}, got {got}")


@dataclass(frozen=True)
class TrajectoryTable:
    """The sampled motion, S samples of an n-DOF arm: ``t_s`` (S,) s; ``q_rad``, ``dq_rad_s``, ``ddq_rad_s2``
    (S, n) rad, rad/s, rad/s^2; ``p_base_tip`` (S, 3) m and ``k_base_tip`` (S, 3) unit in the base frame;
    ``clearance_m`` (S,) m, ``inf`` without an environment; ``phase`` (S,) of ``PHASES`` (all ``mission`` in
    older folders).  Where the base floats, ``base_poses`` (S, 7) the base in the inertial frame (position m,
    quaternion w x y z) and ``p_inertial_tip`` (S, 3) m; None otherwise."""

    t_s: np.ndarray
    q_rad: np.ndarray
    dq_rad_s: np.ndarray
    ddq_rad_s2: np.ndarray
    p_base_tip: np.ndarray
    k_base_tip: np.ndarray
    clearance_m: np.ndarray
    phase: tuple[str, ...] = ()
    base_poses: np.ndarray | None = None
    p_inertial_tip: np.ndarray | None = None

    def __post_init__(self) -> None:
        s = self.t_s.shape[0]
        if not self.phase:
            object.__setattr__(self, "phase", (MISSION_PHASE,) * s)
        if len(self.phase) != s:
            raise InvalidInputError(f"phase: expected {s} entries, got {len(self.phase)}")
        n = self.q_rad.shape[1]
        check_shapes(self, {"q_rad": (s, n), "dq_rad_s": (s, n), "ddq_rad_s2": (s, n), "p_base_tip": (s, 3),
                            "k_base_tip": (s, 3), "clearance_m": (s,)})

    @property
    def samples(self) -> int:
        return int(self.t_s.shape[0])

    @property
    def duration_s(self) -> float:
        return float(self.t_s[-1] - self.t_s[0]) if self.samples else 0.0

    @property
    def phase_index(self) -> np.ndarray:
        """(S,) int: each sample's phase as its index in ``PHASES``."""
        return np.array([PHASES.index(name) for name in self.phase], dtype=int).reshape(-1)

    def transfer_spans(self) -> tuple[tuple[str, float, float], ...]:
        """The approach and the retreat as (phase, first time s, last time s); () without them."""
        index = self.phase_index
        spans = []
        for k, name in enumerate(PHASES):
            rows = np.flatnonzero(index == k)
            if name != MISSION_PHASE and rows.size:
                spans.append((name, float(self.t_s[rows[0]]), float(self.t_s[rows[-1]])))
        return tuple(spans)


@dataclass(frozen=True)
class NodeTable:
    """K nodes of the plan (the mission's and those inserted) with G groups: ``label`` (K,); ``t_s`` (K,) s;
    ``p_target``, ``k_target`` (K, 3) the targets solved, base frame; ``p_inertial_target``,
    ``k_inertial_target`` (K, 3) the mission's inertial targets where nodes.csv has them, else None; ``q_rad``
    (K, n) rad (NaN rows: no solution); ``position_error_m``, ``direction_error_rad``, ``clearance_m``,
    ``default_clearance_m`` (K,); ``psi_rad`` (K, G) rad and ``rho`` (K, G) in L, NaN where not defined;
    ``inserted`` (K,) bool; ``reason`` (K,) why a node has no solution and ``note`` (K,) why its arm is less
    clear than the default one ("" where not, or not said)."""

    label: tuple[str, ...]
    t_s: np.ndarray
    p_target: np.ndarray
    k_target: np.ndarray
    q_rad: np.ndarray
    position_error_m: np.ndarray
    direction_error_rad: np.ndarray
    clearance_m: np.ndarray
    default_clearance_m: np.ndarray
    psi_rad: np.ndarray
    rho: np.ndarray
    inserted: np.ndarray
    reason: tuple[str, ...]
    note: tuple[str, ...]
    p_inertial_target: np.ndarray | None
    k_inertial_target: np.ndarray | None

    def __post_init__(self) -> None:
        k = len(self.label)
        per_node = ("t_s", "position_error_m", "direction_error_rad", "clearance_m", "default_clearance_m",
                    "inserted", "reason", "note")
        points = ("p_target", "k_target", "p_inertial_target", "k_inertial_target")
        check_shapes(self, {name: (k,) for name in per_node} | {name: (k, 3) for name in points}
                     | {name: (k, -1) for name in ("q_rad", "psi_rad", "rho")})

    @property
    def count(self) -> int:
        return len(self.label)

    @property
    def solved(self) -> np.ndarray:
        """(K,) bool: the nodes with a solution."""
        return np.all(np.isfinite(self.q_rad), axis=1)


@dataclass(frozen=True)
class PlanFiles:
    """The contents of one plan folder; ``scene`` None where the plan has no environment."""

    plan_dir: Path
    summary: dict
    trajectory: TrajectoryTable
    nodes: NodeTable
    mission_yaml: str
    scene: SceneMesh | None

    @property
    def chain(self) -> Chain:
        return Chain(int(self.summary["dof"]), float(self.summary["link_length_m"]))

    @property
    def mission_name(self) -> str:
        name = self.summary.get("mission")
        return str(name) if name not in (None, "") else self.plan_dir.name

    @property
    def joint_limit_rad(self) -> float | None:
        """``manipulator.joint_limit_deg`` of ``mission.yaml`` (rad), None when it is not there."""
        try:
            doc = yaml.safe_load(self.mission_yaml)
            value = float(doc["manipulator"]["joint_limit_deg"])
        except (yaml.YAMLError, KeyError, TypeError, ValueError):  # the YAML is only shown: no limit, no line
            return None
        return math.radians(value) if math.isfinite(value) and value > 0 else None

    def number(self, key: str) -> float | None:
        """A numeric summary value, None where it is missing or null."""
        value = self.summary.get(key)
        if value is None or isinstance(value, bool):
            return None
        try:
            return float(value)
        except (TypeError, ValueError):
            raise InvalidInputError(f"{SUMMARY_JSON}: {key}: expected a number, got {value!r}") from None


def read_plan(plan_dir: Path | str) -> PlanFiles:
    plan_dir = Path(plan_dir)
    if not plan_dir.is_dir():
        raise InvalidInputError(f"plan folder: {plan_dir} is not a directory")
    summary = read_summary(plan_dir / SUMMARY_JSON)
    dof = int(summary["dof"])
    traj_path = plan_dir / TRAJECTORY_CSV
    if not traj_path.exists() and summary.get("success") is False:  # it may stop before its motion is timed
        joints = np.empty((0, dof))
        trajectory = TrajectoryTable(np.empty(0), joints, joints, joints, np.empty((0, 3)), np.empty((0, 3)),
                                     np.empty(0))
    else:
        trajectory = read_trajectory(traj_path, dof)
    nodes = read_nodes(plan_dir / NODES_CSV, dof)
    mission_yaml = _read_text(plan_dir / MISSION_YAML)
    scene_path = plan_dir / SCENE_STL
    scene = read_scene(scene_path) if scene_path.exists() else None
    return PlanFiles(plan_dir, summary, trajectory, nodes, mission_yaml, scene)


def read_summary(path: Path) -> dict:
    """``summary.json``, its ``dof`` and ``link_length_m`` checked as a chain."""
    try:
        summary = json.loads(_read_text(path))
    except json.JSONDecodeError as exc:
        raise InvalidInputError(f"{path.name}: not valid JSON ({exc.msg}, line {exc.lineno})") from None
    if not isinstance(summary, dict):
        raise InvalidInputError(f"{path.name}: expected a JSON object, got {type(summary).__name__}")
    for key in ("dof", "link_length_m"):
        if key not in summary:
            raise InvalidInputError(f"{path.name}: missing key {key!r}")
    dof = summary["dof"]
    if isinstance(dof, float) and dof.is_integer():
        dof = int(dof)
    try:
        Chain(dof, summary["link_length_m"])
    except (InvalidInputError, TypeError, ValueError) as exc:
        raise InvalidInputError(f"{path.name}: {exc}") from None
    summary["dof"] = int(dof)
    return summary


def read_trajectory(path: Path, dof: int) -> TrajectoryTable:
    table = _CsvTable.read(path)
    table.check_indexed("q", dof)
    t = table.column("t", finite=True)
    if t.size > 1 and np.any(np.diff(t) < 0):
        row = int(np.argmax(np.diff(t) < 0)) + 3
        raise InvalidInputError(f"{path.name}: line {row}: time t goes backwards")
    return TrajectoryTable(
        t_s=t,
        q_rad=table.columns(_indexed("q", dof), finite=True),
        dq_rad_s=table.columns(_indexed("dq", dof), finite=True),
        ddq_rad_s2=table.columns(_indexed("ddq", dof), finite=True),
        p_base_tip=table.columns(["ee_x", "ee_y", "ee_z"], finite=True),
        k_base_tip=table.columns(["ee_kx", "ee_ky", "ee_kz"], finite=True),
        clearance_m=table.column("clearance_m"),
        phase=_phases(table),
        **_floating_columns(table),
    )


def _indexed(prefix: str, count: int) -> list[str]:
    return [f"{prefix}{i}" for i in range(1, count + 1)]


def _texts(table: _CsvTable, name: str, default: str | None = None) -> tuple[str, ...]:
    """Column ``name`` as stripped strings; ``default`` in every row where the file has no such column."""
    if default is not None and name not in table.header:
        return (default,) * len(table.rows)
    return tuple(c.strip() for c in table.raw(name))


def _phases(table: _CsvTable) -> tuple[str, ...]:
    """The ``phase`` column (each a known phase), all the mission's where the file has none."""
    cells = _texts(table, "phase", MISSION_PHASE)
    for i, cell in enumerate(cells):
        if cell not in PHASES:
            raise InvalidInputError(f"{table.name}: line {i + 2}: phase: expected one of {', '.join(PHASES)}, got {cell!r}")
    return cells


def _floating_columns(table: _CsvTable) -> dict:
    """The base's pose and the inertial end point, where trajectory.csv has them (a floating base)."""
    if not all(name in table.header for name in BASE_COLUMNS + INERTIAL_TOOL_COLUMNS):
        return {}
    return {"base_poses": table.columns(list(BASE_COLUMNS), finite=True),
            "p_inertial_tip": table.columns(list(INERTIAL_TOOL_COLUMNS[:3]), finite=True)}


def read_nodes(path: Path, dof: int) -> NodeTable:
    """``nodes.csv``; empty psi/rho (and q) cells become NaN."""
    table = _CsvTable.read(path)
    if not table.rows:
        raise InvalidInputError(f"{path.name}: no nodes (header only)")
    table.check_indexed("q", dof)
    inserted = np.zeros(len(table.rows), dtype=bool)
    if "inserted" in table.header:
        for i, cell in enumerate(table.raw("inserted")):
            word = cell.strip().lower()
            if word not in ("true", "false", "1", "0", ""):
                raise InvalidInputError(f"{path.name}: line {i + 2}: inserted: expected true or false, got {cell!r}")
            inserted[i] = word in ("true", "1")
    names = BASE_TARGET_COLUMNS if BASE_TARGET_COLUMNS[0] in table.header else TARGET_COLUMNS
    base = table.columns(list(names), finite=True)
    inertial = (table.columns(list(INERTIAL_TARGET_COLUMNS), finite=True)
                if INERTIAL_TARGET_COLUMNS[0] in table.header else None)
    return NodeTable(
        label=_texts(table, "node"),
        t_s=table.column("t", finite=True),
        p_target=base[:, :3],
        k_target=base[:, 3:],
        q_rad=table.columns(_indexed("q", dof)),
        position_error_m=table.column("position_error_m"),
        direction_error_rad=table.column("direction_error_rad"),
        clearance_m=table.column("clearance_m"),
        default_clearance_m=table.column("default_clearance_m"),
        psi_rad=table.columns(_indexed("psi_", table.count_indexed("psi_"))),
        rho=table.columns(_indexed("rho_", table.count_indexed("rho_"))),
        inserted=inserted,
        reason=_texts(table, "reason", ""),
        note=_texts(table, "note", ""),
        p_inertial_target=None if inertial is None else inertial[:, :3],
        k_inertial_target=None if inertial is None else inertial[:, 3:],
    )


_STL_TRIANGLE = np.dtype([("normal", "<f4", (3,)), ("corners", "<f4", (3, 3)), ("attribute", "<u2")])


@dataclass(frozen=True)
class SceneMesh:
    """The environment's surface (m, base frame): ``vertices`` (V, 3), each corner once, and ``faces`` (F, 3),
    rows of ``vertices``."""

    vertices: np.ndarray
    faces: np.ndarray

    def __post_init__(self) -> None:
        check_shapes(self, {"vertices": (-1, 3), "faces": (-1, 3)})

    @property
    def bounds(self) -> np.ndarray:
        """(2, 3) the least and greatest corner (m)."""
        return np.array([self.vertices.min(axis=0), self.vertices.max(axis=0)])


def read_scene(path: Path) -> SceneMesh:
    """``scene.stl`` with at least one face: the binary STL a plan writes read by numpy (importing trimesh
    would take a sixth of the report's time), another (ASCII) by trimesh."""
    data = path.read_bytes()
    count = int.from_bytes(data[80:84], "little") if len(data) >= 84 else -1
    if len(data) == 84 + _STL_TRIANGLE.itemsize * count:
        corners = np.frombuffer(data, _STL_TRIANGLE, count, 84)["corners"].reshape(-1, 3).astype(float)
    else:
        corners = _corners_by_trimesh(path)
    if len(corners) == 0:
        raise InvalidInputError(f"{path.name}: holds no triangles")
    if not np.all(np.isfinite(corners)):
        raise InvalidInputError(f"{path.name}: has vertices that are not finite")
    vertices, index = np.unique(corners, axis=0, return_inverse=True)
    return SceneMesh(vertices, index.reshape(-1, 3))


def _corners_by_trimesh(path: Path) -> np.ndarray:
    """The corners (3 F, 3) of the triangles of a mesh file, face by face."""
    import trimesh

    try:
        mesh = trimesh.load(path, force="mesh")
    except (ValueError, OSError, KeyError, IndexError, TypeError, AttributeError) as exc:
        raise InvalidInputError(f"{path.name}: cannot be read as a mesh ({exc})") from None
    if not isinstance(mesh, trimesh.Trimesh):
        return np.zeros((0, 3))
    return np.asarray(mesh.vertices, dtype=float)[np.asarray(mesh.faces)].reshape(-1, 3)


def _read_text(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InvalidInputError(f"{path.name}: missing in {path.parent}") from None
    except UnicodeDecodeError:
        raise InvalidInputError(f"{path.name}: not UTF-8 text") from None
    except OSError as exc:
        raise InvalidInputError(f"{path.name}: cannot be read ({exc.strerror})") from None


@dataclass(frozen=True)
class _CsvTable:
    """A CSV file's header and rows of strings; its errors name the file and the line."""

    name: str
    header: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]

    @classmethod
    def read(cls, path: Path) -> _CsvTable:
        lines = list(csv.reader(_read_text(path).splitlines()))
        while lines and not any(c.strip() for c in lines[-1]):
            lines.pop()
        if not lines:
            raise InvalidInputError(f"{path.name}: empty file (no header)")
        header = tuple(c.strip() for c in lines[0])
        if len(set(header)) != len(header):
            raise InvalidInputError(f"{path.name}: repeated column names in the header")
        rows = []
        for i, row in enumerate(lines[1:], start=2):
            if len(row) != len(header):
                raise InvalidInputError(f"{path.name}: line {i}: {len(row)} cells, the header has {len(header)}")
            rows.append(tuple(row))
        return cls(path.name, header, tuple(rows))

    def count_indexed(self, prefix: str) -> int:
        """How many consecutive columns ``prefix1, prefix2, ...`` the header has."""
        k = 0
        while f"{prefix}{k + 1}" in self.header:
            k += 1
        return k

    def check_indexed(self, prefix: str, expected: int) -> None:
        found = self.count_indexed(prefix)
        if found != expected:
            raise InvalidInputError(
                f"{self.name}: expected columns {prefix}1..{prefix}{expected} (dof {expected} in {SUMMARY_JSON}), "
                f"found {found}"
            )

    def raw(self, name: str) -> list[str]:
        if name not in self.header:
            raise InvalidInputError(f"{self.name}: missing column {name!r}")
        j = self.header.index(name)
        return [row[j] for row in self.rows]

    def column(self, name: str, finite: bool = False) -> np.ndarray:
        """Column ``name`` as floats (S,); empty cells are NaN unless ``finite`` asks for finite numbers."""
        cells = self.raw(name)
        try:  # the common case, every cell a number: let numpy parse the whole column
            out = np.asarray(cells, dtype=float).reshape(len(cells))
            if not finite or np.all(np.isfinite(out)):
                return out
        except ValueError:
            pass
        out = np.empty(len(cells))
        for i, cell in enumerate(cells):
            text = cell.strip()
            try:
                out[i] = float(text) if text else np.nan
            except ValueError:
                raise InvalidInputError(f"{self.name}: line {i + 2}: {name}: not a number: {cell!r}") from None
            if finite and not np.isfinite(out[i]):
                raise InvalidInputError(f"{self.name}: line {i + 2}: {name}: expected a finite number, got {cell!r}")
        return out

    def columns(self, names: list[str], finite: bool = False) -> np.ndarray:
        cols = [self.column(n, finite=finite) for n in names]
        return np.stack(cols, axis=1) if cols else np.empty((len(self.rows), 0))
