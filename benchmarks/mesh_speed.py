"""Arm clearance evaluations per second against a mesh, by triangle count, next to python-fcl's and coal's exact
capsule-to-BVH distance for the same arms; the cost of loading each mesh.

The meshes are the truss of missions/truss_20dof.yaml (two 0.5 m bays, 10 mm struts, diagonals) as closed
cylinders and node balls that overlap (:func:`hyperik.clearance.scene.truss_mesh`), tessellated finer and finer
(about 10^3 .. 10^6 triangles), written as STL and read the way a mission reads them.  The arms are the
paper's 20-DOF arm (10 links of 0.15 m, radius 22.5 mm) at random joint vectors (+/-45 deg, fixed seed), based
at the origin, 0.35 m before the truss: about half of them touch it.

- hyperik: ``CollisionScene.clearance_batch`` on batches of ``--batch`` arms (the search's size), with the
  search's cap of 0.03 m (3 margins) and without a cap (every arm's least clearance exact); it includes the
  arm's self clearance, which the others do not.
- python-fcl 0.7 / coal 3.0.3: one capsule-to-BVH distance call per link (OBBRSS for coal), the arm's least.
  coal is optional: ``pip install coal`` (benchmarks/requirements-bench.txt).
- the yardstick: the same truss as analytic capsules (``environment.truss``), the same calls.
- agreement: the largest difference of hyperik's uncapped least clearance from coal's (or fcl's) over the arms
  that coal finds apart (both are exact there; inside, fcl and coal give a different depth).
- load: reading, cleaning and the tree (``hyperik.clearance.meshes.mesh_model``, cold), and the peak of
  memory allocated meanwhile (tracemalloc, numpy's arrays included).

    python benchmarks/mesh_speed.py [--sizes 1e3,1e4,1e5,1e6 --arms 2000 --exact-arms 100 --repeats 7]
"""

from __future__ import annotations

import argparse
import datetime
import itertools
import json
import statistics
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np

from hyperik.clearance import meshes
from hyperik.clearance.collision import CollisionScene
from hyperik.clearance.environment import EnvironmentSpec, MeshSpec
from hyperik.clearance.scene import truss_mesh
from hyperik.kinematics.chain import Chain, forward_kinematics
from hyperik.mission import load_mission

ROOT = Path(__file__).resolve().parent.parent
CAP_M = 0.03
# cylinder sections and ball subdivisions of the truss meshes, by the nearest power of ten of triangles
TESSELLATIONS = {1e3: (8, 0), 1e4: (64, 2), 1e5: (384, 4), 1e6: (6300, 5)}


def arm_points(n: int, seed: int = 0) -> np.ndarray:
    """(n, 11, 3) axis polylines of the 20-DOF arm at random joint vectors."""
    chain = Chain(dof=20, link_length_m=0.15)
    q = np.random.default_rng(seed).uniform(-np.pi / 4, np.pi / 4, size=(n, chain.dof))
    return np.stack([forward_kinematics(chain, qi).p_base_points for qi in q])


def rates(fn, n_arms: int, repeats: int) -> tuple[float, float]:
    """Median and mean arms per second of ``fn()`` (which measures ``n_arms`` arms) over ``repeats`` calls
    after one warm-up call."""
    fn()
    per_s = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        per_s.append(n_arms / (time.perf_counter() - t0))
    return statistics.median(per_s), statistics.fmean(per_s)


