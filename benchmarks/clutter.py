"""Clutter: missions among panels, tanks, spheres, antennas and a truss whose nodes have a clear solution by
construction, planned by hyperik and checked independently, beside a plain joint-space optimization node by
node.

The missions (``benchmarks/clutter_missions.py``, fixed seed): 16-40 DOF, 2-4 nodes, classes ``easy``,
``tight``, ``blocked-node`` and ``blocked-segment`` in turn, every node the forward kinematics of a known joint
solution clear by the margin + 12 mm, every straight joint motion between consecutive known solutions clear by
the margin + 5 mm, some with a stowed start and ``end: start``.  Each mission is written as a mission file into
``--out``/missions (with its known solutions beside it), loaded and checked as ``hyperik validate`` does, its
known solutions measured again in the file's scene, then:

- ``hyperik``: :func:`hyperik.planning.plan.plan_mission`, written by :func:`hyperik.planning.output.write_plan`
  (no report) into ``--out``/plans, and every successful plan checked by ``benchmarks/check_plan.py`` (forward
  kinematics by yourdfpy on the exported URDF, limits by finite differences, clearance by trimesh against
  scene.stl and exactly against the primitives);
- ``SLSQP``: the peer of ``benchmarks/clutter_peer.py`` at every node of the mission, alone (scipy's SLSQP from
  random starts, the pose as equality constraints, the least clearance of the same collision model maximized
  up to the same cap, joint limits as bounds, a Gauss-Newton projection onto the pose before it is judged).

Per mission (``--out``/clutter.csv and clutter.json): success, the failure's reason and kind (a node the
search left below the margin, a segment between nodes, the approach or retreat), the time of every node, the
whole planning time, the least clearance, the check's verdict, and the peer's outcome and time at every node.
The table groups them by class.

Run it with hyperik installed (any checkout) and the test extras (yourdfpy):

    python benchmarks/clutter.py                          # 60 missions, one process
    python benchmarks/clutter.py --count 8 --jobs 2 --out /tmp/clutter
    python benchmarks/clutter.py --only 2,3 --no-peer
"""

from __future__ import annotations

import os

# Both solvers run on one thread: with its BLAS threads the peer would take both cores at --jobs 1, and at
# --jobs 2 the workers' BLAS threads would contend for them (its node times tripled).  Set before numpy loads (the
# workers inherit it); an explicit setting in the environment wins.
THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
for _var in THREAD_VARIABLES:
    os.environ.setdefault(_var, "1")

import argparse
import contextlib
import csv
import datetime
import io
import json
import multiprocessing
import platform
import re
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import check_plan
import clutter_missions as cm
import numpy as np
from clutter_peer import STARTS, solve_node_slsqp

from hyperik.kinematics.chain import forward_kinematics
from hyperik.mission import load_mission
from hyperik.planning.nodes import check_configurations, scene_of
from hyperik.planning.output import write_plan
from hyperik.planning.plan import plan_mission

CHECK_EVERY = 5  # rows of a plan measured by the check (and the first, last and least ones)
CHECK_STEP_MM = 5.0
CHECK_TOLERANCE_MM = 1.0
DEFAULT_OUT = Path(tempfile.gettempdir()) / "hyperik-clutter"


def failure_of(plan, scene, margin_m: float) -> tuple[str, str]:
    """What a failed plan came to: its kind (``node blocked``, ``node``, ``segment``, ``transfer``, ``timing``)
    and where (the mission's node or segment, and what blocks it)."""
    if plan.success:
        return "", ""
    reason = plan.reason or ""
    if reason.startswith(("approach", "retreat")):
        return "transfer", reason.split(" ")[0]
    if reason.startswith("node "):
        return "node", reason.split(":")[0]
    blocked = [
        n for n in plan.nodes if n.source_index is not None and n.result.success and n.clearance_m < margin_m
    ]
    if blocked:
        n = min(blocked, key=lambda n: n.clearance_m)
        return "node blocked", f"node {n.source_index}: {scene.worst(n.result.p_base_points)}"
    if reason.startswith("timing"):
        return "timing", ""
    found = re.search(r"between nodes (\d+) and (\d+)", reason)
    if found:
        i = int(found.group(1))
        left = max(n.source_index for n in plan.nodes[: i + 1] if n.source_index is not None)
        return "segment", f"between nodes {left} and {left + 1}"
    return "segment", ""


