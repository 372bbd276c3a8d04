"""The mission file: its complete key reference, and its validation (the only module that uses pydantic).

A mission is a YAML mapping.  Units are in the key names: `_m` metres, `_deg` degrees, `_s` seconds,
`_deg_s` degrees per second, `_deg_s2` degrees per second squared, `_hz` hertz; rho values are in link
lengths L.  Every position and direction is in the base frame, whose origin is U1, the first universal joint;
the straight arm points along +x.  Numbers are integers or decimals and must be finite.  Unknown keys are
errors (the nearest valid name is suggested), and so is a key written twice.

## Top level

- `name` (string, required): a non-empty name for the mission and its outputs.
- `description` (string, default `""`): free text.
- `seed` (integer 0 .. 2**32 - 1, default `0`): seed of every random choice the planner makes.
- `manipulator` (mapping, required): the arm.
- `ik` (mapping, default: every key at its default): the knobs of the modified modal method.
- `environment` (mapping, optional): obstacles; omitted, the arm works in free space.
- `optimize` (mapping, optional): the search over psi and rho; omitted, psi and rho stay as `ik` gives them.
- `trajectory` (mapping, required): the nodes the tool passes through.
- `timing` (mapping, default: every key at its default): how the joint paths are timed.

## `manipulator`

- `dof` (integer, required): n, the number of joints; even, 4 .. 400 (M = n/2 universal joints).
- `link_length_m` (m, required, > 0): L, the length of every link.
- `link_radius_m` (m, default 0.15 L, > 0 and < L): radius of the arm's round envelope.
- `joint_limit_deg` (deg, default `90`, in (0, 180]): symmetric limit of every joint.
- `max_joint_velocity_deg_s` (deg/s, default `10`, > 0): speed limit of every joint.
- `max_joint_acceleration_deg_s2` (deg/s^2, default `20`, > 0): acceleration limit of every joint.

## `ik`

An arm of M universal joints has G arm angles psi_1..psi_G and G equivalent links rho_1..rho_G, with
G = (M - 2) / 2 for even M and (M - 3) / 2 for odd M (20 DOF: G = 4).  rho_1 = |U1 U3| is what the fitting
leaves over; rho_2..rho_G are set, then shifted together until rho_1 equals `rho_target`.  Every rho lies in
[sqrt 2, 2] (in L).

- `rho_default` (L, default `1.7`): rho_2..rho_G and the rho_1 target where they are not given.
- `psi_default_deg` (deg, default `0`): every arm angle where `psi_deg` is not given.
- `psi_deg` (list of deg, optional): psi_1..psi_G, exactly G values.
- `rho` (list of L, optional): rho_2..rho_G, exactly G - 1 values.
- `rho_target` (L, default `rho_default`): the wanted rho_1.
- `rho_adjust` (true/false, default `true`): shift rho_2..rho_G until rho_1 = `rho_target`.

## `environment`

Every obstacle is placed by `origin_m` (3 numbers, m, default `[0, 0, 0]`) and `rpy_deg` (roll, pitch, yaw in
deg, applied as Rz(yaw) Ry(pitch) Rx(roll), default `[0, 0, 0]`), both in the base frame.

- `truss` (mapping, optional): a generated square truss.  In its own frame it spans
  [0, nx a] x [0, ny a] x [0, nz a].  Keys:
  - `bay_size_m` (m, default `0.4`, > 0): a, the edge of the cubic bays;
  - `bays` (three whole numbers >= 1, default `[3, 1, 1]`): nx, ny, nz, the bays along x, y, z;
  - `strut_radius_m` (m, default `0.01`, > 0 and < a/2): radius of the round struts;
  - `diagonals` (true/false, default `true`): one diagonal strut across every outer face of each bay;
  - `origin_m`, `rpy_deg`.
- `mesh` (path or mapping, optional): one mesh file, `truss.stl` or `{path: truss.stl, origin_m, rpy_deg}`.
  The path is relative to the mission file's folder (or absolute); the file must exist and trimesh must read
  it (STL, OBJ, PLY, GLB, ...) as at least one triangle; its coordinates are metres.
- `meshes` (list, default `[]`): more mesh files, each written like `mesh`.
- `primitives` (list of mappings, default `[]`): each with
  - `kind` (required): `box`, `sphere` or `cylinder`;
  - `size_m` (3 numbers, m, each > 0; a box only, required there): the full edge lengths;
  - `radius_m` (m, > 0; a sphere or a cylinder, required there);
  - `length_m` (m, > 0; a cylinder only, required there): along its local z, centred on its origin;
  - `name` (string, optional); `origin_m`, `rpy_deg`.
- `clearance_margin_m` (m, default `0.01`, >= 0): the clearance the plan keeps between the arm's surface and
  every obstacle (and between non-adjacent links).

## `optimize`

Present (even as `{}`), the planner searches psi and rho at every node; omitted, it keeps the `ik` values.

- `enabled` (true/false, default `true`): switch the search off without deleting the block.
- `clearance` (true/false, default `true`): put the arm's clearance in the objective.
- `variables` (list of `psi`, `rho`, default `[psi, rho]`): what the search varies.
- `method` (string, default `differential_evolution`): the optimizer.
- `seed` (integer 0 .. 2**32 - 1, default: the mission's `seed`): seed of the optimizer.  A plan that fails
  with the search on is planned again with the next two seeds; summary.json records the seeds tried
  (`optimizer_seeds_tried`) and the one used (`optimizer_seed`).
- `max_evaluations` (integer >= 1, default `2000`): budget of objective evaluations per node.

## `trajectory`

`kind` (required) is `waypoints` or `circle`.

`kind: waypoints` lists the nodes:

- `nodes` (list, required, at least two): each a mapping of
  - `t_s` (s, required): the node's time; the first node at 0, then strictly increasing;
  - `position_m` (3 numbers, m, required): the tool point T, within the arm's reach;
  - `direction` (3 numbers, required, non-zero): the tool direction k, normalized on load.

`kind: circle` generates W + 1 nodes on a circle parallel to the base xy plane (the paper's eq. 35):
x = xo + R sin(a0 + a_j), y = yo + R cos(a0 + a_j), z = zo, j = 0 .. W.

- `center_m` (3 numbers, m, required): (xo, yo, zo).
- `radius_m` (m, required, > 0): R.
- `start_angle_deg` (deg, default `0`): a0.
- `sweep_deg` (deg, required, non-zero, at most 360 in magnitude): the arc from the first node to the last.
- `segments` (integer 1 .. 10000, required): W.
- `duration_s` (s, required, > 0): the time of the last node; node times are evenly spaced from 0.
- `spacing` (`even` or `cubic`, default `even`): `even`: a_j = sweep j / W; `cubic`:
  a_j = sweep (3 tau^2 - 2 tau^3), tau = j / W, which starts and stops at rest (the paper's Table 2).
- `direction` (3 numbers, non-zero): one tool direction for every node; or
- `directions` (list of W + 1 directions): one per node.  Give exactly one of the two.

Both kinds accept `max_path_deviation_m` (m, > 0, optional): how far the tool point may stray from the
straight segment (for `circle`, the arc) between consecutive nodes; omitted, the path between nodes is free.

## `timing`

- `mode` (`toppra` or `schedule`, default `toppra`): `toppra` times the path as fast as the joint velocity
  and acceleration limits allow, through the nodes in order; `schedule` keeps the nodes' own times and joins
  them by cubic splines in joint space, as in the paper.
- `sample_hz` (Hz, default `50`, > 0): the rate of the output samples.
"""