def _frame(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(3, 3) rotation whose third column runs along b - a."""
    z = (b - a) / np.linalg.norm(b - a)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def fcl_arms(mesh, arms: np.ndarray, radius_m: float) -> np.ndarray:
    """Least link clearance of each arm by python-fcl, one capsule-to-BVH distance a link."""
    import fcl

    bvh = fcl.BVHModel()
    bvh.beginModel(len(mesh.vertices), len(mesh.faces))
    bvh.addSubModel(np.asarray(mesh.vertices, float), np.asarray(mesh.faces, np.int32))
    bvh.endModel()
    target = fcl.CollisionObject(bvh, fcl.Transform())
    request = fcl.DistanceRequest()
    out = np.empty(len(arms))
    for i, pts in enumerate(arms):
        least = np.inf
        for a, b in itertools.pairwise(pts):
            link = fcl.CollisionObject(fcl.Capsule(radius_m, float(np.linalg.norm(b - a))),
                                       fcl.Transform(_frame(a, b), (a + b) / 2))
            least = min(least, fcl.distance(link, target, request, fcl.DistanceResult()))
        out[i] = least
    return out


def coal_arms(mesh, arms: np.ndarray, radius_m: float) -> np.ndarray:
    """Least link clearance of each arm by coal, one capsule-to-BVH (OBBRSS) distance a link."""
    import coal

    bvh = coal.BVHModelOBBRSS()
    bvh.beginModel(len(mesh.faces), len(mesh.vertices))
    bvh.addVertices(np.asarray(mesh.vertices, float))
    bvh.addTriangles(np.asarray(mesh.faces, np.int64))
    bvh.endModel()
    identity = coal.Transform3s()
    request, result = coal.DistanceRequest(), coal.DistanceResult()
    out = np.empty(len(arms))
    for i, pts in enumerate(arms):
        least = np.inf
        for a, b in itertools.pairwise(pts):
            result.clear()
            capsule = coal.Capsule(radius_m, float(np.linalg.norm(b - a)))
            least = min(least, coal.distance(capsule, coal.Transform3s(_frame(a, b), (a + b) / 2), bvh, identity,
                                             request, result))
        out[i] = least
    return out


def timed(fn, *args) -> tuple[np.ndarray, float]:
    t0 = time.perf_counter()
    out = fn(*args)
    return out, time.perf_counter() - t0


def measure(size: float, arms: np.ndarray, exact_arms: int, batch: int, repeats: int, radius_m: float,
            folder: Path) -> dict:
    sections, subdivisions = TESSELLATIONS[size]
    truss = load_mission(ROOT / "missions" / "truss_20dof.yaml").environment.truss
    path = folder / f"truss_{int(size)}.stl"
    truss_mesh(truss, sections=sections, node_subdivisions=subdivisions).export(path)
    meshes._files.clear()
    meshes._models.clear()
    tracemalloc.start()
    t0 = time.perf_counter()
    model = meshes.mesh_model(MeshSpec(path=path), folder)
    load_s = time.perf_counter() - t0
    peak_mib = tracemalloc.get_traced_memory()[1] / 2**20
    tracemalloc.stop()
    tree_mib = sum(a.nbytes for a in model.tree if isinstance(a, np.ndarray)) / 2**20
    scene = CollisionScene(EnvironmentSpec(meshes=(MeshSpec(path=path),)), radius_m, folder)
    groups = [arms[i : i + batch] for i in range(0, len(arms), batch)]

    def all_arms(cap: float):
        return np.concatenate([scene.clearance_batch(g, cap) for g in groups])

    capped = rates(lambda: all_arms(CAP_M), len(arms), repeats)
    exact = rates(lambda: all_arms(np.inf), len(arms), repeats)
    sample = arms[:exact_arms]
    ours = scene.clearance_batch(sample)
    env_only = np.array([scene.link_clearances(p).min() for p in sample])
    row = {
        "triangles": model.triangles, "file_triangles": model.file_triangles, "closed": model.closed,
        "load_s": load_s, "load_peak_mib": peak_mib, "tree_mib": tree_mib,
        "capped_median": capped[0], "capped_mean": capped[1], "exact_median": exact[0], "exact_mean": exact[1],
        "colliding": float(np.mean(ours < 0)),
    }
    for name, fn in (("fcl", fcl_arms), ("coal", coal_arms)):
        try:
            values, seconds = timed(fn, model.mesh, sample, radius_m)
        except ImportError:
            continue
        apart = values > 1e-6
        row[f"{name}_arms_s"] = len(sample) / seconds
        row[f"{name}_max_diff_m"] = float(np.max(np.abs(env_only[apart] - values[apart]))) if apart.any() else None
    return row


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sizes", default="1e3,1e4,1e5,1e6")
    parser.add_argument("--arms", type=int, default=2000)
    parser.add_argument("--exact-arms", type=int, default=100, help="arms measured by fcl and coal")
    parser.add_argument("--batch", type=int, default=400)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args(argv)
    radius_m = 0.0225
    arms = arm_points(args.arms)
    print(f"{datetime.datetime.now(datetime.UTC):%Y-%m-%d %H:%M} UTC, {args.arms} arms, batches of "
          f"{args.batch}, {args.repeats} repeats; fcl and coal on the first {args.exact_arms} arms")
    print("| triangles | load s | load peak MiB | hyperik cap 30 mm arms/s (median / mean) | hyperik exact arms/s "
          "(median / mean) | python-fcl arms/s | coal arms/s | max diff to coal (apart) | arms colliding |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    truss = load_mission(ROOT / "missions" / "truss_20dof.yaml").environment.truss
    analytic = CollisionScene(EnvironmentSpec(truss=truss), radius_m)
    groups = [arms[i : i + args.batch] for i in range(0, len(arms), args.batch)]
    capped = rates(lambda: [analytic.clearance_batch(g, CAP_M) for g in groups], len(arms), args.repeats)
    exact = rates(lambda: [analytic.clearance_batch(g) for g in groups], len(arms), args.repeats)
    print(f"| analytic truss (30 struts) | - | - | {capped[0]:,.0f} / {capped[1]:,.0f} | {exact[0]:,.0f} / "
          f"{exact[1]:,.0f} | - | - | - | - |", flush=True)
    rows = [{"analytic_capped_median": capped[0], "analytic_capped_mean": capped[1],
             "analytic_exact_median": exact[0], "analytic_exact_mean": exact[1]}]
    with tempfile.TemporaryDirectory() as tmp:
        for size in (float(s) for s in args.sizes.split(",")):
            row = measure(size, arms, args.exact_arms, args.batch, args.repeats, radius_m, Path(tmp))
            rows.append(row)
            fcl_rate = f"{row['fcl_arms_s']:.0f}" if "fcl_arms_s" in row else "-"
            coal_rate = f"{row['coal_arms_s']:.0f}" if "coal_arms_s" in row else "-"
            diff = row.get("coal_max_diff_m", row.get("fcl_max_diff_m"))
            print(f"| {row['triangles']:,} | {row['load_s']:.2f} | {row['load_peak_mib']:.0f} | "
                  f"{row['capped_median']:,.0f} / {row['capped_mean']:,.0f} | "
                  f"{row['exact_median']:,.0f} / {row['exact_mean']:,.0f} | {fcl_rate} | {coal_rate} | "
                  f"{'-' if diff is None else f'{1e3 * diff:.4f} mm'} | {100 * row['colliding']:.0f}% |", flush=True)
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
