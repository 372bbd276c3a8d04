"""An independent check of a planned trajectory, from the plan's folder alone and without hyperik's kinematics
or clearance code:

- forward kinematics of the arm's URDF (``hyperik export-urdf`` of the folder's mission.yaml, read by yourdfpy,
  its joints' origins and axes multiplied out here): the
  tool's position and direction on every row against trajectory.csv's ``ee_*`` columns, and at the mission's
  nodes against nodes.csv's targets (1e-9 m, 1e-9 rad);
- the joint limits on every row, and the velocity and acceleration limits by finite differences of the rows
  (a divided difference is an average of the derivative it estimates, so it may not exceed the limit);
- the clearance against ``scene.stl`` with trimesh (points every ``--step-mm`` along every link, their
  distance to the mesh less the link radius; the mesh's parts, each closed, measured where their bounding
  boxes are nearer than the least distance found so far) and to the mission's primitives (boxes, spheres,
  cylinders from mission.yaml, measured exactly: their facets in the STL lie inside them), and between
  non-adjacent links (the same points), on every ``--every``-th row, the first and last rows of each phase and
  the row of least ``clearance_m``: at least the margin less ``--mesh-tolerance-mm`` (the STL's facets lie
  inside the round struts), and within that tolerance of ``clearance_m``;
- the first row equals ``trajectory.start`` and the last row ``trajectory.end`` where the mission gives them.

Run with the test environment (yourdfpy):

    python benchmarks/check_plan.py results/truss-inspection-20dof
"""

from __future__ import annotations

import argparse
import csv
import itertools
import json
import sys
import tempfile
from pathlib import Path

import numpy as np
import trimesh
import yaml
import yourdfpy
from scipy.spatial.transform import Rotation

TOL_M = 1e-9
TOL_RAD = 1e-9


def read_trajectory(path: Path) -> tuple[list[str], np.ndarray, list[str]]:
    rows = list(csv.reader(path.read_text().splitlines()))
    header = rows[0]
    numeric = [j for j, h in enumerate(header) if h != "phase"]
    data = np.array([[float(r[j]) for j in numeric] for r in rows[1:]])
    phase = [r[header.index("phase")] for r in rows[1:]] if "phase" in header else ["mission"] * len(data)
    return [header[j] for j in numeric], data, phase


def urdf_chain(robot) -> list:
    """The URDF's joints from its base to the tool link, in order (yourdfpy's parsed model)."""
    by_child = {j.child: j for j in robot.robot.joints}
    chain, link = [], "tool"
    while link != robot.base_link:
        chain.append(by_child[link])
        link = chain[-1].parent
    return chain[::-1]


def _axis_rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """(4, 4) rotation by ``angle`` (rad) about the unit ``axis`` (Rodrigues)."""
    x, y, z = axis / np.linalg.norm(axis)
    c, s, v = np.cos(angle), np.sin(angle), 1.0 - np.cos(angle)
    T = np.eye(4)
    T[:3, :3] = [[c + x * x * v, x * y * v - z * s, x * z * v + y * s],
                 [y * x * v + z * s, c + y * y * v, y * z * v - x * s],
                 [z * x * v - y * s, z * y * v + x * s, c + z * z * v]]
    return T


def link_frames(chain: list, q: np.ndarray) -> dict[str, np.ndarray]:
    """(4, 4) every link's frame in the base frame for the joint values ``q`` (rad, in the joints' names'
    order q1..qn): the URDF's own product, each joint's origin then its rotation about its axis.  (Not
    yourdfpy's scene graph, which caches transforms: it gave a tool direction 6.1e-9 rad off this product, taken
    in long double, on one row of a 32-DOF retreat, where hyperik's columns agreed with it to 1e-16.)"""
    T, frames = np.eye(4), {}
    for joint in chain:
        T = T @ joint.origin
        if joint.type in ("revolute", "continuous"):
            T = T @ _axis_rotation(np.asarray(joint.axis, dtype=float), float(q[int(joint.name[1:]) - 1]))
        frames[joint.child] = T
    return frames


