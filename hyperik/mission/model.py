"""A mission as the library works on it: plain frozen dataclasses in SI units and radians (nothing here knows
about YAML or pydantic), and the circle of the paper's section 5.1 (eq. 35)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hyperik.clearance.environment import EnvironmentSpec
from hyperik.clearance.settings import SearchSettings
from hyperik.dynamics.mass import MassModel
from hyperik.errors import InvalidInputError
from hyperik.kinematics.chain import Chain
from hyperik.kinematics.parameters import IKParameters, Target

CAP_MARGINS = 3.0  # the clearance cap of a mission's search, in clearance margins
BASE_ATTITUDE_WEIGHT_M_PER_DEG = 1.0  # the quiet-base search: a degree of base attitude drift costs 1 m


def _frozen_array(name: str, value, shape: tuple[int, ...]) -> np.ndarray:
    a = np.array(value, dtype=float)
    if a.shape != shape or not np.all(np.isfinite(a)):
        raise InvalidInputError(f"{name}: must be a finite array of shape {shape}, got {value!r}")
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Node:
    """One node of the trajectory: time ``t_s`` (s), tool point ``p_tip`` (3,) m and tool direction ``k_tip``
    (3,) (normalized here), read-only, in the ``base`` frame or the ``inertial`` one (of a free-floating base:
    its base frame at t = 0)."""

    t_s: float
    p_tip: np.ndarray
    k_tip: np.ndarray
    frame: str = "base"

    def __post_init__(self) -> None:
        t = float(self.t_s)
        if not np.isfinite(t) or t < 0:
            raise InvalidInputError(f"t_s: must be a finite time >= 0, got {self.t_s!r}")
        if self.frame not in ("base", "inertial"):
            raise InvalidInputError(f"frame: must be one of base, inertial, got {self.frame!r}")
        k = np.array(self.k_tip, dtype=float)
        if k.shape != (3,) or not np.all(np.isfinite(k)) or np.linalg.norm(k) < 1e-12:
            raise InvalidInputError(f"direction: must be a non-zero 3-vector, got {self.k_tip!r}")
        object.__setattr__(self, "t_s", t)
        object.__setattr__(self, "p_tip", _frozen_array("position_m", self.p_tip, (3,)))
        object.__setattr__(self, "k_tip", _frozen_array("direction", k / np.linalg.norm(k), (3,)))

    @property
    def target(self) -> Target:
        """The IK target of this node (base frame); an inertial node has none until its base's pose is known
        (:mod:`hyperik.planning.free_floating`)."""
        if self.frame != "base":
            raise InvalidInputError(f"a node given in the {self.frame} frame has no base-frame target of its own")
        return Target(self.p_tip, self.k_tip)


@dataclass(frozen=True)
class TimingSettings:
    """``mode``: ``toppra`` (time-optimal within the joint limits) or ``schedule`` (the nodes' own times,
    cubic splines); ``sample_hz``: the output samples' rate."""

    mode: str = "toppra"
    sample_hz: float = 50.0


@dataclass(frozen=True)
class OptimizeSettings:
    """The search over psi and rho at every node (``enabled`` false keeps the mission's IK parameters).

    ``clearance`` puts the arm's clearance in the objective; ``max_evaluations`` bounds the objective's
    evaluations per node; ``base_attitude`` adds the free-floating base's attitude drift to it,
    ``base_attitude_weight_m_per_deg`` metres a degree, against ``joint_motion_weight_m_per_deg`` metres a
    degree of joint motion (:mod:`hyperik.planning.quiet_base`).
    """

    enabled: bool = False
    clearance: bool = True
    variables: tuple[str, ...] = ("psi", "rho")
    method: str = "differential_evolution"
    seed: int = 0
    max_evaluations: int = 2000
    base_attitude: bool = False
    base_attitude_weight_m_per_deg: float = BASE_ATTITUDE_WEIGHT_M_PER_DEG
    joint_motion_weight_m_per_deg: float = 0.0

    def search_settings(self, margin_m: float, **overrides) -> SearchSettings | None:
        """How the clearance search searches a node for this block and the clearance margin ``margin_m`` (the
        cap at ``CAP_MARGINS`` margins), ``overrides`` setting any other field; None when the search is off
        or has neither clearance nor the base's attitude in its objective (then it keeps the plain solve)."""
        if not self.enabled or not (self.clearance or self.base_attitude):
            return None
        margin = float(margin_m)
        cap = CAP_MARGINS * margin if margin > 0 else SearchSettings.clearance_cap_m
        fields = {"variables": self.variables, "method": self.method, "seed": self.seed,
                  "max_evaluations": self.max_evaluations, "margin_m": margin, "clearance_cap_m": cap}
        return SearchSettings(**{**fields, **overrides})


