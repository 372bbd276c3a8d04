"""Missions among panels, tanks, spheres, antennas and a truss whose nodes have a clear solution by construction:
the generator of ``benchmarks/clutter.py``.

Each mission is drawn from its own random generator, ``numpy.random.default_rng([seed, index])``:

1. An arm of 16 to 40 DOF, 1.2-1.6 m long, joint limits +/-90 deg, link radius 0.16 L (12-25 mm).
2. Its known solutions: a smooth random bend (the pitch and yaw of every U-joint smooth functions along the arm,
   80-220 deg of turning in all, the first U-joint turning the arm off the x axis), every joint within +/-70 deg;
   the next node's solution is the previous one bent a little more (2-8 deg at most per joint), 2 to 4 nodes.
   Each node's target is the forward kinematics of its known solution (position and direction), written to
   full precision.
3. A truss in half of the missions (``environment.truss``: one or two bays of 0.4-0.5 m, 10 mm struts, with
   diagonals), the first node's tool inside its first bay where a pose of it is clear, else beside the arm.
4. Obstacles by class (the mission's index, in turn):

   - ``easy``: 3-5 obstacles 25-90 mm from the known solutions, and in half of them one where the default
     modal arm goes;
   - ``tight``: three obstacles within 12-20 mm of the margin at the known solutions, one or two more further
     off, one where the default modal arm goes;
   - ``blocked-node``: up to three obstacles (panels, tanks, spheres) set where the modal arms of one node go
     (the library's plain modal solve on a fixed family of backbone settings and arm angles, chosen greedily to
     cover most of them), each grown as large as the known solutions allow; one or two obstacles near the arm;
   - ``blocked-segment``: an obstacle on the straight joint motion between the default modal arms of two
     consecutive nodes (both default arms kept clear by the margin + 15 mm, by every obstacle), so that both
     nodes are clear and the path between hyperik's likely node solutions is not; one or two near the arm.

   A near obstacle is a panel (a thin box facing the arm), a tank (a cylinder, or a capsule: a cylinder and two
   spheres), a sphere, or an antenna (a thin post with a dish or a ball at its top), placed beside a point of
   the arm at a chosen clearance: moved along its direction from the arm until its least clearance to the
   known node solutions is that value.
5. Every known solution is kept clear by the margin (10 mm) + 12 mm, and every straight joint motion between
   consecutive known solutions by the margin + 5 mm (dense, :class:`hyperik.planning.motion_check.
   MotionChecker`): a clear plan exists.  In half of the missions a stowed start (the arm coiled behind its
   base, as in the example missions) with ``end: start``, where the coil is clear by the margin + 12 mm and the
   straight joint motions from it to the first node and from the last node back to it are clear by the margin.

Only the library's forward kinematics, its collision model (:class:`hyperik.clearance.collision.
CollisionScene`), its dense motion check and its plain modal solve (``solve``, ``solve_with``: for the modal
arms the obstacles are set against) are used, never the planner: the missions are the same on every checkout
whose modal solve is; their digest (``digest``) tells.
"""

from __future__ import annotations

import hashlib
import itertools
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from hyperik.clearance.collision import CollisionScene
from hyperik.clearance.environment import EnvironmentSpec, Pose, PrimitiveSpec, TrussSpec
from hyperik.kinematics.chain import Chain, forward_kinematics
from hyperik.kinematics.parameters import BackboneSetting, IKParameters, Target
from hyperik.kinematics.solver import solve, solve_with
from hyperik.planning.motion_check import MotionChecker, segment_samples

GENERATOR_SEED = 20261217
CLASSES = ("easy", "tight", "blocked-node", "blocked-segment")
DOFS = (16, 20, 24, 28, 32, 36, 40)
MARGIN_M = 0.01
NODE_EXTRA_M = 0.012  # every known node solution clear by the margin and this
MOTION_EXTRA_M = (
    0.005  # every straight joint motion between consecutive known solutions by the margin and this
)
TIGHT_EXTRA_M = 0.020  # a tight obstacle lies within this of the margin at the known solutions
DEFAULT_EXTRA_M = 0.015  # blocked-segment: the default modal arms at the nodes clear by the margin and this
JOINT_LIMIT_DEG = 90.0
KNOWN_LIMIT_DEG = 70.0  # the known solutions keep inside this
BASE_KEEPOUT_M = 0.12  # no obstacle nearer the base's origin
SAFETY_M = 0.002  # kept in hand when an obstacle is grown up to a bound
MAX_TRIES = 40
ROOM_STEP_M = 0.005  # the spacing of the points a guard's distance is measured to


@dataclass(frozen=True)
class Obstacle:
    """One obstacle of a scene: what it is (``panel``, ``tank``, ``capsule tank``, ``sphere``, ``antenna``,
    ``truss``), its primitives (base frame), its truss (for a truss), why it is there (``near``, ``tight``,
    ``default arm``, ``blocking``, ``segment``) and its least clearance (m) to the known node solutions."""

    kind: str
    role: str
    primitives: tuple[PrimitiveSpec, ...] = ()
    truss: TrussSpec | None = None
    known_clearance_m: float = float("nan")


