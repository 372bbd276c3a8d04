"""The truss mission with its truss given as a mesh file of the same struts, and an independent check of a
plan against that mesh.

``make`` writes ``truss.stl`` (closed cylinders of ``--sections`` sides, one per strut, and an icosphere of
``--subdivisions`` at every node, overlapping as a CAD export of the struts would; 384 and 4 give 107,520
triangles) and ``truss_mesh_20dof.yaml``, missions/truss_20dof.yaml with ``environment.mesh`` instead of
``environment.truss`` (the STL in millimetres with ``--unit mm``)::

    python benchmarks/truss_as_mesh.py make OUT_DIR [--sections 384 --subdivisions 4 --unit m]
    hyperik plan OUT_DIR/truss_mesh_20dof.yaml --out PLAN --no-report

``check`` measures the plan's trajectory (trajectory.csv) against the mission's mesh with trimesh alone: points
every ``--step-mm`` along every link of every ``--every``-th row and of the row of least clearance, their
least distance to the triangles (trimesh's closest points) less the link radius, against the plan's
clearance_m of that row (a plan keeps the arm outside, so the distance is unsigned)::

    python benchmarks/truss_as_mesh.py check PLAN OUT_DIR/truss_mesh_20dof.yaml [--every 5 --step-mm 1]
"""

from __future__ import annotations

import argparse
import csv
import itertools
import sys
from pathlib import Path

import numpy as np
import trimesh
import yaml

ROOT = Path(__file__).resolve().parent.parent
MISSION = ROOT / "missions" / "truss_20dof.yaml"
UNIT_SCALE = {"m": 1.0, "mm": 1000.0}  # file units per metre


def make(out_dir: Path, sections: int, subdivisions: int, unit: str) -> Path:
    from hyperik.clearance.scene import truss_mesh
    from hyperik.mission import load_mission

    mission = load_mission(MISSION)
    truss = mission.environment.truss
    mesh = truss_mesh(truss, sections=sections, node_subdivisions=subdivisions)
    mesh.apply_scale(UNIT_SCALE[unit])
    out_dir.mkdir(parents=True, exist_ok=True)
    mesh.export(out_dir / "truss.stl")
    data = yaml.safe_load(MISSION.read_text(encoding="utf-8"))
    data["name"] = "truss-inspection-20dof-mesh"
    data["description"] = f"{data['description']}, the truss as an STL of {len(mesh.faces)} triangles"
    del data["environment"]["truss"]
    data["environment"]["mesh"] = {"path": "truss.stl", "unit": unit}  # the struts are posed in the file
    path = out_dir / "truss_mesh_20dof.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    print(f"{out_dir / 'truss.stl'}: {len(mesh.faces)} triangles ({unit}); mission {path}")
    return path


def check(plan_dir: Path, mission_path: Path, every: int, step_mm: float) -> float:
    from hyperik.kinematics.chain import forward_kinematics
    from hyperik.mission import load_mission

    mission = load_mission(mission_path)
    spec = mission.environment.meshes[0]
    stl = spec.path if spec.path.is_absolute() else mission_path.parent / spec.path
    mesh = trimesh.load(stl, force="mesh")
    mesh.apply_scale(1.0 / UNIT_SCALE[spec.unit])
    mesh.apply_transform(spec.pose.T_base_local)
    with open(plan_dir / "trajectory.csv", newline="", encoding="utf-8") as f:
        table = list(csv.DictReader(f))
    worst_row = min(range(len(table)), key=lambda i: float(table[i]["clearance_m"]))
    rows = [table[i] for i in sorted(set(range(0, len(table), every)) | {worst_row})]
    n = mission.chain.dof
    worst, least_plan, least_check = 0.0, np.inf, np.inf
    tri = mesh.triangles
    lo, hi = tri.min(axis=1), tri.max(axis=1)
    for row in rows:
        q = np.array([float(row[f"q{i}"]) for i in range(1, n + 1)])
        planned = float(row["clearance_m"])
        pts = forward_kinematics(mission.chain, q).p_base_points
        reach = planned + mission.link_radius_m + 0.005  # the triangles that can be nearest lie this close
        least = np.inf
        for a, b in itertools.pairwise(pts):
            near = np.all((hi >= np.minimum(a, b) - reach) & (lo <= np.maximum(a, b) + reach), axis=1)
            if not near.any():
                continue
            k = int(np.ceil(np.linalg.norm(b - a) / (step_mm * 1e-3))) + 1
            for x in a + np.linspace(0.0, 1.0, k)[:, None] * (b - a):
                closest = trimesh.triangles.closest_point(tri[near], np.broadcast_to(x, (int(near.sum()), 3)))
                least = min(least, float(np.linalg.norm(closest - x, axis=1).min()))
        independent = least - mission.link_radius_m
        worst = max(worst, abs(independent - planned))
        least_plan, least_check = min(least_plan, planned), min(least_check, independent)
    print(f"{len(rows)} rows of {plan_dir / 'trajectory.csv'} against {stl} ({len(mesh.faces)} triangles), points "
          f"every {step_mm} mm along every link: least clearance {1e3 * least_check:.3f} mm (plan "
          f"{1e3 * least_plan:.3f} mm), largest difference per row {1e3 * worst:.3f} mm")
    return worst


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    p_make = sub.add_parser("make")
    p_make.add_argument("out_dir", type=Path)
    p_make.add_argument("--sections", type=int, default=384)
    p_make.add_argument("--subdivisions", type=int, default=4)
    p_make.add_argument("--unit", choices=sorted(UNIT_SCALE), default="m")
    p_check = sub.add_parser("check")
    p_check.add_argument("plan_dir", type=Path)
    p_check.add_argument("mission", type=Path)
    p_check.add_argument("--every", type=int, default=5)
    p_check.add_argument("--step-mm", type=float, default=1.0)
    args = parser.parse_args(argv)
    if args.command == "make":
        make(args.out_dir, args.sections, args.subdivisions, args.unit)
        return 0
    return 0 if check(args.plan_dir, args.mission, args.every, args.step_mm) <= 1e-3 else 1


if __name__ == "__main__":
    sys.exit(main())
