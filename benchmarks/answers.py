"""The IK's answers on a fixed set of targets, written to a file and compared with another run's.

A change that is meant to keep the answers (a new layout, a faster kernel) is checked by running this script
before and after it and comparing the two files: every target's success, failure reason, joint angles and
solution parameters.  Targets: 150 per size at 12, 20, 40 and 80 DOF, the forward kinematics of joints uniform
in +/-45 deg (benchmarks/targets.py), and 50 per size from +/-85 deg (harder, so failures and their reasons are
compared too).  Each target is solved four ways: ``solve`` alone; ``solve`` warm-started from the previous
target's answer with its joints as reference (as a plan's nodes are); ``solve_with`` one attempt with
psi 0.4 rad, rho 1.6 L; and all of a size at once by ``solve_batch``.

    python benchmarks/answers.py --out before.json
    python benchmarks/answers.py --out after.json --compare before.json
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from targets import bench_chain, random_targets

from hyperik.kinematics.batch import solve_batch
from hyperik.kinematics.solver import IKParameters, Target, solve, solve_with, warm_parameters

SIZES = (12, 20, 40, 80)
EASY, HARD = 150, 50
FIXED = IKParameters(psi_rad=0.4, rho=1.6)


def record(result) -> dict:
    params = result.parameters.to_dict() if result.parameters is not None else None
    return {
        "success": bool(result.success),
        "q": None if result.q_rad is None else [float(x) for x in result.q_rad],
        "reason": result.reason,
        "parameters": params,
    }


def answers() -> dict:
    out = {}
    for dof in SIZES:
        chain = bench_chain(dof)
        easy = random_targets(chain, EASY)
        hard = random_targets(chain, HARD, seed=7, spread_rad=np.radians(85.0))
        p = np.vstack([easy.p_base_tip, hard.p_base_tip])
        k = np.vstack([easy.k_base_tip, hard.k_base_tip])
        rows = []
        previous = None
        for i in range(p.shape[0]):
            target = Target(p[i], k[i])
            plain = solve(chain, target)
            if previous is not None and previous.success:
                warm = solve(chain, target, q_reference=previous.q_rad,
                             warm=warm_parameters(previous.parameters, IKParameters()))
            else:
                warm = plain
            fixed = solve_with(chain, target, FIXED)
            rows.append({"plain": record(plain), "warm": record(warm), "fixed": record(fixed)})
            previous = plain
        batch = solve_batch(chain, p, k)
        for i, r in enumerate(batch.results):
            rows[i]["batch"] = record(r)
        out[str(dof)] = rows
        solved = sum(r["plain"]["success"] for r in rows)
        print(f"{dof} DOF: {solved}/{len(rows)} solved alone", flush=True)
    return out


def _diff(a, b, path: str, problems: list[str], worst: list[float]) -> None:
    if isinstance(a, dict) and isinstance(b, dict):
        for key in sorted(set(a) | set(b)):
            _diff(a.get(key), b.get(key), f"{path}.{key}", problems, worst)
    elif isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        for i, (x, y) in enumerate(zip(a, b)):
            _diff(x, y, f"{path}[{i}]", problems, worst)
    elif isinstance(a, float) and isinstance(b, float):
        d = abs(a - b)
        worst[0] = max(worst[0], d)
        if d > 1e-12:
            problems.append(f"{path}: {a!r} -> {b!r}")
    elif a != b:
        problems.append(f"{path}: {a!r} -> {b!r}")


def compare(before: dict, after: dict) -> int:
    problems: list[str] = []
    worst = [0.0]
    identical = total = 0
    for dof in before:
        for i, (x, y) in enumerate(zip(before[dof], after[dof])):
            for mode in x:
                total += 1
                identical += x[mode] == y[mode]
                _diff(x[mode], y[mode], f"{dof} DOF target {i} {mode}", problems, worst)
    print(f"{identical}/{total} answers bit for bit the same; largest difference {worst[0]:.3g}")
    for line in problems[:40]:
        print("  " + line)
    if len(problems) > 40:
        print(f"  ... and {len(problems) - 40} more")
    return 1 if problems else 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--compare", type=Path)
    args = parser.parse_args()
    result = answers()
    args.out.write_text(json.dumps(result))
    if args.compare:
        return compare(json.loads(args.compare.read_text()), result)
    return 0


if __name__ == "__main__":
    sys.exit(main())
