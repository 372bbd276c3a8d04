"""Reading a mission file: the YAML, each key checked on its own (:mod:`hyperik.mission.schema`), the rules
that relate several (:mod:`hyperik.mission.rules`), every problem with its key path; then the plain model."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml
from pydantic import ValidationError

from hyperik.clearance.environment import EnvironmentSpec, MeshSpec, Pose, PrimitiveSpec, TrussSpec
from hyperik.dynamics.mass import MassModel
from hyperik.errors import InvalidInputError
from hyperik.kinematics.chain import Chain
from hyperik.kinematics.parameters import IKParameters
from hyperik.mission import schema as sc
from hyperik.mission.messages import MISSING, UNKNOWN, describe, meant_path
from hyperik.mission.model import Mission, Node, OptimizeSettings, TimingSettings
from hyperik.mission.rules import cross_check


class MissionError(InvalidInputError):
    """A mission that cannot be used: ``problems`` holds the (field path, problem) pairs, the path "" for the
    whole file; ``str()`` is one line ``<file>: <field path>: <problem>`` per problem."""

    def __init__(self, source: str, problems: list[tuple[str, str]]) -> None:
        self.source = source
        self.problems = tuple(problems)
        super().__init__(
            "\n".join(f"{source}: {p}: {m}" if p else f"{source}: {m}" for p, m in self.problems)
        )


def load_mission(path: str | Path) -> Mission:
    """Read, check and convert the mission file at ``path``; raise :class:`MissionError` naming every problem.
    Relative mesh paths are taken from the mission file's folder."""
    return load_mission_dict(read_yaml(path), str(path))


def load_mission_dict(data: object, source: str, base_dir: str | Path | None = None) -> Mission:
    """Check and convert a parsed mission mapping; ``source`` names it in messages and becomes
    ``Mission.source_path``; relative mesh paths are taken from ``base_dir`` (default: its folder)."""
    if not isinstance(data, dict):
        raise MissionError(source, [("", f"the top level must be a mapping of keys, got {_kind_of(data)}")])
    base = Path(base_dir) if base_dir is not None else Path(source).parent
    try:
        schema = sc.MissionSchema.model_validate(data, context={"base_dir": str(base)})
    except ValidationError as exc:
        problems = [describe(err, sc.MissionSchema) for err in exc.errors()]
        # A misspelt required key shows as unknown; its "missing" twin adds nothing to "did you mean".
        meant = {meant_path(msg, path) for path, msg in problems if msg.startswith(UNKNOWN)}
        problems = [(p, m) for p, m in problems if not (m == MISSING and p in meant)]
        raise MissionError(source, problems) from None
    problems = cross_check(schema)
    if problems:
        raise MissionError(source, problems)
    try:
        return _to_mission(schema, source)
    except InvalidInputError as exc:  # the schema should have caught it; keep the file's name in the message
        raise MissionError(source, [("", str(exc))]) from exc


class _UniqueKeyLoader(yaml.SafeLoader):
    """A safe loader that refuses a key written twice in one mapping (plain YAML keeps the last silently)."""


def _construct_mapping(loader: _UniqueKeyLoader, node: yaml.MappingNode, deep: bool = False) -> dict:
    seen: dict = {}
    for key_node, _ in node.value:
        if key_node.tag == "tag:yaml.org,2002:merge":
            continue
        key = loader.construct_object(key_node, deep=deep)
        try:
            first = seen.get(key)
        except TypeError:  # an unhashable key; the base constructor reports it
            continue
        if first is not None:
            why = f"duplicate key {key!r} (first given on line {first})"
            raise yaml.constructor.ConstructorError(None, None, why, key_node.start_mark)
        seen[key] = key_node.start_mark.line + 1
    return yaml.SafeLoader.construct_mapping(loader, node, deep=deep)


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def read_yaml(path: str | Path) -> object:
    """The parsed content of a mission file, or :class:`MissionError` for a missing, unreadable, empty or
    malformed file (the YAML line and column included)."""
    source = str(path)
    if not Path(path).exists():
        raise MissionError(source, [("", "no such file")])
    if Path(path).is_dir():
        raise MissionError(source, [("", "is a directory, not a mission file")])
    try:
        text = Path(path).read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise MissionError(source, [("", "is not UTF-8 text")]) from None
    except OSError as exc:
        raise MissionError(source, [("", f"cannot be read: {exc.strerror or exc}")]) from None
    try:
        data = yaml.load(text, Loader=_UniqueKeyLoader)
    except yaml.YAMLError as exc:
        raise MissionError(source, [("", _yaml_message(exc))]) from None
    if data is None:
        why = "the file is empty; a mission needs at least name, manipulator, trajectory"
        raise MissionError(source, [("", why)])
    return data


def _yaml_message(exc: yaml.YAMLError) -> str:
    mark = getattr(exc, "problem_mark", None)
    problem = getattr(exc, "problem", None) or str(exc)
    context = getattr(exc, "context", None)
    where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
    return f"{where}invalid YAML: {problem}" + (f" ({context})" if context else "")