@dataclass
class Generated:
    """A generated mission: its name and class, the arm, the known solutions ``q_known_rad`` (N, n), the
    obstacles, the stowed start (n,) rad or None, and notes (what was set where, for the file's comments)."""

    index: int
    name: str
    cls: str
    chain: Chain
    link_radius_m: float
    q_known_rad: np.ndarray
    obstacles: list[Obstacle] = field(default_factory=list)
    q_start_rad: np.ndarray | None = None
    notes: list[str] = field(default_factory=list)

    @property
    def environment(self) -> EnvironmentSpec:
        truss = next((o.truss for o in self.obstacles if o.truss is not None), None)
        prims = tuple(p for o in self.obstacles for p in o.primitives)
        return EnvironmentSpec(truss=truss, primitives=prims, clearance_margin_m=MARGIN_M)

    @property
    def targets(self) -> list[Target]:
        pose = forward_kinematics(self.chain, self.q_known_rad)
        return [Target(p, k) for p, k in zip(pose.p_base_tip, pose.k_base_tip)]


# --------------------------------------------------------------------------------------------------------------
# geometry


def pitch_yaw_indices(n_ujoints: int) -> tuple[np.ndarray, np.ndarray]:
    """The joint indices (M,) that bend each U-joint of the PY-YP chain in the base's x-z plane (pitch) and in
    its x-y plane (yaw) when the arm is straight: equal values along the arm bend it into a circular arc."""
    j = np.arange(n_ujoints)
    pitch = np.where(j % 2 == 0, 2 * j + 1, 2 * j)
    return pitch, np.where(j % 2 == 0, 2 * j, 2 * j + 1)


def smooth_profile(rng: np.random.Generator, m: int) -> np.ndarray:
    """(m,) a smooth random function along the arm, zero mean unit scale: two sines of random phase."""
    s = np.linspace(0.0, 1.0, m)
    c = rng.normal(size=3)
    f = (
        c[0]
        + c[1] * np.sin(np.pi * s + rng.uniform(0, 2 * np.pi))
        + c[2] * np.sin(2 * np.pi * s + rng.uniform(0, 2 * np.pi))
    )
    return f / max(np.abs(f).max(), 1e-9)


def bend(rng: np.random.Generator, chain: Chain, per_joint_rad: float) -> np.ndarray:
    """(n,) joints bending the arm smoothly, each at most ``per_joint_rad``."""
    m = chain.n_ujoints
    pitch, yaw = pitch_yaw_indices(m)
    q = np.zeros(chain.dof)
    q[pitch] = per_joint_rad * smooth_profile(rng, m) * rng.uniform(0.3, 1.0)
    q[yaw] = per_joint_rad * smooth_profile(rng, m) * rng.uniform(0.3, 1.0)
    return q


def stowed(chain: Chain, turn_deg: float) -> np.ndarray:
    """(n,) rad: the arm coiled behind its base, as in the example missions: the first U-joint turns it 75 deg
    up, every other one bends it by 300 / (M - 1) deg, in the x-z plane turned ``turn_deg`` about z."""
    m = chain.n_ujoints
    pitch, yaw = pitch_yaw_indices(m)
    q = np.zeros(chain.dof)
    q[pitch] = np.radians(300.0 / (m - 1))
    q[pitch[0]] = np.radians(75.0)
    q[yaw[0]] = np.radians(turn_deg)
    return np.radians(np.round(np.degrees(q), 2))  # as a user types it