def link_points(frames: dict[str, np.ndarray], dof: int) -> np.ndarray:
    """(M+1, 3) the U-joints and the tool point of an arm's link frames (:func:`link_frames`)."""
    names = [f"link{2 * i + 1}" for i in range(dof // 2)] + ["tool"]
    return np.array([frames[name][:3, 3] for name in names])


def along(points: np.ndarray, step_m: float) -> list[np.ndarray]:
    """Points every ``step_m`` along each link (both ends included)."""
    out = []
    for a, b in itertools.pairwise(points):
        k = max(2, int(np.ceil(np.linalg.norm(b - a) / step_m)) + 1)
        out.append(a + np.linspace(0, 1, k)[:, None] * (b - a))
    return out


def self_clearance(samples: list[np.ndarray], radius_m: float) -> float:
    best = np.inf
    for i in range(len(samples)):
        for j in range(i + 2, len(samples)):
            d = np.linalg.norm(samples[i][:, None] - samples[j][None], axis=2).min()
            best = min(best, d - 2 * radius_m)
    return best


def _box_distance(p: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Signed distance (P,) of points (P, 3) to the box |x_i| <= half_i, negative inside."""
    q = np.abs(p) - half
    return np.linalg.norm(np.maximum(q, 0.0), axis=1) + np.minimum(q.max(axis=1), 0.0)


class Primitives:
    """The boxes, spheres and cylinders of a mission's ``environment.primitives``, measured exactly: the signed
    distance (m) of points to the nearest solid.  Poses as the mission file gives them: ``origin_m`` and
    ``rpy_deg`` (roll, pitch, yaw: R = Rz(yaw) Ry(pitch) Rx(roll)); a cylinder along its local z, centred."""

    def __init__(self, entries: list[dict]) -> None:
        self.items = []
        for e in entries:
            R = Rotation.from_euler("xyz", e.get("rpy_deg", [0.0, 0.0, 0.0]), degrees=True).as_matrix()
            self.items.append((e["kind"], R, np.array(e.get("origin_m", [0.0, 0.0, 0.0]), dtype=float), e))

    def distance(self, points: np.ndarray) -> float:
        best = np.inf
        for kind, R, origin, e in self.items:
            x = (points - origin) @ R  # local coordinates
            if kind == "sphere":
                d = np.linalg.norm(x, axis=1) - e["radius_m"]
            elif kind == "box":
                d = _box_distance(x, np.array(e["size_m"], dtype=float) / 2)
            else:
                q = np.column_stack([np.hypot(x[:, 0], x[:, 1]) - e["radius_m"], np.abs(x[:, 2]) - e["length_m"] / 2])
                d = np.linalg.norm(np.maximum(q, 0.0), axis=1) + np.minimum(q.max(axis=1), 0.0)
            best = min(best, float(d.min()))
        return best


class SceneMesh:
    """``scene.stl`` as its connected parts, each with its bounding box: the least signed distance (m) of a set
    of points to the mesh, measured part by part (trimesh's closest points, inside by its ray test where the part
    is closed) only where a part's box is nearer than the least distance found so far."""

    def __init__(self, mesh: trimesh.Trimesh) -> None:
        self.faces = len(mesh.faces)
        self.parts = mesh.split(only_watertight=False)
        self.low = np.array([p.bounds[0] for p in self.parts])
        self.high = np.array([p.bounds[1] for p in self.parts])

    def distance(self, points: np.ndarray) -> float:
        gap = np.maximum(np.maximum(self.low[None] - points[:, None], points[:, None] - self.high[None]), 0.0)
        bound = np.linalg.norm(gap, axis=2)  # (P, parts): a lower bound of each point's distance to each part
        best = np.inf
        for k in np.argsort(bound.min(axis=0)):
            near = bound[:, k] < best
            if not near.any():
                continue
            part, pts = self.parts[k], points[near]
            _, dist, _ = trimesh.proximity.closest_point(part, pts)
            if part.is_watertight:
                inside = bound[near, k] == 0.0
                if inside.any():
                    dist[inside] = np.where(part.contains(pts[inside]), -dist[inside], dist[inside])
            best = min(best, float(dist.min()))
        return best


def check(plan_dir: Path, every: int, step_mm: float, mesh_tolerance_mm: float) -> list[str]:
    problems: list[str] = []
    summary = json.loads((plan_dir / "summary.json").read_text())
    mission = yaml.safe_load((plan_dir / "mission.yaml").read_text())
    dof, radius = int(summary["dof"]), float(summary["link_radius_m"])
    limit = np.radians(float(mission["manipulator"].get("joint_limit_deg", 90.0)))
    vmax, amax = summary["max_joint_velocity_rad_s"], summary["max_joint_acceleration_rad_s2"]
    header, table, phase = read_trajectory(plan_dir / "trajectory.csv")
    col = {h: j for j, h in enumerate(header)}
    t = table[:, col["t"]]
    q = table[:, [col[f"q{i}"] for i in range(1, dof + 1)]]
    with tempfile.TemporaryDirectory() as tmp:
        urdf = Path(tmp) / "arm.urdf"
        from hyperik.cli.main import main as hyperik_main  # the URDF writer only

        if hyperik_main(["export-urdf", str(plan_dir / "mission.yaml"), "-o", str(urdf)]) != 0:
            raise SystemExit(f"{plan_dir}: mission.yaml does not export to a URDF")
        robot = yourdfpy.URDF.load(str(urdf), load_meshes=False, build_collision_scene_graph=False)
    # forward kinematics on every row
    chain = urdf_chain(robot)
    tips, dirs, points = [], [], []
    for row in q:
        frames = link_frames(chain, row)
        tips.append(frames["tool"][:3, 3])
        dirs.append(frames["tool"][:3, 0])
        points.append(link_points(frames, dof))
    tips, dirs, points = np.array(tips), np.array(dirs), np.array(points)
    ee = table[:, [col[c] for c in ("ee_x", "ee_y", "ee_z")]]
    ek = table[:, [col[c] for c in ("ee_kx", "ee_ky", "ee_kz")]]
    if np.abs(tips - ee).max() > TOL_M or np.abs(dirs - ek).max() > TOL_RAD:
        problems.append(f"the tool columns differ from the URDF's forward kinematics by {np.abs(tips - ee).max():.3g} m, "
                        f"{np.abs(dirs - ek).max():.3g} in direction")
    nodes = list(csv.DictReader((plan_dir / "nodes.csv").read_text().splitlines()))
    for node in nodes:
        i = int(np.argmin(np.abs(t - float(node["t"]))))
        p = np.array([float(node[f"target_{c}"]) for c in "xyz"])
        k = np.array([float(node[f"target_k{c}"]) for c in "xyz"])
        k /= np.linalg.norm(k)
        err_p = np.linalg.norm(tips[i] - p)
        err_k = np.arctan2(np.linalg.norm(np.cross(dirs[i], k)), dirs[i] @ k)
        if err_p > TOL_M or err_k > TOL_RAD:
            problems.append(f"node {node['node']}: the tool misses its target by {err_p:.3g} m, {err_k:.3g} rad")
    # limits
    if np.abs(q).max() > limit + 1e-12:
        problems.append(f"a joint reaches {np.degrees(np.abs(q).max()):.4f} deg beyond the limit")
    dt = np.diff(t)
    v = np.diff(q, axis=0) / dt[:, None]
    a = 2 * np.diff(v, axis=0) / (t[2:] - t[:-2])[:, None]
    v_ratio, a_ratio = np.abs(v).max() / vmax, np.abs(a).max() / amax
    if v_ratio > 1 + 1e-6 or a_ratio > 1 + 1e-6:
        problems.append(f"finite differences exceed the limits: velocity x{v_ratio:.6f}, acceleration x{a_ratio:.6f}")
    # the first and last rows
    traj = mission["trajectory"]
    start = traj.get("start")
    end = start if traj.get("end") == "start" else traj.get("end")
    for name, given, row in (("start", start, q[0]), ("end", end, q[-1])):
        if given is not None and not np.array_equal(row, np.radians(np.array(given["joints_deg"], dtype=float))):
            problems.append(f"the {'first' if name == 'start' else 'last'} row is not trajectory.{name}")
    # clearance against the STL and between links
    margin = summary.get("clearance_margin_m")
    clearance = table[:, col["clearance_m"]]
    scene = plan_dir / "scene.stl"
    worst = np.inf
    primitives = Primitives((mission.get("environment") or {}).get("primitives") or [])
    if scene.exists():
        mesh = SceneMesh(trimesh.load(scene))
        edges = [i for i in range(1, len(phase)) if phase[i] != phase[i - 1]]
        rows = sorted(set(range(0, len(q), every)) | {0, len(q) - 1, int(np.argmin(clearance))}
                      | set(edges) | {i - 1 for i in edges})
        tol = mesh_tolerance_mm / 1e3
        for i in rows:
            samples = along(points[i], step_mm / 1e3)
            flat = np.concatenate(samples)
            env = min(mesh.distance(flat), primitives.distance(flat)) - radius
            c = min(env, self_clearance(samples, radius))
            worst = min(worst, c)
            if margin is not None and c < margin - tol:
                problems.append(f"row {i} ({phase[i]}, t = {t[i]:.3f} s): clearance {1e3 * c:.3f} mm < margin")
            if abs(c - clearance[i]) > tol:
                problems.append(f"row {i}: clearance {1e3 * c:.3f} mm, the plan says {1e3 * clearance[i]:.3f} mm")
        print(f"{plan_dir}: {len(rows)} rows measured against {scene.name} ({mesh.faces} faces) and "
              f"{len(primitives.items)} primitives: least "
              f"clearance {1e3 * worst:.3f} mm (the plan: {1e3 * clearance.min():.3f} mm on its rows)")
    print(f"{plan_dir}: {len(q)} rows, phases {sorted(set(phase), key=phase.index)}; FK agrees to "
          f"{np.abs(tips - ee).max():.2g} m; finite-difference velocity x{v_ratio:.4f}, acceleration x{a_ratio:.4f} "
          f"of the limits")
    return problems


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("plans", nargs="+", type=Path, help="plan folders")
    parser.add_argument("--every", type=int, default=5, help="measure every this many rows (default 5)")
    parser.add_argument("--step-mm", type=float, default=5.0, help="point spacing along a link (default 5 mm)")
    parser.add_argument("--mesh-tolerance-mm", type=float, default=1.0, help="allowed STL error (default 1 mm)")
    args = parser.parse_args(argv)
    failed = False
    for plan_dir in args.plans:
        problems = check(plan_dir, args.every, args.step_mm, args.mesh_tolerance_mm)
        for p in problems:
            print(f"{plan_dir}: FAILED: {p}")
        print(f"{plan_dir}: {'FAILED' if problems else 'passed'}")
        failed |= bool(problems)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
