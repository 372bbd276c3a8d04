"""Coverage of the modified modal IK: the share of reachable targets it solves, and why the rest fail.

Targets: forward kinematics of joint vectors uniform in +/-45 deg (benchmarks/targets.py), arms 1.5 m long
(20 DOF: L = 0.15 m), joint limits +/-90 deg.  Every success is checked again here, independently of the
library's own verification, by forward kinematics (1e-9 m, 1e-9 rad) and the joint limits: a success that fails
this check is a false success.

    python benchmarks/ik_coverage.py --sizes 12,20,40,80 --count 1200 [--seed S] [--json out.json]
"""

from __future__ import annotations

import argparse
import collections
import datetime
import json
import platform
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from targets import bench_chain, random_targets

from hyperik.kinematics import Target, forward_kinematics, solve


def measure(dof: int, count: int, seed: int) -> dict:
    chain = bench_chain(dof)
    targets = random_targets(chain, count, seed=seed)
    # A process's first solve loads the compiled kernels (from the cache, or compiling them): not a target's time.
    t0 = time.perf_counter()
    solve(chain, Target(targets.p_base_tip[0], targets.k_base_tip[0]))
    first_call_s = time.perf_counter() - t0
    failures: collections.Counter[str] = collections.Counter()
    reasons: dict[str, str] = {}
    solved = false_success = polished = 0
    attempts, times = [], []
    for p, k in zip(targets.p_base_tip, targets.k_base_tip):
        t0 = time.perf_counter()
        r = solve(chain, Target(p, k))
        times.append(time.perf_counter() - t0)
        attempts.append(r.attempts)
        if r.success:
            pose = forward_kinematics(chain, r.q_rad)
            pos_err = np.linalg.norm(pose.p_base_tip - p)
            # atan2 of |cross| and dot: arccos of a dot product near 1 cannot resolve 1e-9 rad.
            dir_err = np.arctan2(np.linalg.norm(np.cross(pose.k_base_tip, k)), pose.k_base_tip @ k)
            if pos_err > 1e-9 or dir_err > 1e-9 or np.max(np.abs(r.q_rad)) > chain.joint_limit_rad:
                false_success += 1
            else:
                solved += 1
                polished += r.parameters.method != "modal"
        else:
            failures[r.failure.label] += 1
            reasons.setdefault(r.failure.label, r.reason)
    return {
        "dof": dof,
        "targets": count,
        "solved": solved,
        "coverage": solved / count,
        "false_successes": false_success,
        "failures": dict(failures),
        "example_reasons": reasons,
        "median_attempts": float(np.median(attempts)),
        "polished": polished,
        "first_call_s": first_call_s,
        "median_time_s": float(np.median(times)),
        "mean_time_s": float(np.mean(times)),
        "max_time_s": float(np.max(times)),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", default="12,20,40")
    ap.add_argument("--count", type=int, default=200)
    ap.add_argument("--seed", type=int, default=20170601)
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()
    rows = [measure(int(n), args.count, args.seed) for n in args.sizes.split(",")]
    stamp = datetime.date.today().isoformat()
    print(f"# coverage, {stamp}, {platform.processor() or platform.machine()}, python {platform.python_version()}")
    print("| DOF | targets | solved | of them polished | coverage | false successes | failures | median attempts | "
          "median ms | mean ms | max ms |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        fails = ", ".join(f"{k}: {v}" for k, v in sorted(r["failures"].items())) or "none"
        print(f"| {r['dof']} | {r['targets']} | {r['solved']} | {r['polished']} | {100 * r['coverage']:.2f}% | "
              f"{r['false_successes']} | {fails} | {r['median_attempts']:.0f} | {1e3 * r['median_time_s']:.3f} | "
              f"{1e3 * r['mean_time_s']:.3f} | {1e3 * r['max_time_s']:.2f} |")
    for r in rows:
        for kind, reason in r["example_reasons"].items():
            print(f"- {r['dof']} DOF, {kind}: e.g. {reason}")
    if args.json:
        args.json.write_text(json.dumps({"date": stamp, "rows": rows}, indent=2))


if __name__ == "__main__":
    main()