from __future__ import annotations

import difflib
import math
import types
import typing
from pathlib import Path
from typing import Annotated, Any, Literal, Union

import numpy as np
from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    StrictBool,
    ValidationError,
    ValidationInfo,
    field_validator,
)
from pydantic_core import PydanticCustomError

from hyperik.kinematics.attempt import reach
from hyperik.kinematics.chain import MAX_DOF, MIN_DOF
from hyperik.kinematics.layout import Layout
from hyperik.kinematics.parameters import RHO_MAX, RHO_MIN
from hyperik.mission.model import circle_arc_angles, circle_positions

MAX_SEED = 2**32 - 1
MAX_SEGMENTS = 10_000
DEFAULT_RADIUS_OVER_LENGTH = 0.15


# ----------------------------------------------------------------------------------------------- value types


def _show(value: Any) -> str:
    text = repr(value) if isinstance(value, str) else str(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _fail(kind: str, message: str, value: Any = None) -> PydanticCustomError:
    return PydanticCustomError(kind, message, {"value": _show(value)})


def _number(value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise _fail("number", "must be a number, got {value}", value)
    try:
        x = float(value)  # a string such as '1e-3' is how YAML 1.1 reads an exponent without a dot
    except ValueError:
        raise _fail("number", "must be a number, got {value}", value) from None
    if not math.isfinite(x):
        raise _fail("number", "must be a finite number, got {value}", value)
    return x


def _positive(value: Any) -> float:
    x = _number(value)
    if x <= 0:
        raise _fail("positive", "must be greater than 0, got {value}", value)
    return x


def _non_negative(value: Any) -> float:
    x = _number(value)
    if x < 0:
        raise _fail("non_negative", "must be 0 or more, got {value}", value)
    return x


def _whole(value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not float(value).is_integer():
        raise _fail("whole", "must be a whole number, got {value}", value)
    return int(value)


def _dof(value: Any) -> int:
    n = _whole(value)
    if n % 2 or not MIN_DOF <= n <= MAX_DOF:
        raise _fail("dof", f"must be an even whole number from {MIN_DOF} to {MAX_DOF}, got {{value}}", value)
    return n


def _joint_limit(value: Any) -> float:
    x = _number(value)
    if not 0 < x <= 180:
        raise _fail("joint_limit", "must lie in (0, 180] deg, got {value}", value)
    return x


def _rho(value: Any) -> float:
    x = _number(value)
    if not RHO_MIN - 1e-12 <= x <= RHO_MAX + 1e-12:
        raise _fail("rho", "must lie in [sqrt 2, 2] = [1.4142, 2] (in L), got {value}", value)
    return x


def _seed(value: Any) -> int:
    n = _whole(value)
    if not 0 <= n <= MAX_SEED:
        raise _fail("seed", "must be a whole number from 0 to 2**32 - 1, got {value}", value)
    return n


def _count(value: Any) -> int:
    n = _whole(value)
    if n < 1:
        raise _fail("count", "must be a whole number >= 1, got {value}", value)
    return n


def _segments(value: Any) -> int:
    n = _count(value)
    if n > MAX_SEGMENTS:
        raise _fail("segments", f"must be at most {MAX_SEGMENTS}, got {{value}}", value)
    return n


def _sweep(value: Any) -> float:
    x = _number(value)
    if x == 0 or abs(x) > 360:
        raise _fail("sweep", "must be non-zero and at most 360 deg in magnitude, got {value}", value)
    return x


def _vector(value: Any) -> tuple[float, float, float]:
    try:
        if not isinstance(value, (list, tuple)) or len(value) != 3:
            raise _fail("vector", "", value)
        x, y, z = (_number(c) for c in value)
    except PydanticCustomError:
        raise _fail("vector", "must be a finite 3-vector [x, y, z], got {value}", value) from None
    return (x, y, z)


def _positive_vector(value: Any) -> tuple[float, float, float]:
    v = _vector(value)
    if min(v) <= 0:
        raise _fail("vector", "every component must be greater than 0, got {value}", value)
    return v


def _direction(value: Any) -> tuple[float, float, float]:
    try:
        v = _vector(value)
    except PydanticCustomError:
        v = None
    if v is None or float(np.linalg.norm(v)) < 1e-12:
        raise _fail("direction", "must be a non-zero 3-vector, got {value}", value)
    return v


def _bays(value: Any) -> tuple[int, int, int]:
    ok = isinstance(value, (list, tuple)) and len(value) == 3
    ok = ok and all(not isinstance(b, bool) and isinstance(b, int) and b >= 1 for b in value)
    if not ok:
        raise _fail("bays", "must be three whole numbers >= 1 (bays along x, y, z), got {value}", value)
    return (int(value[0]), int(value[1]), int(value[2]))


def _name(value: Any) -> str:
    if not isinstance(value, str) or not value.strip():
        raise _fail("name", "must be a non-empty string, got {value}", value)
    return value.strip()


def _mesh_entry(value: Any) -> Any:
    """``mesh: truss.stl`` is short for ``mesh: {path: truss.stl}``."""
    return {"path": value} if isinstance(value, str) else value


Number = Annotated[float, BeforeValidator(_number)]
Positive = Annotated[float, BeforeValidator(_positive)]
NonNegative = Annotated[float, BeforeValidator(_non_negative)]
Rho = Annotated[float, BeforeValidator(_rho)]
Vec3 = Annotated[tuple[float, float, float], BeforeValidator(_vector)]
PositiveVec3 = Annotated[tuple[float, float, float], BeforeValidator(_positive_vector)]
Direction = Annotated[tuple[float, float, float], BeforeValidator(_direction)]
Name = Annotated[str, BeforeValidator(_name)]


# ----------------------------------------------------------------------------------------------------- models


class _Block(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class ManipulatorSchema(_Block):
    dof: Annotated[int, BeforeValidator(_dof)]
    link_length_m: Positive
    link_radius_m: Positive | None = None
    joint_limit_deg: Annotated[float, BeforeValidator(_joint_limit)] = 90.0
    max_joint_velocity_deg_s: Positive = 10.0
    max_joint_acceleration_deg_s2: Positive = 20.0


class IKSchema(_Block):
    rho_default: Rho = 1.7
    psi_default_deg: Number = 0.0
    psi_deg: list[Number] | None = None
    rho: list[Rho] | None = None
    rho_target: Rho | None = None
    rho_adjust: StrictBool = True


class _Placed(_Block):
    origin_m: Vec3 = (0.0, 0.0, 0.0)
    rpy_deg: Vec3 = (0.0, 0.0, 0.0)


class TrussSchema(_Placed):
    bay_size_m: Positive = 0.4
    bays: Annotated[tuple[int, int, int], BeforeValidator(_bays)] = (3, 1, 1)
    strut_radius_m: Positive = 0.01
    diagonals: StrictBool = True


class MeshSchema(_Placed):
    path: str

    @field_validator("path", mode="before")
    @classmethod
    def _readable_mesh(cls, value: Any, info: ValidationInfo) -> str:
        if not isinstance(value, str) or not value.strip():
            raise _fail("mesh", "must be the path of a mesh file, got {value}", value)
        base = Path((info.context or {}).get("base_dir", "."))
        path = (base / Path(value).expanduser()).resolve()
        if not path.is_file():
            raise PydanticCustomError("mesh", "no such file: {path}", {"path": str(path)})
        faces = _triangle_count(path)
        if isinstance(faces, str):
            raise PydanticCustomError(
                "mesh", "{path} cannot be read as a mesh: {why}", {"path": str(path), "why": faces}
            )
        if faces < 1:
            raise PydanticCustomError("mesh", "{path} contains no triangles", {"path": str(path)})
        return str(path)


def _triangle_count(path: Path) -> int | str:
    """How many triangles trimesh reads from ``path``, or why it cannot read it."""
    import trimesh

    try:
        mesh = trimesh.load(str(path), force="mesh")
    except Exception as exc:  # noqa: BLE001 - trimesh raises many kinds on unreadable files
        return f"{type(exc).__name__}: {exc}"
    faces = getattr(mesh, "faces", None)
    return 0 if faces is None else len(faces)


class PrimitiveSchema(_Placed):
    kind: Literal["box", "sphere", "cylinder"]
    size_m: PositiveVec3 | None = None
    radius_m: Positive | None = None
    length_m: Positive | None = None
    name: str | None = None


class EnvironmentSchema(_Block):
    truss: TrussSchema | None = None
    mesh: Annotated[MeshSchema | None, BeforeValidator(_mesh_entry)] = None
    meshes: list[Annotated[MeshSchema, BeforeValidator(_mesh_entry)]] = []
    primitives: list[PrimitiveSchema] = []
    clearance_margin_m: NonNegative = 0.01


class OptimizeSchema(_Block):
    enabled: StrictBool = True
    clearance: StrictBool = True
    variables: list[Literal["psi", "rho"]] = ["psi", "rho"]
    method: Literal["differential_evolution"] = "differential_evolution"
    seed: Annotated[int, BeforeValidator(_seed)] | None = None
    max_evaluations: Annotated[int, BeforeValidator(_count)] = 2000


class NodeSchema(_Block):
    t_s: Number
    position_m: Vec3
    direction: Direction


class WaypointsSchema(_Block):
    kind: Literal["waypoints"]
    nodes: Annotated[list[NodeSchema], Field(min_length=2)]
    max_path_deviation_m: Positive | None = None


class CircleSchema(_Block):
    kind: Literal["circle"]
    center_m: Vec3
    radius_m: Positive
    start_angle_deg: Number = 0.0
    sweep_deg: Annotated[float, BeforeValidator(_sweep)]
    segments: Annotated[int, BeforeValidator(_segments)]
    duration_s: Positive
    spacing: Literal["even", "cubic"] = "even"
    direction: Direction | None = None
    directions: list[Direction] | None = None
    max_path_deviation_m: Positive | None = None


class TimingSchema(_Block):
    mode: Literal["toppra", "schedule"] = "toppra"
    sample_hz: Positive = 50.0


class MissionSchema(_Block):
    name: Name
    description: str = ""
    seed: Annotated[int, BeforeValidator(_seed)] = 0
    manipulator: ManipulatorSchema
    ik: IKSchema | None = None
    environment: EnvironmentSchema | None = None
    optimize: OptimizeSchema | None = None
    trajectory: Annotated[Union[WaypointsSchema, CircleSchema], Field(discriminator="kind")]  # noqa: UP007
    timing: TimingSchema | None = None


# ------------------------------------------------------------------------------------------------ validation

Problem = tuple[str, str]  # (field path such as "trajectory.nodes[1].direction", what is wrong)


def validate(data: dict, base_dir: Path) -> tuple[MissionSchema | None, list[Problem]]:
    """Check ``data`` (a parsed mission mapping); relative mesh paths are resolved against ``base_dir``.

    Returns the validated schema and no problems, or None and every problem found.  Rules that relate several
    keys are checked once every key is valid on its own.
    """
    try:
        schema = MissionSchema.model_validate(data, context={"base_dir": str(base_dir)})
    except ValidationError as exc:
        problems = [_describe(err) for err in exc.errors()]
        # A misspelt required key shows as unknown; its "missing" twin adds nothing to "did you mean".
        meant = {_meant_path(msg, path) for path, msg in problems if msg.startswith(_UNKNOWN)}
        return None, [(p, m) for p, m in problems if not (m == _MISSING and p in meant)]
    problems = cross_check(schema)
    return (None, problems) if problems else (schema, [])


def format_path(loc: tuple) -> str:
    """``("trajectory", "nodes", 1, "direction")`` -> ``"trajectory.nodes[1].direction"``."""
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def _describe(err: dict) -> Problem:
    kind, ctx = err["type"], err.get("ctx") or {}
    loc, model = _resolve(tuple(err["loc"]))
    got = _show(err.get("input"))
    if kind == "extra_forbidden":
        return format_path(loc), _unknown_key_message(str(loc[-1]), model)
    if kind == "union_tag_not_found":
        return format_path(loc + ("kind",)), "required key is missing (one of 'waypoints', 'circle')"
    if kind == "union_tag_invalid":
        return format_path(
            loc + ("kind",)
        ), f"must be one of {ctx.get('expected_tags')}, got {ctx.get('tag')!r}"
    messages = {
        "missing": _MISSING,
        "model_type": f"must be a mapping of keys, got {got}",
        "model_attributes_type": f"must be a mapping of keys, got {got}",
        "dict_type": f"must be a mapping of keys, got {got}",
        "list_type": f"must be a list, got {got}",
        "string_type": f"must be a string, got {got}",
        "bool_type": f"must be true or false, got {got}",
        "literal_error": f"must be {ctx.get('expected')}, got {got}",
        "too_short": f"must have at least {ctx.get('min_length')} items, got {ctx.get('actual_length')}",
    }
    message = messages.get(kind, err["msg"].replace("Input should", "must").replace("Value error, ", ""))
    return format_path(loc), message


_MISSING = "required key is missing"
_UNKNOWN = "unknown key"


def _unknown_key_message(key: str, model: type[BaseModel] | None) -> str:
    valid = list(model.model_fields) if model is not None else []
    close = difflib.get_close_matches(key, valid, n=1, cutoff=0.6)
    if close:
        return f"{_UNKNOWN} (did you mean '{close[0]}'?)"
    return _UNKNOWN + (f"; valid keys: {', '.join(valid)}" if valid else "")


def _meant_path(message: str, path: str) -> str:
    """The path of the key an unknown-key message suggests (``a.b.kee`` -> ``a.b.key``)."""
    if "'" not in message:
        return ""
    suggestion = message.split("'")[1]
    parent, dot, _ = path.rpartition(".")
    return f"{parent}{dot}{suggestion}"


def _unwrap(tp: Any) -> Any:
    """Strip Annotated and Optional from a type."""
    while True:
        origin = typing.get_origin(tp)
        if origin is Annotated:
            tp = typing.get_args(tp)[0]
        elif origin in (Union, types.UnionType):
            args = [a for a in typing.get_args(tp) if a is not type(None)]
            if len(args) != 1:
                return tp
            tp = args[0]
        else:
            return tp


def _resolve(loc: tuple) -> tuple[tuple, type[BaseModel] | None]:
    """Walk the schema along a pydantic error location.

    Returns the location as the user wrote it (the tag pydantic adds for the trajectory ``kind`` removed) and
    the model that holds the last element (the one whose keys an unknown key should be compared with).
    """
    tp: Any = MissionSchema
    clean: list = []
    parent: type[BaseModel] | None = None
    for part in loc:
        tp = _unwrap(tp)
        origin = typing.get_origin(tp)
        if isinstance(tp, type) and issubclass(tp, BaseModel):
            parent = tp
            clean.append(part)
            field = tp.model_fields.get(part) if isinstance(part, str) else None
            tp = field.annotation if field is not None else None
        elif origin in (list, tuple) and isinstance(part, int):
            clean.append(part)
            tp = typing.get_args(tp)[0]
        elif origin in (Union, types.UnionType):
            members = [m for m in typing.get_args(tp) if isinstance(m, type) and issubclass(m, BaseModel)]
            tp = next((m for m in members if _tag(m) == part), None)
            if tp is None:
                clean.append(part)
        else:
            clean.append(part)
            tp = None
    return tuple(clean), parent


def _tag(model: type[BaseModel]) -> str | None:
    field = model.model_fields.get("kind")
    args = typing.get_args(field.annotation) if field is not None else ()
    return args[0] if args else None


def cross_check(m: MissionSchema) -> list[Problem]:
    """The rules that relate several keys, on a mission whose keys are each valid."""
    problems: list[Problem] = []
    arm = m.manipulator
    groups = Layout(arm.dof // 2).n_groups
    ik = m.ik or IKSchema()
    if ik.psi_deg is not None and len(ik.psi_deg) != groups:
        problems.append(
            (
                "ik.psi_deg",
                f"expected {groups} values (psi_1..psi_G for {arm.dof} DOF), got {len(ik.psi_deg)}",
            )
        )
    if ik.rho is not None and len(ik.rho) != groups - 1:
        want = max(groups - 1, 0)
        problems.append(
            ("ik.rho", f"expected {want} values (rho_2..rho_G for {arm.dof} DOF), got {len(ik.rho)}")
        )
    if arm.link_radius_m is not None and arm.link_radius_m >= arm.link_length_m:
        problems.append(
            ("manipulator.link_radius_m", f"must be smaller than link_length_m ({arm.link_length_m:g} m)")
        )
    if m.environment is not None:
        problems += _environment_problems(m.environment)
    if m.optimize is not None and len(set(m.optimize.variables)) != len(m.optimize.variables):
        problems.append(("optimize.variables", "lists a variable twice"))
    problems += _trajectory_problems(m.trajectory, arm.dof // 2, arm.link_length_m)
    return problems


def _environment_problems(env: EnvironmentSchema) -> list[Problem]:
    problems: list[Problem] = []
    if env.truss is not None and 2 * env.truss.strut_radius_m >= env.truss.bay_size_m:
        problems.append(("environment.truss.strut_radius_m", "must be less than half of bay_size_m"))
    needs = {"box": ("size_m",), "sphere": ("radius_m",), "cylinder": ("radius_m", "length_m")}
    for i, prim in enumerate(env.primitives):
        for key in ("size_m", "radius_m", "length_m"):
            here = f"environment.primitives[{i}].{key}"
            given = getattr(prim, key) is not None
            if key in needs[prim.kind] and not given:
                problems.append((here, f"required for a {prim.kind}"))
            elif key not in needs[prim.kind] and given:
                problems.append((here, f"not used by a {prim.kind}; remove it"))
    return problems


def _trajectory_problems(
    traj: WaypointsSchema | CircleSchema, n_ujoints: int, link_length_m: float
) -> list[Problem]:
    problems: list[Problem] = []
    if isinstance(traj, WaypointsSchema):
        if traj.nodes[0].t_s != 0:
            problems.append(
                ("trajectory.nodes[0].t_s", f"the first node must be at 0 s, got {traj.nodes[0].t_s:g}")
            )
        for i in range(1, len(traj.nodes)):
            prev, now = traj.nodes[i - 1].t_s, traj.nodes[i].t_s
            if now <= prev:
                problems.append(
                    (
                        f"trajectory.nodes[{i}].t_s",
                        f"must be later than the previous node ({prev:g} s), got {now:g}",
                    )
                )
        for i, node in enumerate(traj.nodes):
            why = _reach_problem(
                np.array(node.position_m), np.array(node.direction), n_ujoints, link_length_m
            )
            if why:
                problems.append((f"trajectory.nodes[{i}].position_m", why))
        return problems
    if traj.direction is not None and traj.directions is not None:
        problems.append(
            ("trajectory.directions", "give direction (one for every node) or directions, not both")
        )
        return problems
    if traj.direction is None and traj.directions is None:
        problems.append(("trajectory.direction", f"{_MISSING} (or directions, one per node)"))
        return problems
    n_nodes = traj.segments + 1
    if traj.directions is not None and len(traj.directions) != n_nodes:
        problems.append(
            (
                "trajectory.directions",
                f"expected {n_nodes} directions (segments + 1), got {len(traj.directions)}",
            )
        )
        return problems
    arc = circle_arc_angles(np.radians(traj.sweep_deg), traj.segments, traj.spacing)
    points = circle_positions(np.array(traj.center_m), traj.radius_m, np.radians(traj.start_angle_deg), arc)
    dirs = traj.directions if traj.directions is not None else [traj.direction] * n_nodes
    for j, (p, k) in enumerate(zip(points, dirs)):
        why = _reach_problem(p, np.array(k), n_ujoints, link_length_m)
        if why:
            problems.append(("trajectory.center_m", f"node {j} of the circle: {why}"))
            break
    return problems


def _reach_problem(p: np.ndarray, k: np.ndarray, n_ujoints: int, link_length_m: float) -> str | None:
    """Why the tip of an arm of ``n_ujoints`` links of ``link_length_m`` cannot be at ``p`` along ``k``: the IK's
    own reach check (:func:`hyperik.kinematics.attempt.reach`)."""
    where, dist = reach(np.asarray(p, dtype=float), np.asarray(k, dtype=float) / np.linalg.norm(k), n_ujoints,
                        float(link_length_m))
    arm = n_ujoints * link_length_m
    if where == 1:
        return f"lies {dist:.4g} m from the base, beyond the arm's length {arm:.4g} m"
    if where == 2:
        return (
            f"with this direction the last U-joint would lie {dist:.4g} m from the base, beyond the "
            f"{arm - link_length_m:.4g} m the other links reach"
        )
    return None


# ------------------------------------------------------------------------------------------------------
# walking the schema (for dotted key paths into a mission)


def _models(tp: Any) -> list[type[BaseModel]]:
    tp = _unwrap(tp)
    if isinstance(tp, type) and issubclass(tp, BaseModel):
        return [tp]
    if typing.get_origin(tp) in (Union, types.UnionType):
        return [m for a in typing.get_args(tp) for m in _models(a)]
    return []


def schema_fields(tp: Any, node: dict) -> dict[str, Any] | None:
    """The keys a mission mapping ``node`` may hold where its schema type is ``tp``, each with the schema type
    of its value; None where unknown.  Of a union of blocks (the trajectory kinds) the one that
    ``node['kind']`` names.  (The sweep's dotted keys walk the schema with this.)"""
    models = _models(tp) if tp is not None else []
    if not models:
        return None
    if len(models) > 1:
        tagged = [m for m in models if _tag(m) == node.get("kind")]
        models = tagged or models
    fields: dict[str, Any] = {}
    for m in models:
        fields.update({name: f.annotation for name, f in m.model_fields.items()})
    return fields


def _tag(model: type[BaseModel]) -> Any:
    field = model.model_fields.get("kind")
    args = typing.get_args(field.annotation) if field is not None else ()
    return args[0] if args else None


def schema_item_type(tp: Any) -> Any:
    """The schema type of the items of a list whose schema type is ``tp`` (None where unknown)."""
    tp = _unwrap(tp) if tp is not None else None
    if typing.get_origin(tp) in (list, tuple):
        args = typing.get_args(tp)
        return args[0] if args else None
    return None