@dataclass(frozen=True, eq=False)
class Mission:
    """Everything ``hyperik plan`` needs, checked and in SI units.

    ``source_path`` is the file the mission came from (or its label); ``nodes`` has at least two, their times
    from 0 increasing strictly; ``environment`` None is free space; ``max_path_deviation_m`` None leaves the
    tool's path between nodes free.  ``mass`` None is a fixed base, else the base is free-floating (the
    environment then stays fixed in the inertial frame, the base frame at t = 0).
    """

    name: str
    seed: int
    source_path: Path
    chain: Chain
    link_radius_m: float
    max_joint_velocity_rad_s: float
    max_joint_acceleration_rad_s2: float
    ik: IKParameters
    environment: EnvironmentSpec | None
    optimize: OptimizeSettings
    nodes: tuple[Node, ...]
    timing: TimingSettings
    max_path_deviation_m: float | None = None
    trajectory_kind: str = "waypoints"
    description: str = ""
    start_q_rad: np.ndarray | None = None
    end_q_rad: np.ndarray | None = None
    transfer_time_limit_s: float = 30.0
    mass: MassModel | None = None
    targets_frame: str = "base"

    def __post_init__(self) -> None:
        # The keys' values are checked where they are read (mission.schema, mission.rules); here what the
        # model itself holds to: the nodes in time order and read-only configurations.
        object.__setattr__(self, "nodes", tuple(self.nodes))
        if len(self.nodes) < 2:
            raise InvalidInputError(f"nodes: a trajectory needs at least two nodes, got {len(self.nodes)}")
        times = self.times_s
        if times[0] != 0 or np.any(np.diff(times) <= 0):
            why = f"nodes: times must start at 0 s and increase strictly, got {times.tolist()}"
            raise InvalidInputError(why)
        for key in ("start_q_rad", "end_q_rad"):
            if getattr(self, key) is not None:
                object.__setattr__(self, key, _frozen_array(key, getattr(self, key), (self.chain.dof,)))

    @property
    def transfers(self) -> bool:
        """Whether the plan has an approach (from ``start_q_rad``) or a retreat (to ``end_q_rad``)."""
        return self.start_q_rad is not None or self.end_q_rad is not None

    @property
    def free_floating(self) -> bool:
        return self.mass is not None

    @property
    def environment_frame(self) -> str:
        """The frame the environment is fixed in, as a node's ``frame`` names it: the base frame of a fixed
        base, the inertial frame of a free-floating one."""
        return "inertial" if self.free_floating else "base"

    @property
    def times_s(self) -> np.ndarray:
        """(N,) node times, s."""
        return np.array([n.t_s for n in self.nodes])

    def search_settings(self, **overrides) -> SearchSettings | None:
        """:meth:`OptimizeSettings.search_settings` with the environment's clearance margin."""
        margin = self.environment.clearance_margin_m if self.environment is not None else 0.0
        return self.optimize.search_settings(margin, **overrides)


def circle_arc_angles(sweep_rad: float, segments: int, spacing: str) -> np.ndarray:
    """(W+1,) arc angles a_j (rad) from 0 to ``sweep_rad``, W = ``segments``: ``even`` a_j = sweep j / W (eq.
    35), ``cubic`` a_j = sweep (3 tau^2 - 2 tau^3), tau = j / W, starting and stopping at rest (Table 2)."""
    if spacing not in ("even", "cubic"):
        raise InvalidInputError(f"spacing: must be one of even, cubic, got {spacing!r}")
    tau = np.arange(int(segments) + 1) / int(segments)
    scale = tau if spacing == "even" else 3 * tau**2 - 2 * tau**3
    return float(sweep_rad) * scale


def circle_positions(center_m: np.ndarray, radius_m: float, start_angle_rad: float, arc_rad: np.ndarray
                     ) -> np.ndarray:
    """(W+1, 3) points of the paper's eq. 35 (m): x = xo + R sin(a0 + a_j), y = yo + R cos(a0 + a_j), z = zo,
    for ``center_m`` (xo, yo, zo), ``radius_m`` R, ``start_angle_rad`` a0 and ``arc_rad`` (W+1,) the a_j."""
    c = np.asarray(center_m, dtype=float).reshape(3)
    angle = float(start_angle_rad) + np.asarray(arc_rad, dtype=float)
    return np.stack(
        [c[0] + radius_m * np.sin(angle), c[1] + radius_m * np.cos(angle), np.full(angle.shape, c[2])],
        axis=-1,
    )
