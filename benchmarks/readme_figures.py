"""The README's figures that come from a benchmark, written into it from the committed result files.

A figure in README.md is a marked span, ``<!-- fig NAME -->text<!-- /fig -->`` (inline, or around a block), whose
text this script makes from the files in ``benchmarks/results/``:

- ``readme_examples.json`` and ``radius_sweep.csv`` (``python benchmarks/readme_examples.py``): the main job's
  compile and later runs, the summary line it printed, the fixed-base truss plan's CPU time, the radius sweep;
- ``quiet_base.json`` (``python benchmarks/quiet_base.py > benchmarks/results/quiet_base.json``): the
  free-floating plans;
- ``results/reference/truss-inspection-20dof-free/summary.json`` (``bash results/regenerate.sh``): the
  free-floating plan's deterministic figures (the base's turns, the target error, the momentum, the clearance).

The compile time also sets :data:`hyperik.cli.app.FIRST_COMPILE_ABOUT_S`, what the command line says while it
compiles.  Rerun a benchmark, then this script:

    python benchmarks/readme_figures.py           # rewrite README.md and hyperik/cli/app.py
    python benchmarks/readme_figures.py --check   # exit 1 where they differ from what the files give

``tests/test_readme_figures.py`` checks that the README is what this script makes, and that the deterministic
figures (the plan's motion, clearance, drift) are those of the committed reference outputs in
``results/reference/``, so that a benchmark left behind a change of the planner fails the tests.
"""

from __future__ import annotations

import argparse
import csv
import itertools
import json
import re
import sys
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results"
REFERENCE = ROOT / "results" / "reference"
README = ROOT / "README.md"
APP = ROOT / "hyperik" / "cli" / "app.py"
SPAN = re.compile(r"<!-- fig (\w+) -->(.*?)<!-- /fig -->", re.DOTALL)
APP_CONSTANT = re.compile(r"^FIRST_COMPILE_ABOUT_S = \d+", re.MULTILINE)


def _json(name: str) -> dict:
    return json.loads((RESULTS / name).read_text(encoding="utf-8"))


