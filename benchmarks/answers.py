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

from hyperik.kinematics import IKParameters, Target, solve, solve_batch, solve_with, warm_parameters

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


def _diff(a, b, worst: list[float]) -> bool:
    """Whether ``a`` and ``b`` (the records of one answer, or parts of them) agree: floats within 1e-12 (the
    largest difference kept in ``worst``), the rest equal; keys the earlier run did not write are new fields."""
    if isinstance(a, dict) and isinstance(b, dict):
        return all([_diff(a[key], b.get(key), worst) for key in a])  # noqa: C419 (every difference measured)
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        return all([_diff(x, y, worst) for x, y in zip(a, b)])  # noqa: C419
    if isinstance(a, float) and isinstance(b, float):
        worst[0] = max(worst[0], abs(a - b))
        return abs(a - b) <= 1e-12
    return a == b


def compare(before: dict, after: dict) -> int:
    """Print how the answers of ``after`` differ from those of ``before``; 0 where none differs beyond
    1e-12 (a failure's reason compared, not its parameters, which a failure no longer reports)."""
    same_worst = 0.0
    same_bits = total = 0
    kinds: dict[str, list[str]] = {}
    for dof, rows in before.items():
        for i, (x, y) in enumerate(zip(rows, after[dof])):
            for mode in x:
                total += 1
                a, b = x[mode], y[mode]
                if not a["success"]:
                    a, b = {**a, "parameters": None}, {**b, "parameters": None}
                if a["success"] != b["success"]:
                    kind = "solved now" if b["success"] else "no longer solved"
                elif not a["success"]:
                    kind = "same failure" if a["reason"] == b["reason"] else "other failure reason"
                else:
                    this = [0.0]
                    kind = "same answer" if _diff(a, b, this) else "solved, another answer"
                    if kind == "same answer":
                        same_worst = max(same_worst, this[0])
                same_bits += kind in ("same answer", "same failure") and _bits(a, b)
                kinds.setdefault(kind, []).append(f"{dof}/{i}/{mode}")
    print(f"{total} answers: {same_bits} bit for bit the same; the largest difference of a float in the same "
          f"answers: {same_worst:.3g}")
    for kind, where in sorted(kinds.items()):
        shown = ", ".join(where[:12]) + (" ..." if len(where) > 12 else "")
        print(f"  {kind}: {len(where)}" + ("" if kind in ("same answer", "same failure") else f" ({shown})"))
    return 0 if set(kinds) <= {"same answer", "same failure"} else 1


def _bits(a, b) -> bool:
    if isinstance(a, dict) and isinstance(b, dict):
        return all(_bits(a[key], b.get(key)) for key in a)
    return a == b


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
