"""The README's figures that come from a benchmark are made from the committed result files
(benchmarks/readme_figures.py), and those files are not left behind the planner: their deterministic figures
are the committed reference outputs' (issue 22).

Tolerances: the README's spans must equal what the script makes, exactly; a deterministic figure of a result
file (a plan's motion, clearance, deviation, base drift) must equal the reference output's to 1e-6 relative
(the plans are the same to about 1e-9 on any machine), or to the digits the summary line prints.  The timing
figures cannot be checked without running the benchmark: they are what its committed run measured, with the
date and the load beside them.
"""

import csv
import importlib.util
import json
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
REFERENCE = ROOT / "results" / "reference"
RESULTS = ROOT / "benchmarks" / "results"


def _script():
    spec = importlib.util.spec_from_file_location("readme_figures", ROOT / "benchmarks" / "readme_figures.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


figures = _script()


def test_the_readme_holds_the_figures_the_result_files_give():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert figures.fill(text) == text, "README.md is out of date: run python benchmarks/readme_figures.py"
    app = (ROOT / "hyperik" / "cli" / "app.py").read_text(encoding="utf-8")
    assert figures.fill_app(app) == app, "hyperik/cli/app.py is out of date: run python benchmarks/readme_figures.py"
    # every figure the script makes is in the README
    assert {m.group(1) for m in figures.SPAN.finditer(text)} == set(figures.figures())


def test_an_unknown_figure_is_an_error_and_a_span_is_rewritten():
    made = {"x": lambda: "42"}
    assert figures.fill("a <!-- fig x -->7<!-- /fig --> b", made) == "a <!-- fig x -->42<!-- /fig --> b"
    with pytest.raises(KeyError, match="no figure named 'y'"):
        figures.fill("<!-- fig y -->1<!-- /fig -->", made)


def _summary_line_figures(line: str) -> dict:
    pattern = (r"(?P<name>\S+): (?P<nodes>\d+) nodes \((?P<inserted>\d+) inserted\), a motion of (?P<motion>[\d.]+) s;"
               r".*; min clearance (?P<clearance>[\d.]+) mm, max tool deviation (?P<deviation>[\d.]+) mm")
    return re.fullmatch(pattern, line).groupdict()


def test_the_main_jobs_figures_are_the_reference_plans():
    """The summary line the README shows was printed by a plan of today's planner: the motion, the nodes, the
    clearance and the deviation are the reference output's, to the digits the line prints."""
    examples = json.loads((RESULTS / "readme_examples.json").read_text())
    reference = json.loads((REFERENCE / "truss-inspection-20dof" / "summary.json").read_text())
    for run in [examples["first_run"], *examples["later_runs"]]:
        got = _summary_line_figures(run["summary_line"])
        assert got == {"name": reference["mission"], "nodes": str(reference["nodes"]),
                       "inserted": str(reference["inserted_nodes"]), "motion": f"{reference['duration_s']:.2f}",
                       "clearance": f"{1e3 * reference['min_clearance_m']:.1f}",
                       "deviation": f"{1e3 * reference['max_path_deviation_m']:.2f}"}, run["summary_line"]
    assert examples["first_run"]["compile_s"] > 10  # the first run did compile (an empty cache)
    assert all(run["compile_s"] == 0 for run in examples["later_runs"])
    plans = examples["in_process"]
    assert plans["truss_plan"]["duration_s"] == pytest.approx(reference["duration_s"], rel=1e-6)


def test_the_free_floating_figures_are_the_reference_plans():
    quiet = json.loads((RESULTS / "quiet_base.json").read_text())
    reference = json.loads((REFERENCE / "truss-inspection-20dof-free" / "summary.json").read_text())
    free = quiet["plans"][0]
    assert free["objective"] == "clearance" and free["success"]
    assert free["max_attitude_deg"] == pytest.approx(reference["free_floating"]["max_base_attitude_drift_deg"],
                                                     rel=1e-6)
    assert free["min_clearance_mm"] == pytest.approx(1e3 * reference["min_clearance_m"], rel=1e-6)
    assert free["duration_s"] == pytest.approx(reference["duration_s"], rel=1e-6)


def test_the_radius_sweep_is_the_readmes_first_sweep_of_todays_mission():
    """The sweep's cases are the truss mission with its radius changed: its radii are the README command's,
    each case planned (the words the script writes say how the clearance goes)."""
    examples = json.loads((RESULTS / "readme_examples.json").read_text())
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert f"    {examples['radius_sweep']}\n" in readme
    with open(RESULTS / "radius_sweep.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [float(r["manipulator.link_radius_m"]) for r in rows] == pytest.approx([0.015, 0.02, 0.025, 0.03, 0.035])
    assert all(r["success"] == "true" for r in rows)