def _radius_rows() -> list[dict]:
    with open(RESULTS / "radius_sweep.csv", newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    return sorted(rows, key=lambda r: float(r["manipulator.link_radius_m"]))


def compile_about_s(examples: dict) -> int:
    """The compile's CPU time (about its wall time on an idle core), to the nearest 5 s."""
    return int(5 * round(examples["compile_cpu_s"] / 5))


def _when(record: dict, load_key: str = "load_average_1_5_15_before") -> str:
    return f"{record['started_utc'][:10]}, load {record[load_key][0]:.1f} on {record['cpus']} cores"


def radius_clearance() -> str:
    """How the least clearance of the radius sweep's plans goes as the arm thickens, in words."""
    rows = _radius_rows()
    if not all(r["success"] == "true" for r in rows):
        failed = [r["manipulator.link_radius_m"] for r in rows if r["success"] != "true"]
        raise ValueError(f"radius sweep: the plans of radii {failed} failed: the README's words need rewriting")
    mm = [1e3 * float(r["min_clearance_m"]) for r in rows]
    if all(b < a for a, b in itertools.pairwise(mm)):
        return f"keeps falling from {mm[0]:.1f} to {mm[-1]:.1f} mm"
    return f"stays between {min(mm):.1f} and {max(mm):.1f} mm"


def radius_default() -> str:
    """How far the arm with the default psi and rho would strike the truss, over the sweep's radii."""
    depth = sorted(-1e3 * float(r["min_clearance_default_m"]) for r in _radius_rows())
    if depth[0] <= 0:
        raise ValueError("radius sweep: the default arm clears the truss at some radius: rewrite the README")
    return f"{depth[0]:.0f} to {depth[-1]:.0f} mm"


def _radius_margin() -> str:
    rows = _radius_rows()
    low = min(float(r["min_clearance_m"]) for r in rows)
    if low < 0.01:
        raise ValueError("radius sweep: a plan below the 10 mm margin: rewrite the README")
    return f"{1e3 * float(rows[0]['manipulator.link_radius_m']):g} to {1e3 * float(rows[-1]['manipulator.link_radius_m']):g} mm"


def _reference(name: str) -> dict:
    """The summary.json of the committed reference output of the example mission ``name``."""
    return json.loads((REFERENCE / name / "summary.json").read_text(encoding="utf-8"))


def free_turns(drift: dict) -> str:
    """How far the free-floating base turns in each phase of the plan, in words."""
    turns = [f"{deg:.1f} deg during the {phase}" for phase, deg in drift["max_base_turn_by_phase_deg"].items()]
    return ", ".join(turns[:-1]) + " and " + turns[-1] if len(turns) > 1 else turns[0]


def figures() -> dict[str, Callable[[], str]]:
    """Every figure the README may mark, by name: how its text is made from the result files."""
    ex, quiet = _json("readme_examples.json"), _json("quiet_base.json")
    free, calm = quiet["plans"][0], quiet["plans"][1]
    fixed = ex["in_process"]["truss_plan"]
    floating = _reference("truss-inspection-20dof-free")
    drift = floating["free_floating"]
    return {
        "compile_about_s": lambda: f"{compile_about_s(ex)}",
        "later_run_s": lambda: f"{ex['later_cpu_s']['median']:.0f}",
        "examples_when": lambda: _when(ex),
        "examples_wall": lambda: (f"{ex['first_run']['wall_s']:.0f} s and {ex['later_wall_s']['median']:.0f} s"),
        "summary_line": lambda: f"\n\n    {ex['median_run']['summary_line']}\n\n",
        "radius_range": _radius_margin,
        "radius_clearance": radius_clearance,
        "radius_default": radius_default,
        "free_cpu_s": lambda: f"{free['plan_cpu_s']:.2f}",
        "fixed_cpu_s": lambda: f"{fixed['cpu_s']:.2f}",
        "free_turns": lambda: free_turns(drift),
        "free_target_error": lambda: f"{drift['max_target_position_error_m']:.1e} m",
        "free_momentum": lambda: f"{drift['max_momentum_ratio']:.1e}",
        "free_clearance_mm": lambda: f"{1e3 * floating['min_clearance_m']:.1f}",
        "free_drift_deg": lambda: f"{free['max_attitude_deg']:.2f}",
        "free_drift_mm": lambda: f"{free['max_position_mm']:.0f}",
        "quiet_drift_deg": lambda: f"{calm['max_attitude_deg']:.2f}",
        "quiet_drift_pct": lambda: f"{calm['max_attitude_change_pct']:+.0f}%",
        "quiet_clearance_mm": lambda: f"{calm['min_clearance_mm']:.1f}",
        "quiet_margin_mm": lambda: f"{calm['margin_mm']:g}",
        "quiet_cpu_s": lambda: f"{calm['plan_cpu_s']:.0f}",
        "quiet_duration_s": lambda: f"{calm['duration_s']:.0f}",
        "free_duration_s": lambda: f"{free['duration_s']:.1f}",
        "quiet_when": lambda: _when(quiet),
    }


def fill(text: str, made: dict[str, Callable[[], str]] | None = None) -> str:
    """``text`` with every marked span's text made anew; an unknown name is an error."""
    made = figures() if made is None else made

    def one(match: re.Match) -> str:
        name = match.group(1)
        if name not in made:
            raise KeyError(f"README.md: no figure named {name!r}; known: {', '.join(sorted(made))}")
        return f"<!-- fig {name} -->{made[name]()}<!-- /fig -->"

    return SPAN.sub(one, text)


def fill_app(text: str) -> str:
    """hyperik/cli/app.py with :data:`FIRST_COMPILE_ABOUT_S` the measured compile."""
    return APP_CONSTANT.sub(f"FIRST_COMPILE_ABOUT_S = {compile_about_s(_json('readme_examples.json'))}", text)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--check", action="store_true", help="only say whether the files are up to date")
    args = ap.parse_args()
    stale = []
    for path, make in ((README, fill), (APP, fill_app)):
        text = path.read_text(encoding="utf-8")
        new = make(text)
        if new != text:
            stale.append(path.relative_to(ROOT))
            if not args.check:
                path.write_text(new, encoding="utf-8")
    if args.check and stale:
        print(f"out of date: {', '.join(map(str, stale))}; run python benchmarks/readme_figures.py", file=sys.stderr)
        return 1
    for path in stale:
        print(f"rewrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