def run_mission(job: tuple) -> dict:
    """Generate, write, plan, check mission ``index`` and run the peer at its nodes: one record (an ``error``
    record where any step raised: the run goes on)."""
    try:
        return _run_mission(*job)
    except Exception as exc:  # noqa: BLE001 - one mission's error is a result of the run, not its end
        import traceback

        index = job[0]
        return {
            "index": index,
            "name": f"mission {index}",
            "class": cm.CLASSES[index % len(cm.CLASSES)],
            "dof": 0,
            "nodes": 0,
            "success": False,
            "reason": f"error: {exc!r}",
            "failure": "error",
            "failure_at": "",
            "planning_s": float("nan"),
            "node_times_s": [],
            "node_clearance_mm": [],
            "check": "-",
            "check_problems": [],
            "traceback": traceback.format_exc(),
            "peer_found": [],
            "peer_times_s": [],
        }


def _run_mission(index: int, seed: int, out: Path, peer: bool) -> dict:
    t0 = time.perf_counter()
    g = cm.generate(index, seed)
    generate_s = time.perf_counter() - t0
    path = cm.write(g, out / "missions")
    text = path.read_text(encoding="utf-8")
    mission = load_mission(path)
    check_configurations(mission)  # as `hyperik validate` does
    scene = scene_of(mission)
    margin = mission.environment.clearance_margin_m
    known_nodes, known_motions = cm.known_clearances(g, scene)  # in the file's scene
    start_c, start_motion_c = cm.start_clearances(g, scene)
    targets = [n.target for n in mission.nodes]
    pose = forward_kinematics(mission.chain, g.q_known_rad)
    known_error = max(
        float(np.abs(pose.p_base_tip - np.array([t.p_base_tip for t in targets])).max()),
        float(np.abs(pose.k_base_tip - np.array([t.k_base_tip for t in targets])).max()),
    )
    record = {
        "index": index,
        "name": g.name,
        "class": g.cls,
        "dof": mission.chain.dof,
        "nodes": len(mission.nodes),
        "primitives": len(mission.environment.primitives),
        "truss": mission.environment.truss is not None,
        "stowed_start": mission.start_q_rad is not None,
        "obstacles": [f"{o.kind} ({o.role})" for o in g.obstacles],
        "notes": g.notes,
        "known_node_clearance_mm": 1e3 * float(known_nodes.min()),
        "known_motion_clearance_mm": 1e3 * float(known_motions.min()),
        "known_start_clearance_mm": 1e3 * start_c,
        "known_start_motion_clearance_mm": 1e3 * start_motion_c,
        "known_pose_error": known_error,
        "generate_s": generate_s,
    }
    plan = plan_mission(mission)
    written = write_plan(plan, out / "plans" / g.name, text, with_report=False)
    mission_nodes = [n for n in plan.nodes if n.source_index is not None]
    kind, where = failure_of(plan, scene, margin)
    record |= {
        "success": plan.success,
        "reason": plan.reason or "",
        "failure": kind,
        "failure_at": where,
        "planning_s": plan.planning_s,
        "node_times_s": [n.solve_time_s for n in mission_nodes],
        "node_clearance_mm": [1e3 * n.clearance_m for n in mission_nodes],
        "default_clearance_mm": [1e3 * n.default_clearance_m for n in mission_nodes],
        "inserted_nodes": sum(n.inserted for n in plan.nodes),
        "seeds_tried": list(plan.optimizer_seeds_tried),
        "min_clearance_mm": 1e3 * plan.min_clearance_dense_m if plan.success else None,
        "stages_s": plan.stage_times_s,
        "plan_folder": str(written),
    }
    record["check"], record["check_problems"], record["check_log"] = "-", [], ""
    if plan.success:
        log = io.StringIO()
        with contextlib.redirect_stdout(log):
            problems = check_plan.check(written, CHECK_EVERY, CHECK_STEP_MM, CHECK_TOLERANCE_MM)
        record["check"] = "failed" if problems else "passed"
        record["check_problems"], record["check_log"] = problems, log.getvalue()
    if peer:
        cap = mission.search_settings().clearance_cap_m
        runs = [
            solve_node_slsqp(mission.chain, scene, t, margin, cap, [seed, index, k])
            for k, t in enumerate(targets)
        ]
        record |= {
            "peer_found": [r.found for r in runs],
            "peer_times_s": [r.time_s for r in runs],
            "peer_cpu_s": [r.cpu_s for r in runs],
            "peer_clearance_mm": [1e3 * r.clearance_m for r in runs],
            "peer_starts": [r.starts for r in runs],
            "peer_iterations": [r.iterations for r in runs],
            "peer_why": [r.why for r in runs],
        }
    return record


