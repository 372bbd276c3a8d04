"""The arm as a URDF robot description whose forward kinematics is exactly hyperik's DH model.

Every DH row ``Rz(theta_i) Tx(a_i) Rx(alpha_i)`` is a revolute joint ``q<i>`` about the z axis of its parent
link (DH frame i-1); its fixed part is the origin of the next joint, and of ``tool_joint`` after the last, so
link ``tool`` is DH frame n and ``base`` frame 0.  The geometry is the planner's capsule envelope: a cylinder
along every link with ``a = L``, a sphere at every universal joint and at the tool.  The effort limit is a
nominal value; the links carry no inertial data.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

from hyperik.atomic import atomic_write_text
from hyperik.errors import InvalidInputError
from hyperik.kinematics.chain import Chain

BASE_LINK = "base"
TOOL_LINK = "tool"
TOOL_JOINT = "tool_joint"
DEFAULT_EFFORT_N_M = 50.0


def joint_names(dof: int) -> tuple[str, ...]:
    """The names of the revolute joints, ``q1..qn``, as in trajectory.csv and trajectory.json."""
    return tuple(f"q{i}" for i in range(1, dof + 1))


@dataclass(frozen=True)
class UrdfArm:
    """The URDF's arm: ``chain``, the capsule radius ``link_radius_m`` (0 < R < L), the joints' speed limit
    ``max_velocity_rad_s``, the nominal torque limit ``effort_n_m`` (N m), the robot's ``name``."""

    chain: Chain
    link_radius_m: float
    max_velocity_rad_s: float
    effort_n_m: float = DEFAULT_EFFORT_N_M
    name: str = "hyperik_arm"

    def __post_init__(self) -> None:
        if not isinstance(self.chain, Chain):
            raise InvalidInputError(f"chain: expected a Chain, got {type(self.chain).__name__}")
        for field in ("link_radius_m", "max_velocity_rad_s", "effort_n_m"):
            value = getattr(self, field)
            try:
                number = float(value)
            except (TypeError, ValueError):
                raise InvalidInputError(f"{field}: must be a number, got {value!r}") from None
            if not math.isfinite(number) or number <= 0:
                raise InvalidInputError(f"{field}: must be a positive finite number, got {value!r}")
            object.__setattr__(self, field, number)
        if self.link_radius_m >= self.chain.link_length_m:
            raise InvalidInputError(
                f"link_radius_m: must be smaller than the link length ({self.chain.link_length_m:g} m), "
                f"got {self.link_radius_m:g}"
            )
        if not isinstance(self.name, str) or not self.name.strip():
            raise InvalidInputError(f"name: must be a non-empty string, got {self.name!r}")


def arm_from_mission(mission, effort_n_m: float = DEFAULT_EFFORT_N_M) -> UrdfArm:
    """The :class:`UrdfArm` of a loaded :class:`hyperik.mission.Mission`, named after it."""
    return UrdfArm(mission.chain, mission.link_radius_m, mission.max_joint_velocity_rad_s, effort_n_m,
                   name=mission.name)


def _num(x: float) -> str:
    """A float written so that it reads back as the same double."""
    x = float(x)
    return "0" if x == 0 else repr(x)


def _vec(values) -> str:
    return " ".join(_num(v) for v in values)


def _origin(parent: ET.Element, xyz=(0.0, 0.0, 0.0), rpy=(0.0, 0.0, 0.0)) -> None:
    ET.SubElement(parent, "origin", xyz=_vec(xyz), rpy=_vec(rpy))


def _shape(link: ET.Element, radius_m: float, length_m: float = 0.0) -> None:
    """The same primitive as visual and collision of ``link``: a sphere at the origin, or where ``length_m``
    > 0 a cylinder from it to ``(length_m, 0, 0)`` (URDF cylinders lie along z: turned +90 deg about y)."""
    for tag in ("visual", "collision"):
        element = ET.SubElement(link, tag)
        if length_m > 0:
            _origin(element, (length_m / 2, 0.0, 0.0), (0.0, math.pi / 2, 0.0))
            geometry = ET.SubElement(element, "geometry")
            ET.SubElement(geometry, "cylinder", radius=_num(radius_m), length=_num(length_m))
        else:
            _origin(element)
            geometry = ET.SubElement(element, "geometry")
            ET.SubElement(geometry, "sphere", radius=_num(radius_m))
        if tag == "visual":
            ET.SubElement(element, "material", name="arm")


def urdf_text(arm: UrdfArm) -> str:
    """The URDF document (XML text) of ``arm``."""
    chain = arm.chain
    alpha, a = chain.dh_alpha_rad, chain.dh_a_m
    limit = chain.joint_limit_rad
    robot = ET.Element("robot", name=arm.name)
    robot.append(ET.Comment(
        f" {chain.dof}-DOF PY-YP arm, link length {chain.link_length_m!r} m, radius {arm.link_radius_m!r} m, "
        f"joints q1..q{chain.dof} within +/-{limit!r} rad. Standard DH rows Rz(q_i) Tx(a_i) Rx(alpha_i): "
        "link i is DH frame i-1 turned by q_i, joint i+1 sits at Tx(a_i) Rx(alpha_i) in it; the tool frame "
        "is DH frame n, its x axis the end direction. "
    ))
    material = ET.SubElement(robot, "material", name="arm")
    ET.SubElement(material, "color", rgba="0.17 0.42 0.69 1")
    ET.SubElement(robot, "link", name=BASE_LINK)
    parent = BASE_LINK
    names, links = joint_names(chain.dof), tuple(f"link{i}" for i in range(1, chain.dof + 1))
    for i in range(chain.dof):
        joint = ET.SubElement(robot, "joint", name=names[i], type="revolute")
        ET.SubElement(joint, "parent", link=parent)
        ET.SubElement(joint, "child", link=links[i])
        if i == 0:
            _origin(joint)
        else:
            _origin(joint, (a[i - 1], 0.0, 0.0), (alpha[i - 1], 0.0, 0.0))
        ET.SubElement(joint, "axis", xyz="0 0 1")
        ET.SubElement(joint, "limit", lower=_num(-limit), upper=_num(limit), effort=_num(arm.effort_n_m),
                      velocity=_num(arm.max_velocity_rad_s))
        _shape(ET.SubElement(robot, "link", name=links[i]), arm.link_radius_m, a[i])
        parent = links[i]
    joint = ET.SubElement(robot, "joint", name=TOOL_JOINT, type="fixed")
    ET.SubElement(joint, "parent", link=parent)
    ET.SubElement(joint, "child", link=TOOL_LINK)
    _origin(joint, (a[-1], 0.0, 0.0), (alpha[-1], 0.0, 0.0))
    _shape(ET.SubElement(robot, "link", name=TOOL_LINK), arm.link_radius_m)
    ET.indent(robot, space="  ")
    return '<?xml version="1.0"?>\n' + ET.tostring(robot, encoding="unicode") + "\n"


def write_urdf(path: Path | str, arm: UrdfArm) -> Path:
    """Write the URDF of ``arm`` to ``path`` atomically; the path."""
    path = Path(path)
    atomic_write_text(path, urdf_text(arm))
    return path