def point_segment_distances(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(P, S) distances (m) from points (P, 3) to segments a-b (S, 3)."""
    d = b - a
    t = np.einsum("psk,sk->ps", points[:, None, :] - a[None], d) / np.maximum(
        np.einsum("sk,sk->s", d, d), 1e-300
    )
    t = np.clip(t, 0.0, 1.0)
    closest = a[None] + t[..., None] * d[None]
    return np.linalg.norm(points[:, None, :] - closest, axis=2)


def frame_along(d: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """(3, 3) a rotation whose third column is the unit vector ``d``, turned randomly about it."""
    z = d / np.linalg.norm(d)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    a = rng.uniform(0, 2 * np.pi)
    x, y = np.cos(a) * x + np.sin(a) * y, -np.sin(a) * x + np.cos(a) * y
    return np.column_stack([x, y, z])


def pose_of(R: np.ndarray, p: np.ndarray) -> Pose:
    """The mission pose of rotation R (3, 3) and origin p (3,): roll, pitch, yaw with R = Rz Ry Rx, in degrees
    as the file gives them and back to radians as the loader reads them (so the scene is the file's)."""
    rpy_deg = Rotation.from_matrix(R).as_euler("xyz", degrees=True)
    return Pose(origin_m=tuple(float(x) for x in p), rpy_rad=tuple(float(x) for x in np.radians(rpy_deg)))


def posed(parts: list[tuple], R: np.ndarray, p: np.ndarray) -> tuple[PrimitiveSpec, ...]:
    """Primitives of local parts (kind, name, dims dict, R_local, p_local) placed by R, p."""
    out = []
    for kind, name, dims, R_l, p_l in parts:
        dims = {
            k: (tuple(_down(x) for x in v) if isinstance(v, tuple) else _down(v)) for k, v in dims.items()
        }
        out.append(PrimitiveSpec(kind, pose=pose_of(R @ R_l, p + R @ p_l), name=name, **dims))
    return tuple(out)


def _down(x: float) -> float:
    """A size rounded down to 0.1 mm, as a user would write it (never larger than the size checked)."""
    return float(np.floor(float(x) * 1e4) / 1e4)


# --------------------------------------------------------------------------------------------------------------
# obstacle shapes, in a local frame: the point nearest the arm at the origin, the body towards +z

_X_AXIS = Rotation.from_euler("y", 90, degrees=True).as_matrix()  # local z onto x: a cylinder lying along x


def panel_parts(rng, name: str) -> list[tuple]:
    size = (rng.uniform(0.3, 0.8), rng.uniform(0.2, 0.6), rng.uniform(0.01, 0.03))
    return [("box", name, {"size_m": size}, np.eye(3), np.array([0.0, 0.0, size[2] / 2]))]


def tank_parts(rng, name: str, capsule: bool) -> list[tuple]:
    r, length = rng.uniform(0.08, 0.2), rng.uniform(0.25, 0.6)
    parts = [("cylinder", name, {"radius_m": r, "length_m": length}, _X_AXIS, np.array([0.0, 0.0, r]))]
    if capsule:
        for side, x in (("a", -length / 2), ("b", length / 2)):
            parts.append(("sphere", f"{name} dome {side}", {"radius_m": r}, np.eye(3), np.array([x, 0.0, r])))
    return parts


def sphere_parts(rng, name: str) -> list[tuple]:
    r = rng.uniform(0.04, 0.15)
    return [("sphere", name, {"radius_m": r}, np.eye(3), np.array([0.0, 0.0, r]))]


def antenna_parts(rng, name: str) -> list[tuple]:
    rp, h = rng.uniform(0.006, 0.012), rng.uniform(0.3, 0.6)
    parts = [("cylinder", f"{name} post", {"radius_m": rp, "length_m": h}, _X_AXIS, np.array([0.0, 0.0, rp]))]
    if rng.uniform() < 0.6:
        rd = rng.uniform(0.06, 0.14)
        parts.append(
            (
                "cylinder",
                f"{name} dish",
                {"radius_m": rd, "length_m": 0.012},
                _X_AXIS,
                np.array([h / 2 + 0.006, 0.0, rp + rng.uniform(0.0, 0.5) * rd]),
            )
        )
    else:
        rs = rng.uniform(0.03, 0.06)
        parts.append(("sphere", f"{name} ball", {"radius_m": rs}, np.eye(3), np.array([h / 2 + rs, 0.0, rp])))
    return parts


NEAR_KINDS = ("panel", "tank", "capsule tank", "sphere", "antenna")


def shape_parts(rng, kind: str, name: str) -> list[tuple]:
    if kind == "panel":
        return panel_parts(rng, name)
    if kind in ("tank", "capsule tank"):
        return tank_parts(rng, name, kind == "capsule tank")
    if kind == "sphere":
        return sphere_parts(rng, name)
    return antenna_parts(rng, name)


# --------------------------------------------------------------------------------------------------------------
# the scene being built


class Builder:
    """One mission's scene as it is built: the known solutions' arms (nodes and dense motions), the arms that
    must stay clear (with the clearance each needs), and the obstacles so far."""

    def __init__(self, g: Generated) -> None:
        self.g = g
        chain, r = g.chain, g.link_radius_m
        self.m = chain.n_ujoints
        self.r = r
        self.nodes_pts = forward_kinematics(chain, g.q_known_rad).p_base_points  # (N, M+1, 3)
        motion = [segment_samples(a, b) for a, b in itertools.pairwise(g.q_known_rad)]
        self.guards: list[tuple[np.ndarray, float]] = []  # (arms (B, M+1, 3), the clearance each needs)
        self._trees: list[cKDTree] = []  # points every ROOM_STEP_M along each guard's links
        self.guard(self.nodes_pts, MARGIN_M + NODE_EXTRA_M)
        self.guard(forward_kinematics(chain, np.concatenate(motion)).p_base_points, MARGIN_M + MOTION_EXTRA_M)
        self.counter = 0

    def guard(self, pts: np.ndarray, need_m: float) -> None:
        """Keep the arms ``pts`` (B, M+1, 3) clear of every obstacle by ``need_m``."""
        self.guards.append((pts, need_m))
        k = max(2, int(np.ceil(self.g.chain.link_length_m / ROOM_STEP_M)) + 1)
        t = np.linspace(0.0, 1.0, k)[:, None, None, None]
        along = pts[None, :, :-1] * (1 - t) + pts[None, :, 1:] * t
        self._trees.append(cKDTree(along.reshape(-1, 3)))

    def name(self, kind: str) -> str:
        self.counter += 1
        return f"{kind.split()[-1]} {self.counter}"

    def env_clearance(self, obstacle_env: EnvironmentSpec, pts: np.ndarray) -> np.ndarray:
        """(B,) least clearance (m) of the arms ``pts`` (B, M+1, 3) to the obstacles of ``obstacle_env`` alone."""
        scene = CollisionScene(obstacle_env, self.r)
        return scene.clearance_terms_batch(pts)[:, : pts.shape[1] - 1].min(axis=1)

    def allowed(self, env: EnvironmentSpec) -> bool:
        """Whether the obstacles of ``env`` keep every guard and keep off the base."""
        base = np.array([[[0.0, 0.0, 0.0], [0.0, 0.0, 1e-3]]])
        if self.env_clearance(env, base)[0] < BASE_KEEPOUT_M - self.r:
            return False
        return all(self.env_clearance(env, pts).min() >= need for pts, need in self.guards)

    def add(self, obstacle: Obstacle) -> None:
        env = EnvironmentSpec(truss=obstacle.truss, primitives=obstacle.primitives)
        c = float(self.env_clearance(env, self.nodes_pts).min())
        self.g.obstacles.append(
            Obstacle(obstacle.kind, obstacle.role, obstacle.primitives, obstacle.truss, c)
        )

    def room(self, points: np.ndarray) -> np.ndarray:
        """(P,) the radius (m) a ball at each of ``points`` (P, 3) may have: its distance to every guard's arms
        less what that guard needs, and to the base less the keep-out, less the safety.  The distance to an arm
        is to points every ROOM_STEP_M along its links (at most 0.1 mm long at 30 mm): a size to try, checked
        exactly by :meth:`allowed` before it is used."""
        room = np.linalg.norm(points, axis=1) - BASE_KEEPOUT_M
        for (_, need), tree in zip(self.guards, self._trees):
            room = np.minimum(room, tree.query(points)[0] - self.r - need)
        return room - SAFETY_M

    # ----------------------------------------------------------------------------------------------------------

    def place_near(self, rng, kind: str, clearance_m: float, role: str) -> bool:
        """An obstacle of ``kind`` beside a random point of a known arm, its least clearance to the known node
        solutions ``clearance_m``; False where no try keeps every guard."""
        for _ in range(MAX_TRIES):
            i = int(rng.integers(len(self.nodes_pts)))
            j = int(rng.integers(1, self.m))
            a, b = self.nodes_pts[i, j], self.nodes_pts[i, j + 1]
            p = a + rng.uniform(0.2, 0.8) * (b - a)
            u = (b - a) / np.linalg.norm(b - a)
            d = rng.normal(size=3)
            d -= d.dot(u) * u
            d /= np.linalg.norm(d)
            R = frame_along(d, rng)
            parts = shape_parts(rng, kind, self.name(kind))
            prims = self.fit_offset(parts, R, p, d, clearance_m)
            if prims is not None:
                self.add(Obstacle(kind, role, prims))
                return True
        return False

    def fit_offset(self, parts, R, p, d, clearance_m: float) -> tuple[PrimitiveSpec, ...] | None:
        """The parts placed at ``p + o d`` (rotation R) with o such that their least clearance to the known node
        solutions is ``clearance_m`` (within 0.2 mm), where every guard holds; else None."""
        o = self.r + clearance_m
        for _ in range(30):
            prims = posed(parts, R, p + o * d)
            c = float(self.env_clearance(EnvironmentSpec(primitives=prims), self.nodes_pts).min())
            if abs(c - clearance_m) < 2e-4:
                return prims if self.allowed(EnvironmentSpec(primitives=prims)) else None
            o += clearance_m - c
            if not -0.3 < o < 0.8:
                return None
        return None

    def place_truss(self, rng) -> bool:
        """A truss of one or two bays around the first node's tool (its tool inside the first bay), else
        beside the arm at 25-60 mm."""
        a = float(rng.uniform(0.4, 0.5))
        bays = (int(rng.integers(1, 3)), 1, 1)
        tip = self.nodes_pts[0, -1]
        for _ in range(3 * MAX_TRIES):
            R = Rotation.from_euler(
                "zyx", [rng.uniform(-180, 180), rng.uniform(-20, 20), rng.uniform(-20, 20)], degrees=True
            ).as_matrix()
            origin = tip - R @ (rng.uniform(0.25, 0.75, size=3) * a)
            truss = TrussSpec(a, bays, 0.01, True, pose_of(R, origin))
            if self.allowed(EnvironmentSpec(truss=truss)):
                self.add(Obstacle("truss", "around the tool", truss=truss))
                return True
        for _ in range(MAX_TRIES):  # beside: its z = 0 face towards the arm
            i, j = int(rng.integers(len(self.nodes_pts))), int(rng.integers(2, self.m))
            p = self.nodes_pts[i, j]
            d = rng.normal(size=3)
            d /= np.linalg.norm(d)
            R = frame_along(d, rng)
            corner = R @ (np.array([rng.uniform(0.2, 0.8) * bays[0], rng.uniform(0.2, 0.8), 0.0]) * a)
            target = float(rng.uniform(0.025, 0.06))
            o = target + self.r + 0.01
            for _ in range(30):
                truss = TrussSpec(a, bays, 0.01, True, pose_of(R, p + o * d - corner))
                c = float(self.env_clearance(EnvironmentSpec(truss=truss), self.nodes_pts).min())
                if abs(c - target) < 5e-4:
                    break
                o += target - c
            if abs(c - target) < 5e-4 and self.allowed(EnvironmentSpec(truss=truss)):
                self.add(Obstacle("truss", "beside the arm", truss=truss))
                return True
        return False

    def block(
        self, rng, arms: np.ndarray, role: str, budget: int, kinds: tuple[str, ...], size_m: float = 0.45
    ) -> float:
        """Up to ``budget`` obstacles set greedily where they block most of the modal ``arms`` (A, M+1, 3) (a
        blocked arm: clearance below the margin), each grown as large as the guards allow, at most ``size_m``
        across its middle (a ball's radius, half a panel's edge or a tank's length).  Returns the fraction of
        ``arms`` blocked."""
        if len(arms) == 0:
            return 0.0
        open_arms = np.ones(len(arms), bool)
        tip = arms[0, -1]
        for _ in range(budget):
            live = arms[open_arms]
            if not len(live):
                break
            t = np.array([0.25, 0.5, 0.75])[:, None, None, None]
            cand = (live[:, :-1][None] * (1 - t) + live[:, 1:][None] * t).reshape(-1, 3)
            far = (np.linalg.norm(cand, axis=1) > BASE_KEEPOUT_M + 0.05) & (
                np.linalg.norm(cand - tip, axis=1) > 0.1
            )
            cand = cand[far]
            if not len(cand):
                break
            if len(cand) > 1500:
                cand = cand[rng.choice(len(cand), 1500, replace=False)]
            room = self.room(cand)
            ok = room >= 0.03
            if not ok.any():
                break
            cand, room = cand[ok], room[ok]
            dist = np.stack(
                [point_segment_distances(cand, arm[:-1], arm[1:]).min(axis=1) for arm in live], axis=1
            )
            covers = (dist < room[:, None] + self.r + MARGIN_M).sum(axis=1)
            best = int(np.lexsort((room, covers))[-1])
            obstacle = self.grow(rng, cand[best], min(room[best], size_m), live, kinds, size_m)
            if obstacle is None:
                break
            self.add(Obstacle(obstacle[0], role, obstacle[1]))
            env = EnvironmentSpec(primitives=obstacle[1])
            blocked = self.env_clearance(env, arms) < MARGIN_M
            open_arms &= ~blocked
        return float(1.0 - open_arms.mean())

    def grow(self, rng, c: np.ndarray, room: float, arms: np.ndarray, kinds: tuple[str, ...], size_m: float):
        """An obstacle centred at ``c`` as large as the guards allow (up to ``size_m``): a panel across the
        arms' direction there, a tank (or a capsule tank) of radius ``room`` lying across it, else a ball of
        radius ``room``.  Returns (kind, primitives) or None."""
        kind = kinds[int(rng.integers(len(kinds)))]
        # the arms' direction near c
        dirs = []
        for arm in arms:
            k = int(np.argmin(point_segment_distances(c[None], arm[:-1], arm[1:])[0]))
            dirs.append(arm[k + 1] - arm[k])
        u = np.mean([v / np.linalg.norm(v) * np.sign(v @ dirs[0]) for v in dirs], axis=0)
        u = u / np.linalg.norm(u) if np.linalg.norm(u) > 1e-9 else np.array([1.0, 0.0, 0.0])
        R = frame_along(u, rng)
        name = self.name(kind)
        if kind == "sphere":
            prims = posed([("sphere", name, {"radius_m": room}, np.eye(3), np.zeros(3))], np.eye(3), c)
            return (kind, prims) if self.allowed(EnvironmentSpec(primitives=prims)) else None
        thick = min(0.02, room)
        aspect = rng.uniform(0.5, 1.0)

        def shape(s: float):
            if kind == "panel":
                return [("box", name, {"size_m": (2 * s, 2 * s * aspect, thick)}, np.eye(3), np.zeros(3))]
            # a tank lying across the arms, its radius the room, its length grown
            parts = [("cylinder", name, {"radius_m": room, "length_m": 2 * s}, _X_AXIS, np.zeros(3))]
            if kind == "capsule tank":
                parts += [
                    ("sphere", f"{name} dome {side}", {"radius_m": room}, np.eye(3), np.array([x, 0.0, 0.0]))
                    for side, x in (("a", -s), ("b", s))
                ]
            return parts

        lo, hi = 0.0, size_m
        for _ in range(14):
            s = 0.5 * (lo + hi)
            if self.allowed(EnvironmentSpec(primitives=posed(shape(s), R, c))):
                lo = s
            else:
                hi = s
        if lo < min(0.05, 0.8 * size_m):
            prims = posed([("sphere", name, {"radius_m": room}, np.eye(3), np.zeros(3))], np.eye(3), c)
            return ("sphere", prims) if self.allowed(EnvironmentSpec(primitives=prims)) else None
        return kind, posed(shape(lo), R, c)


# --------------------------------------------------------------------------------------------------------------
# modal arms


def modal_family(chain: Chain, target: Target, q_reference: np.ndarray | None) -> np.ndarray:
    """(A, M+1, 3) arms of the plain modal solve at ``target``: the default (``solve``) and ``solve_with`` on
    a fixed family of backbone settings (start along x0 or tilted 30 and 60 deg towards the target, four rolls,
    end-tangent weights 1 and 0.5) and arm angles (psi 0, 90, 180, 270 deg, rho 1.7): where the obstacles of a
    blocked node are set."""
    arms = []
    default = solve(chain, target, IKParameters(), q_reference=q_reference)
    if default.success:
        arms.append(default.p_base_points)
    p = target.p_base_tip
    perp = np.array([0.0, p[1], p[2]])
    dirs = [np.array([1.0, 0.0, 0.0])]
    if np.linalg.norm(perp) > 1e-9:
        perp /= np.linalg.norm(perp)
        dirs += [np.array([np.cos(a), 0, 0]) + np.sin(a) * perp for a in np.radians([30.0, 60.0])]
    for d in dirs:
        for roll in np.radians([0.0, 90.0, 180.0, 270.0]):
            for w in (1.0, 0.5):
                for psi in np.radians([0.0, 90.0, 180.0, 270.0]):
                    params = IKParameters(
                        psi_rad=float(psi), backbone=BackboneSetting(tuple(d), float(roll), None, w)
                    )
                    r = solve_with(chain, target, params, q_reference)
                    if r.success:
                        arms.append(r.p_base_points)
    return np.array(arms).reshape(-1, chain.n_ujoints + 1, 3)


def default_arms(chain: Chain, targets: list[Target]) -> list[np.ndarray | None]:
    """The default modal solution (n,) rad at each node (``solve`` with the default parameters, each node's
    branches from the previous one's), None where it fails."""
    out, q_prev = [], None
    for t in targets:
        r = solve(chain, t, IKParameters(), q_reference=q_prev)
        out.append(r.q_rad if r.success else None)
        q_prev = r.q_rad if r.success else q_prev
    return out


# --------------------------------------------------------------------------------------------------------------
# missions


def known_solutions(rng, chain: Chain, count: int, radius_m: float) -> np.ndarray | None:
    """(count, n) rad clear smooth bends (see the module), or None where this draw fails."""
    limit = np.radians(KNOWN_LIMIT_DEG)
    self_scene = CollisionScene(EnvironmentSpec(), radius_m)
    m = chain.n_ujoints
    pitch, yaw = pitch_yaw_indices(m)
    total = np.radians(rng.uniform(80, 220))
    q = bend(rng, chain, 2.0 * total / m)
    q[yaw[0]] += np.radians(rng.uniform(-60, 60))
    q[pitch[0]] += np.radians(rng.uniform(-35, 60))
    qs = [q]
    step = np.radians(rng.uniform(2, 8))
    for _ in range(count - 1):
        qs.append(qs[-1] + bend(rng, chain, step))
    qs = np.array(qs)
    if np.abs(qs).max() > limit:
        return None
    pose = forward_kinematics(chain, qs)
    pts = pose.p_base_points
    length = chain.total_length_m
    if np.linalg.norm(pose.p_base_tip, axis=1).min() < 0.4 * length or pose.p_base_tip[:, 0].min() < 0.25:
        return None
    if pts[:, 2:, 0].min() < -0.1:  # in front of the base: the stowed coil lies behind it
        return None
    if len(qs) > 1 and np.linalg.norm(np.diff(pose.p_base_tip, axis=0), axis=1).min() < 0.03:
        return None
    if self_scene.clearance_batch(pts).min() < MARGIN_M + NODE_EXTRA_M:
        return None
    motion = np.concatenate([segment_samples(a, b) for a, b in itertools.pairwise(qs)])
    if (
        self_scene.clearance_batch(forward_kinematics(chain, motion).p_base_points).min()
        < MARGIN_M + MOTION_EXTRA_M
    ):
        return None
    return qs


def generate(index: int, seed: int = GENERATOR_SEED) -> Generated:
    """Mission ``index`` of the set drawn with ``seed`` (its class: ``CLASSES[index % 4]``)."""
    rng = np.random.default_rng([seed, index])
    cls = CLASSES[index % len(CLASSES)]
    for attempt in range(MAX_TRIES):
        dof = int(rng.choice(DOFS))
        m = dof // 2
        link = float(np.round(rng.uniform(1.2, 1.6) / m, 4))
        radius = float(np.round(np.clip(0.16 * link, 0.012, 0.025), 4))
        chain = Chain(dof, link, np.radians(JOINT_LIMIT_DEG))
        count = int(rng.integers(2, 5))
        q = known_solutions(rng, chain, count, radius)
        if q is None:
            continue
        g = Generated(index, f"clutter-{index:03d}-{cls}", cls, chain, radius, q)
        if _furnish(rng, g):
            return g
    raise RuntimeError(f"mission {index}: no scene of class {cls} in {MAX_TRIES} draws")


def _furnish(rng, g: Generated) -> bool:
    """Put the obstacles of the mission's class around its known solutions (and its start); False where this
    draw cannot have them (the caller draws another arm)."""
    b = Builder(g)
    targets = g.targets
    defaults = default_arms(g.chain, targets)
    if rng.uniform() < 0.5:
        _stow(rng, g, b)
    segment = None
    if g.cls == "blocked-segment":
        if any(d is None for d in defaults):
            return False
        d_pts = forward_kinematics(g.chain, np.array(defaults)).p_base_points
        b.guard(d_pts, MARGIN_M + DEFAULT_EXTRA_M)  # both default arms stay clear: the nodes are
        gaps = []
        for i in range(len(defaults) - 1):
            mid = segment_samples(defaults[i], defaults[i + 1])
            mid = mid[len(mid) // 5 : max(len(mid) * 4 // 5, len(mid) // 5 + 1)]
            pts = forward_kinematics(g.chain, mid).p_base_points
            gaps.append((float(b.room(pts[:, 1:].reshape(-1, 3)).max()), i, pts))
        gap, i, pts = max(gaps, key=lambda x: x[0])
        if gap < 0.03:
            return False
        segment = (i, pts)
    if rng.uniform() < 0.5:
        b.place_truss(rng)
    if g.cls == "blocked-node":
        node = int(rng.integers(len(targets)))
        q_ref = defaults[node - 1] if node > 0 else None
        arms = modal_family(g.chain, targets[node], q_ref)
        share = b.block(rng, arms, "blocking", 3, ("panel", "panel", "tank", "capsule tank", "sphere"))
        if share < 0.5:
            return False
        g.notes.append(
            f"node {node}: {100 * share:.0f}% of {len(arms)} modal arms (the plain solve on a fixed "
            "family of backbones and arm angles) blocked by the blocking obstacles"
        )
    elif g.cls == "blocked-segment":
        i, pts = segment
        share = b.block(rng, pts, "segment", 2, ("tank", "capsule tank", "sphere"))
        if share == 0.0:
            return False
        g.notes.append(
            f"between nodes {i} and {i + 1}: {100 * share:.0f}% of the straight joint motion between "
            "the default modal arms blocked, both default arms clear by the margin + 15 mm"
        )
    elif g.cls == "tight" or rng.uniform() < 0.5:
        node = int(rng.integers(len(targets)))
        if defaults[node] is not None:
            arm = forward_kinematics(g.chain, defaults[node]).p_base_points[None]
            b.block(rng, arm, "default arm", 1, ("tank", "sphere", "panel"), float(rng.uniform(0.04, 0.09)))
    kinds = NEAR_KINDS
    if g.cls == "tight":
        for _ in range(3):
            if not b.place_near(
                rng,
                str(rng.choice(kinds)),
                float(rng.uniform(MARGIN_M + NODE_EXTRA_M + 0.0005, MARGIN_M + TIGHT_EXTRA_M)),
                "tight",
            ):
                return False
        near = int(rng.integers(1, 3))
    else:
        near = int(rng.integers(3, 6)) if g.cls == "easy" else int(rng.integers(1, 3))
    for _ in range(near):
        b.place_near(rng, str(rng.choice(kinds)), float(rng.uniform(0.025, 0.09)), "near")
    if len(g.obstacles) < 3:
        return False
    return _verified(g)


def _stow(rng, g: Generated, b: Builder) -> None:
    """A stowed start (and ``end: start``), chosen before the obstacles: the first coil (turned by one of 0,
    +/-20, +/-40 deg, in random order) clear of the arm's own links by the margin + 12 mm, with straight joint
    motions to the first node and from the last node clear by the margin + 5 mm; every obstacle then keeps
    them so."""
    own = MotionChecker(
        g.chain, CollisionScene(EnvironmentSpec(), g.link_radius_m), MARGIN_M + MOTION_EXTRA_M
    )
    for turn in rng.permutation([0.0, 20.0, -20.0, 40.0, -40.0]):
        q = stowed(g.chain, float(turn))
        if own.clearance(q)[0] < MARGIN_M + NODE_EXTRA_M:
            continue
        path = np.array([q, g.q_known_rad[0], g.q_known_rad[-1], q])
        motions = [segment_samples(path[0], path[1]), segment_samples(path[2], path[3])]
        pts = forward_kinematics(g.chain, np.concatenate(motions)).p_base_points
        if own.clear(np.concatenate(motions)).all():
            g.q_start_rad = q
            b.guard(forward_kinematics(g.chain, q).p_base_points[None], MARGIN_M + NODE_EXTRA_M)
            b.guard(pts, MARGIN_M + MOTION_EXTRA_M)
            return


def known_clearances(g: Generated, scene: CollisionScene) -> tuple[np.ndarray, np.ndarray]:
    """The least clearance (m, environment and self) of each known node solution (N,) and of each straight
    joint motion between consecutive ones (N-1,), dense."""
    checker = MotionChecker(g.chain, scene, MARGIN_M)
    nodes = checker.clearance(g.q_known_rad)
    motions = np.array(
        [checker.least_clearance_m(g.q_known_rad[i : i + 2]) for i in range(len(g.q_known_rad) - 1)]
    )
    return nodes, motions


def start_clearances(g: Generated, scene: CollisionScene) -> tuple[float, float]:
    """The least clearance (m) of the stowed start and of the straight joint motions from it to the first node
    and from the last node back to it (dense); nan without a start."""
    if g.q_start_rad is None:
        return float("nan"), float("nan")
    checker = MotionChecker(g.chain, scene, MARGIN_M)
    q = g.q_start_rad
    motion = min(
        checker.least_clearance_m(np.array([q, g.q_known_rad[0]])),
        checker.least_clearance_m(np.array([g.q_known_rad[-1], q])),
    )
    return float(checker.clearance(q)[0]), motion


def _verified(g: Generated) -> bool:
    scene = CollisionScene(g.environment, g.link_radius_m)
    nodes, motions = known_clearances(g, scene)
    ok = nodes.min() >= MARGIN_M + NODE_EXTRA_M and motions.min() >= MARGIN_M + MOTION_EXTRA_M
    if g.q_start_rad is not None:
        start, motion = start_clearances(g, scene)
        ok = ok and start >= MARGIN_M + NODE_EXTRA_M and motion >= MARGIN_M + MOTION_EXTRA_M
    return bool(ok)


# --------------------------------------------------------------------------------------------------------------
# the mission file


def _pose_fields(pose: Pose) -> dict:
    """origin_m and rpy_deg as the file gives them: full precision (the scene checked is the file's)."""
    return {
        "origin_m": [float(x) for x in pose.origin_m],
        "rpy_deg": [float(x) for x in np.degrees(pose.rpy_rad)],
    }


def mission_dict(g: Generated) -> dict:
    env: dict = {}
    truss = g.environment.truss
    if truss is not None:
        env["truss"] = {
            "bay_size_m": float(truss.bay_size_m),
            "bays": list(truss.bays),
            "strut_radius_m": float(truss.strut_radius_m),
            "diagonals": True,
            **_pose_fields(truss.pose),
        }
    prims = []
    for p in g.environment.primitives:
        entry: dict = {"kind": p.kind, "name": p.name}
        if p.kind == "box":
            entry["size_m"] = [float(x) for x in p.size_m]
        else:
            entry["radius_m"] = float(p.radius_m)
        if p.kind == "cylinder":
            entry["length_m"] = float(p.length_m)
        prims.append(entry | _pose_fields(p.pose))
    if prims:
        env["primitives"] = prims
    env["clearance_margin_m"] = MARGIN_M
    traj: dict = {"kind": "waypoints"}
    if g.q_start_rad is not None:
        traj["start"] = {"joints_deg": [float(x) for x in np.round(np.degrees(g.q_start_rad), 2)]}
        traj["end"] = "start"
    traj["nodes"] = [
        {
            "t_s": 5.0 * i,
            "position_m": [float(x) for x in t.p_base_tip],
            "direction": [float(x) for x in t.k_base_tip],
        }
        for i, t in enumerate(g.targets)
    ]
    return {
        "name": g.name,
        "description": f"Clutter benchmark mission {g.index} ({g.cls}), {g.chain.dof} DOF, "
        f"{len(g.q_known_rad)} nodes",
        "seed": 0,
        "manipulator": {
            "dof": g.chain.dof,
            "link_length_m": g.chain.link_length_m,
            "link_radius_m": g.link_radius_m,
            "joint_limit_deg": JOINT_LIMIT_DEG,
            "max_joint_velocity_deg_s": 10.0,
            "max_joint_acceleration_deg_s2": 20.0,
        },
        "environment": env,
        "optimize": {
            "clearance": True,
            "variables": ["psi", "rho"],
            "method": "differential_evolution",
            "seed": 0,
            "max_evaluations": 2000,
        },
        "trajectory": traj,
        "timing": {"mode": "toppra", "sample_hz": 20},
    }


def mission_text(g: Generated) -> str:
    """The mission file: the YAML a user writes, with comments saying how it was made and what is where."""
    lines = [
        f"# {g.name}: generated by benchmarks/clutter_missions.py (mission {g.index}, class {g.cls}).",
        f"# A {g.chain.dof}-DOF arm ({g.chain.n_ujoints} links of {g.chain.link_length_m} m, radius "
        + f"{g.link_radius_m} m) and {len(g.q_known_rad)} nodes, each the forward kinematics of a known joint",
        f"# solution clear by the margin + {1e3 * NODE_EXTRA_M:g} mm; the straight joint motions between them "
        + f"clear by the margin + {1e3 * MOTION_EXTRA_M:g} mm",
        "# (the known solutions: the .known.json beside this file).",
        "# Obstacles (least clearance to the known node solutions):",
    ]
    for o in g.obstacles:
        names = ", ".join(p.name for p in o.primitives) if o.primitives else "environment.truss"
        lines.append(f"#   {o.kind} ({o.role}): {names}: {1e3 * o.known_clearance_m:.1f} mm")
    lines += [f"# {n}" for n in g.notes]
    if g.q_start_rad is not None:
        lines.append("# Stowed start (the arm coiled behind its base), and back to it at the end.")
    body = yaml.safe_dump(mission_dict(g), sort_keys=False, default_flow_style=None, width=120)
    return "\n".join(lines) + "\n" + body


def known_json(g: Generated) -> str:
    return (
        json.dumps(
            {
                "name": g.name,
                "class": g.cls,
                "index": g.index,
                "q_known_rad": g.q_known_rad.tolist(),
                "q_start_rad": None if g.q_start_rad is None else g.q_start_rad.tolist(),
                "obstacles": [
                    {
                        "kind": o.kind,
                        "role": o.role,
                        "primitives": [p.name for p in o.primitives],
                        "known_clearance_m": o.known_clearance_m,
                    }
                    for o in g.obstacles
                ],
                "notes": g.notes,
            },
            indent=1,
        )
        + "\n"
    )


def write(g: Generated, folder: Path) -> Path:
    """Write the mission file and its known solutions into ``folder``; returns the mission file's path."""
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{g.name}.yaml"
    path.write_text(mission_text(g), encoding="utf-8")
    (folder / f"{g.name}.known.json").write_text(known_json(g), encoding="utf-8")
    return path


def digest(texts: list[str]) -> str:
    """A short digest of mission files' texts: equal digests, equal missions."""
    h = hashlib.sha256()
    for t in texts:
        h.update(t.encode())
    return h.hexdigest()[:12]