def _stats(values: list[float]) -> str:
    if not values:
        return "- / -"
    return f"{np.median(values):.3g} / {np.mean(values):.3g}"


def table(records: list[dict], peer: bool) -> str:
    """The markdown table: by class and in all."""
    head = (
        "| class | missions | planned | check passed | failures: node blocked / segment / transfer / other | "
        "hyperik nodes clear | hyperik s per node (median / mean) | planning s (median / mean) |"
    )
    rule = "|---|---:|---:|---:|---|---:|---:|---:|"
    if peer:
        head += " SLSQP nodes found | SLSQP s per node (median / mean) |"
        rule += "---:|---:|"
    lines = [head, rule]
    groups = [(c, [r for r in records if r["class"] == c]) for c in cm.CLASSES] + [("all", records)]
    for name, rs in groups:
        if not rs:
            continue
        planned = sum(r["success"] for r in rs)
        passed = sum(r["check"] == "passed" for r in rs)
        kinds = [r["failure"] for r in rs if not r["success"]]
        other = len(kinds) - sum(kinds.count(k) for k in ("node blocked", "segment", "transfer"))
        clear = sum(c >= 1e3 * cm.MARGIN_M for r in rs for c in r["node_clearance_mm"])
        nodes = sum(r["nodes"] for r in rs)
        times = [t for r in rs for t in r["node_times_s"]]
        line = (
            f"| {name} | {len(rs)} | {planned} | {passed} | {kinds.count('node blocked')} / "
            f"{kinds.count('segment')} / {kinds.count('transfer')} / {other} | {clear}/{nodes} | {_stats(times)} | "
            f"{_stats([r['planning_s'] for r in rs])} |"
        )
        if peer:
            found = sum(f for r in rs for f in r["peer_found"])
            line += f" {found}/{nodes} | {_stats([t for r in rs for t in r['peer_times_s']])} |"
        lines.append(line)
    return "\n".join(lines)


def failures(records: list[dict], width: int = 220) -> str:
    """One line a mission not planned or not passing the check: its kind, where, and the reason (cut at
    ``width`` characters; the whole reason is in clutter.json)."""
    lines = []
    for r in records:
        if r["success"] and r["check"] == "passed":
            continue
        what = r["failure"] or f"check {r['check']}"
        reason = r["reason"] if len(r["reason"]) <= width else r["reason"][:width] + " ..."
        lines.append(
            f"- {r['name']} ({r['dof']} DOF, {r['nodes']} nodes): {what} {r['failure_at']}: {reason}"
            + (f"; check: {'; '.join(r['check_problems'][:2])}" if r["check_problems"] else "")
        )
    return "\n".join(lines)


CSV_FIELDS = (
    "index",
    "name",
    "class",
    "dof",
    "nodes",
    "primitives",
    "truss",
    "stowed_start",
    "success",
    "failure",
    "failure_at",
    "reason",
    "planning_s",
    "node_times_s",
    "node_clearance_mm",
    "default_clearance_mm",
    "inserted_nodes",
    "min_clearance_mm",
    "check",
    "known_node_clearance_mm",
    "known_motion_clearance_mm",
    "peer_found",
    "peer_times_s",
    "peer_clearance_mm",
    "peer_starts",
)


