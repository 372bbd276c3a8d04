"""The mission file's schema: one pydantic model a block (pydantic is used only in :mod:`hyperik.mission`,
where YAML is validated).  The key reference is the README's "Mission file reference"."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, Literal, Union

import numpy as np
from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    StrictBool,
    ValidationInfo,
    field_validator,
)
from pydantic_core import PydanticCustomError

from hyperik.mission import values as v
from hyperik.mission.model import circle_arc_angles, circle_positions

DEFAULT_RADIUS_OVER_LENGTH = 0.15

Number = Annotated[float, BeforeValidator(v.number)]
Positive = Annotated[float, BeforeValidator(v.positive)]
NonNegative = Annotated[float, BeforeValidator(v.non_negative)]
Rho = Annotated[float, BeforeValidator(v.rho)]
Vec3 = Annotated[tuple[float, float, float], BeforeValidator(v.vector)]
PositiveVec3 = Annotated[tuple[float, float, float], BeforeValidator(v.positive_vector)]
Direction = Annotated[tuple[float, float, float], BeforeValidator(v.direction)]
Name = Annotated[str, BeforeValidator(v.name)]
Inertia = Annotated[tuple, BeforeValidator(v.inertia)]
Masses = Annotated[Union[float, tuple[float, ...]], BeforeValidator(v.masses)]  # noqa: UP007
TargetsFrame = Literal["base", "inertial"]


class _Block(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class ManipulatorSchema(_Block):
    dof: Annotated[int, BeforeValidator(v.dof)]
    link_length_m: Positive
    link_radius_m: Positive | None = None
    joint_limit_deg: Annotated[float, BeforeValidator(v.joint_limit)] = 90.0
    max_joint_velocity_deg_s: Positive = 10.0
    max_joint_acceleration_deg_s2: Positive = 20.0
    link_mass_kg: Masses | None = None
    link_inertia_kgm2: Inertia | None = None
    payload_kg: NonNegative = 0.0


class BaseSchema(_Block):
    free_floating: StrictBool
    mass_kg: Positive | None = None
    inertia_kgm2: Inertia | None = None
    com_m: Vec3 = (0.0, 0.0, 0.0)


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
    bays: Annotated[tuple[int, int, int], BeforeValidator(v.bays)] = (3, 1, 1)
    strut_radius_m: Positive = 0.01
    diagonals: StrictBool = True


class MeshSchema(_Placed):
    path: str
    unit: Literal["mm", "m", "in"] = "m"

    @field_validator("path", mode="before")
    @classmethod
    def _readable_mesh(cls, value: Any, info: ValidationInfo) -> str:
        if not isinstance(value, str) or not value.strip():
            raise v.fail("mesh", "must be the path of a mesh file, got {value}", value)
        base = Path((info.context or {}).get("base_dir", "."))
        path = (base / Path(value).expanduser()).resolve()
        if not path.is_file():
            raise PydanticCustomError("mesh", "no such file: {path}", {"path": str(path)})
        from hyperik.clearance.meshes import MeshReadError, read_mesh

        try:  # through the cache of mesh files, so that the plan does not read it again
            faces = len(read_mesh(path)[0].faces)
        except MeshReadError as exc:
            if exc.why is not None:
                why = {"path": str(path), "why": exc.why}
                raise PydanticCustomError("mesh", "{path} cannot be read as a mesh: {why}", why) from None
            faces = 0
        if faces < 1:
            raise PydanticCustomError("mesh", "{path} contains no triangles", {"path": str(path)})
        return str(path)


class PrimitiveSchema(_Placed):
    kind: Literal["box", "sphere", "cylinder"]
    size_m: PositiveVec3 | None = None
    radius_m: Positive | None = None
    length_m: Positive | None = None
    name: str | None = None


class EnvironmentSchema(_Block):
    truss: TrussSchema | None = None
    mesh: Annotated[MeshSchema | None, BeforeValidator(v.mesh_entry)] = None
    meshes: list[Annotated[MeshSchema, BeforeValidator(v.mesh_entry)]] = []
    primitives: list[PrimitiveSchema] = []
    clearance_margin_m: NonNegative = 0.01


class OptimizeSchema(_Block):
    enabled: StrictBool = True
    clearance: StrictBool = True
    variables: list[Literal["psi", "rho"]] = ["psi", "rho"]
    method: Literal["differential_evolution"] = "differential_evolution"
    seed: Annotated[int, BeforeValidator(v.seed)] | None = None
    max_evaluations: Annotated[int, BeforeValidator(v.count)] = 2000
    base_attitude: StrictBool = False
    base_attitude_weight_m_per_deg: Positive | None = None
    joint_motion_weight_m_per_deg: NonNegative | None = None


class NodeSchema(_Block):
    t_s: Number
    position_m: Vec3
    direction: Direction


class ConfigurationSchema(_Block):
    joints_deg: Annotated[list[Number], Field(min_length=1)]


class _Moved(_Block):
    """Where the arm is before the first node and where it must be after the last (both optional)."""

    start: ConfigurationSchema | None = None
    end: ConfigurationSchema | Literal["start"] | None = None
    transfer_time_limit_s: Positive = 30.0


class WaypointsSchema(_Moved):
    kind: Literal["waypoints"]
    nodes: Annotated[list[NodeSchema], Field(min_length=2)]
    max_path_deviation_m: Positive | None = None
    targets_frame: TargetsFrame = "base"


class CircleSchema(_Moved):
    kind: Literal["circle"]
    center_m: Vec3
    radius_m: Positive
    start_angle_deg: Number = 0.0
    sweep_deg: Annotated[float, BeforeValidator(v.sweep)]
    segments: Annotated[int, BeforeValidator(v.segments)]
    duration_s: Positive
    spacing: Literal["even", "cubic"] = "even"
    direction: Direction | None = None
    directions: list[Direction] | None = None
    max_path_deviation_m: Positive | None = None
    targets_frame: TargetsFrame = "base"

    def points_and_directions(self) -> tuple[np.ndarray, list]:
        """The nodes' points (segments + 1, 3) m (the paper's eq. 35) and their directions."""
        arc = circle_arc_angles(np.radians(self.sweep_deg), self.segments, self.spacing)
        center, start = np.array(self.center_m), np.radians(self.start_angle_deg)
        points = circle_positions(center, self.radius_m, start, arc)
        return points, [self.direction] * (self.segments + 1) if self.directions is None else self.directions


class TimingSchema(_Block):
    mode: Literal["toppra", "schedule"] = "toppra"
    sample_hz: Positive = 50.0


class MissionSchema(_Block):
    name: Name
    description: str = ""
    seed: Annotated[int, BeforeValidator(v.seed)] = 0
    manipulator: ManipulatorSchema
    base: BaseSchema | None = None
    ik: IKSchema | None = None
    environment: EnvironmentSchema | None = None
    optimize: OptimizeSchema | None = None
    trajectory: Annotated[Union[WaypointsSchema, CircleSchema], Field(discriminator="kind")]  # noqa: UP007
    timing: TimingSchema | None = None