def _kind_of(value: object) -> str:
    names = {list: "a list", str: "a string", int: "a number", float: "a number", bool: "true/false"}
    return names.get(type(value), type(value).__name__)


def _pose(block: sc._Placed) -> Pose:
    return Pose(origin_m=block.origin_m, rpy_rad=tuple(float(a) for a in np.radians(block.rpy_deg)))


def _environment(env: sc.EnvironmentSchema) -> EnvironmentSpec:
    t = env.truss
    truss = None if t is None else TrussSpec(t.bay_size_m, t.bays, t.strut_radius_m, t.diagonals, _pose(t))
    meshes = ([env.mesh] if env.mesh is not None else []) + list(env.meshes)
    return EnvironmentSpec(
        truss=truss,
        meshes=tuple(MeshSpec(Path(m.path), _pose(m), m.unit) for m in meshes),
        primitives=tuple(
            PrimitiveSpec(p.kind, p.size_m, p.radius_m, p.length_m, _pose(p), p.name) for p in env.primitives
        ),
        clearance_margin_m=env.clearance_margin_m,
    )


def _nodes(traj: sc.WaypointsSchema | sc.CircleSchema, floats: bool) -> tuple[Node, ...]:
    frame = traj.targets_frame if floats else "base"  # a fixed base's inertial frame is its own
    if isinstance(traj, sc.WaypointsSchema):
        return tuple(Node(n.t_s, n.position_m, n.direction, frame) for n in traj.nodes)
    times = np.linspace(0.0, traj.duration_s, traj.segments + 1)
    return tuple(Node(t, p, k, frame) for t, p, k in zip(times, *traj.points_and_directions()))


def _to_mission(m: sc.MissionSchema, source: str) -> Mission:
    arm = m.manipulator
    ik = m.ik or sc.IKSchema()
    params = IKParameters(
        psi_rad=tuple(float(x) for x in np.radians(ik.psi_deg))
        if ik.psi_deg is not None
        else float(np.radians(ik.psi_default_deg)),
        rho_target=float(ik.rho_target) if ik.rho_target is not None else float(ik.rho_default),
        rho=tuple(ik.rho) if ik.rho is not None else ik.rho_default,
        rho_adjust=ik.rho_adjust,
    )
    opt = m.optimize
    if opt is None:
        optimize = OptimizeSettings(enabled=False, seed=m.seed)
    else:
        given = ("base_attitude_weight_m_per_deg", "joint_motion_weight_m_per_deg")
        weights = {k: getattr(opt, k) for k in given if getattr(opt, k) is not None}
        optimize = OptimizeSettings(
            enabled=opt.enabled, clearance=opt.clearance, variables=tuple(opt.variables), method=opt.method,
            seed=m.seed if opt.seed is None else opt.seed, max_evaluations=opt.max_evaluations,
            base_attitude=opt.base_attitude, **weights,
        )
    timing = m.timing or sc.TimingSchema()
    radius = arm.link_radius_m or sc.DEFAULT_RADIUS_OVER_LENGTH * arm.link_length_m  # (a given one is > 0)
    return Mission(
        name=m.name,
        seed=m.seed,
        source_path=Path(source),
        chain=Chain(arm.dof, arm.link_length_m, float(np.radians(arm.joint_limit_deg))),
        link_radius_m=radius,
        max_joint_velocity_rad_s=float(np.radians(arm.max_joint_velocity_deg_s)),
        max_joint_acceleration_rad_s2=float(np.radians(arm.max_joint_acceleration_deg_s2)),
        ik=params,
        environment=_environment(m.environment) if m.environment is not None else None,
        optimize=optimize,
        nodes=_nodes(m.trajectory, m.base is not None and m.base.free_floating),
        timing=TimingSettings(timing.mode, timing.sample_hz),
        max_path_deviation_m=m.trajectory.max_path_deviation_m,
        trajectory_kind=m.trajectory.kind,
        description=m.description,
        start_q_rad=_joints(m.trajectory.start),
        end_q_rad=_joints(m.trajectory.start if m.trajectory.end == "start" else m.trajectory.end),
        transfer_time_limit_s=m.trajectory.transfer_time_limit_s,
        mass=_mass(m, radius),
        targets_frame=m.trajectory.targets_frame,
    )


def _mass(m: sc.MissionSchema, link_radius_m: float) -> MassModel | None:
    """The masses of a free-floating base and its arm, None for a fixed base."""
    if m.base is None or not m.base.free_floating:
        return None
    arm = m.manipulator
    return MassModel.of(
        arm.dof // 2, arm.link_length_m, link_radius_m, m.base.mass_kg, m.base.inertia_kgm2, m.base.com_m,
        arm.link_mass_kg, arm.link_inertia_kgm2, arm.payload_kg,
    )


def _joints(config: sc.ConfigurationSchema | None) -> np.ndarray | None:
    return None if config is None else np.radians(np.array(config.joints_deg, dtype=float))