def write_results(out: Path, records: list[dict], meta: dict) -> None:
    out.mkdir(parents=True, exist_ok=True)
    (out / "clutter.json").write_text(json.dumps({"run": meta, "missions": records}, indent=1) + "\n")
    with (out / "clutter.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(CSV_FIELDS)
        for r in records:
            row = []
            for k in CSV_FIELDS:
                v = r.get(k, "")
                row.append(
                    " ".join(f"{x:.4g}" if isinstance(x, float) else str(x) for x in v)
                    if isinstance(v, list)
                    else (f"{v:.6g}" if isinstance(v, float) else v)
                )
            w.writerow(row)


def _indices(text: str | None, count: int) -> list[int]:
    if text is None:
        return list(range(count))
    out: list[int] = []
    for part in text.split(","):
        lo, _, hi = part.partition("-")
        out.extend(range(int(lo), int(hi) + 1) if hi else [int(lo)])
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=60, help="missions (default 60)")
    parser.add_argument(
        "--seed", type=int, default=cm.GENERATOR_SEED, help=f"generator seed (default {cm.GENERATOR_SEED})"
    )
    parser.add_argument(
        "--out", type=Path, default=DEFAULT_OUT, help=f"output folder (default {DEFAULT_OUT})"
    )
    parser.add_argument("--jobs", type=int, default=1, help="processes (default 1)")
    parser.add_argument("--only", default=None, help="mission indices, e.g. 2,5,10-12")
    parser.add_argument("--no-peer", action="store_true", help="leave the SLSQP peer out")
    args = parser.parse_args(argv)
    import hyperik

    root = Path(hyperik.__file__).resolve().parent
    commit = (
        subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, cwd=root, check=False
        ).stdout.strip()
        or "unknown"
    )
    indices = _indices(args.only, args.count)
    meta = {
        "date_utc": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "hyperik": str(root),
        "commit": commit,
        "version": hyperik.__version__,
        "seed": args.seed,
        "indices": indices,
        "jobs": args.jobs,
        "peer": not args.no_peer,
        "peer_starts": STARTS,
        "load_at_start": os.getloadavg(),
        "threads": {var: os.environ.get(var) for var in THREAD_VARIABLES},
        "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores",
    }
    print(
        f"{len(indices)} missions (seed {args.seed}), hyperik {hyperik.__version__} at {commit} ({root}), "
        f"{args.jobs} process(es), load {os.getloadavg()[0]:.2f}, "
        + ", ".join(f"{k}={v}" for k, v in meta["threads"].items()) + f"; writing into {args.out}",
        flush=True,
    )
    jobs = [(i, args.seed, args.out, not args.no_peer) for i in indices]
    records: list[dict] = []
    t0 = time.perf_counter()

    def report(r: dict) -> None:
        records.append(r)
        write_results(args.out, sorted(records, key=lambda r: r["index"]), meta)  # so far: a run cut short keeps them
        peer = ""
        if "peer_found" in r:
            peer = f"; SLSQP {sum(r['peer_found'])}/{r['nodes']} nodes, {sum(r['peer_times_s']):.1f} s"
        print(
            f"[{len(records)}/{len(jobs)}] {r['name']}: {'planned' if r['success'] else 'FAILED'} in "
            f"{r['planning_s']:.1f} s (nodes {', '.join(f'{t:.2f}' for t in r['node_times_s'])} s), "
            f"check {r['check']}{peer}"
            + ("" if r["success"] else f"; {r['failure']} {r['failure_at']}: {r['reason']}"),
            flush=True,
        )

    if args.jobs > 1:
        with ProcessPoolExecutor(args.jobs, mp_context=multiprocessing.get_context("spawn")) as pool:
            for future in as_completed([pool.submit(run_mission, j) for j in jobs]):
                report(future.result())
    else:
        for j in jobs:
            report(run_mission(j))
    records.sort(key=lambda r: r["index"])
    texts = [
        p.read_text() for r in records if (p := Path(args.out, "missions", f"{r['name']}.yaml")).exists()
    ]
    meta |= {
        "wall_s": time.perf_counter() - t0,
        "load_at_end": os.getloadavg(),
        "missions_digest": cm.digest(texts),
    }
    write_results(args.out, records, meta)
    print(
        f"\nhyperik at {commit}, {meta['date_utc']}, load {meta['load_at_start'][0]:.2f} at the start and "
        f"{meta['load_at_end'][0]:.2f} at the end, {meta['wall_s'] / 60:.1f} min; missions digest "
        f"{meta['missions_digest']}\n"
    )
    print(table(records, not args.no_peer))
    text = failures(records)
    if text:
        print("\nNot planned or not passing the check:\n" + text)
    print(f"\nPer mission: {args.out / 'clutter.csv'}, {args.out / 'clutter.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
