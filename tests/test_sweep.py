"""hyperik sweep: dotted keys, values, validation before running, the resumable record, the local pool
(including a worker that dies) and the same sweep through a Dask cluster."""

from __future__ import annotations

import copy
import csv
import json
import os
import shutil
import sys
from pathlib import Path

import pytest
import yaml

from hyperik.cli.main import main
from hyperik.errors import InvalidInputError
from hyperik.sweep import load_sweep, parse_set, run_sweep
from hyperik.sweep.record import METRICS, STATUS_ERROR, STATUS_SUCCEEDED, record_path, started_path
from hyperik.sweep.run import CaseTask, run_case
from hyperik.sweep.spec import Axis, Sweep, parse_key, parse_values, set_key

ROOT = Path(__file__).resolve().parents[1]
CIRCLE = ROOT / "missions" / "circle_12dof.yaml"
TRUSS = ROOT / "missions" / "truss_20dof.yaml"
SETS = ["ik.rho_default=1.6,1.7", "manipulator.link_radius_m=0.02:0.03:3"]
COLUMNS = ["case", "ik.rho_default", "manipulator.link_radius_m", "success", "reason", *METRICS]


def _circle() -> dict:
    return yaml.safe_load(CIRCLE.read_text(encoding="utf-8"))


def _csv(path: Path) -> list[dict]:
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def _mtimes(folder: Path) -> dict[str, int]:
    return {p.name: p.stat().st_mtime_ns for p in sorted((folder / "records").glob("*.json"))}


@pytest.fixture(scope="module")
def local_sweep(tmp_path_factory) -> Path:
    """The 6-case circle sweep on 2 local workers (each case without its plots, to keep the tests short)."""
    out = tmp_path_factory.mktemp("sweep") / "circle"
    code = main(["sweep", str(CIRCLE), "--set", SETS[0], "--set", SETS[1], "--out", str(out),
                 "--workers", "2", "--no-report", "--quiet"])
    assert code == 0
    return out


# ------------------------------------------------------------------------------------------ keys and values


def test_dotted_keys_reach_mappings_and_list_items():
    assert parse_key("trajectory.nodes[2].position_m") == ("trajectory", "nodes", 2, "position_m")
    assert parse_key("a[0][1].b") == ("a", 0, 1, "b")
    truss = yaml.safe_load(TRUSS.read_text(encoding="utf-8"))
    set_key(truss, parse_key("trajectory.nodes[2].position_m"), [0.6, 0.3, 0.1])
    set_key(truss, parse_key("environment.truss.bays[0]"), 3)
    assert truss["trajectory"]["nodes"][2]["position_m"] == [0.6, 0.3, 0.1]
    assert truss["trajectory"]["nodes"][1]["position_m"] == [0.70, 0.15, 0.10]
    assert truss["environment"]["truss"]["bays"] == [3, 1, 1]
    with pytest.raises(InvalidInputError, match=r"index 4 is out of range, trajectory.nodes has 4 items"):
        set_key(truss, parse_key("trajectory.nodes[4].t_s"), 1.0)
    for bad in ("ik..rho", "ik.rho-default", "nodes[x]", ""):
        with pytest.raises(InvalidInputError):
            parse_key(bad)


def test_missing_keys_are_added_only_where_the_schema_has_them():
    data = _circle()
    set_key(data, parse_key("environment.truss.bay_size_m"), 0.5)  # no environment in the circle mission
    set_key(data, parse_key("ik.rho_target"), 1.65)
    set_key(data, parse_key("trajectory.max_path_deviation_m"), 0.01)
    assert data["environment"] == {"truss": {"bay_size_m": 0.5}}
    assert data["ik"]["rho_target"] == 1.65 and data["trajectory"]["max_path_deviation_m"] == 0.01
    with pytest.raises(InvalidInputError, match=r"ik.rho_defualt: no key 'rho_defualt' in ik.*'rho_default'"):
        set_key(_circle(), parse_key("ik.rho_defualt"), 1.6)
    # the circle trajectory has no nodes list: the waypoints schema's key does not apply to it
    with pytest.raises(InvalidInputError, match="no key 'nodes' in trajectory"):
        set_key(_circle(), parse_key("trajectory.nodes[0].t_s"), 0.0)
    with pytest.raises(InvalidInputError, match="manipulator.dof is not a mapping"):
        set_key(_circle(), parse_key("manipulator.dof.x"), 1)


def test_value_syntax_lists_semicolons_and_ranges():
    assert parse_values("1.5,1.6,1.7", "k") == (1.5, 1.6, 1.7)
    assert parse_values("[0.6,0.3,0.1],[0.6, 0.3, 0.2]", "k") == ([0.6, 0.3, 0.1], [0.6, 0.3, 0.2])
    assert parse_values("[0.6,0.3,0.1]", "k") == ([0.6, 0.3, 0.1],)
    assert parse_values("[1,2];[3,4];even", "k") == ([1, 2], [3, 4], "even")
    assert parse_values("1.5:1.9:5", "k") == (1.5, 1.6, 1.7, 1.8, 1.9)
    assert parse_values("8:16:5", "k") == (8, 10, 12, 14, 16)
    assert parse_values("0:1:3", "k") == (0.0, 0.5, 1.0)
    assert parse_set("timing.mode=toppra,schedule").values == ("toppra", "schedule")
    assert parse_set("optimize.max_evaluations=1e3").values == (1000.0,)
    with pytest.raises(InvalidInputError, match="count >= 2"):
        parse_values("1:2:1", "k")
    with pytest.raises(InvalidInputError, match="given twice"):
        Axis("ik.rho_default", (1.6, 1.6))
    with pytest.raises(InvalidInputError, match="unbalanced"):
        parse_values("[1,2", "k")
    with pytest.raises(InvalidInputError, match="KEY=VALUES"):
        parse_set("ik.rho_default")


def test_cases_are_the_product_with_stable_readable_ids():
    sweep = load_sweep(CIRCLE, SETS)
    cases = sweep.cases()
    assert [c.values for c in cases] == [(r, w) for r in (1.6, 1.7) for w in (0.02, 0.025, 0.03)]
    assert cases[2].case_id == "c003-ik.rho_default=1.6-manipulator.link_radius_m=0.03"
    assert [c.case_id for c in load_sweep(CIRCLE, SETS).cases()] == [c.case_id for c in cases]
    assert cases[4].data["ik"]["rho_default"] == 1.7
    assert cases[4].data["manipulator"]["link_radius_m"] == 0.025
    assert sweep.mission_data["ik"]["rho_default"] == 1.7  # the base mission is not changed
    listed = load_sweep(TRUSS, ["trajectory.nodes[2].position_m=[0.6,0.3,0.1],[0.62,0.3,0.1]"]).cases()
    assert listed[1].case_id == "c002-trajectory.nodes_2_.position_m=_0.62_0.3_0.1"
    assert listed[1].data["trajectory"]["nodes"][2]["position_m"] == [0.62, 0.3, 0.1]


def test_sweep_file_names_the_mission_relative_to_itself(tmp_path):
    (tmp_path / "m").mkdir()
    shutil.copy(CIRCLE, tmp_path / "m" / "circle.yaml")
    spec = tmp_path / "m" / "sweep.yaml"
    spec.write_text("mission: circle.yaml\nsweep:\n  ik.rho_default: [1.6, 1.7]\n"
                    "  manipulator.link_radius_m: '0.02:0.03:3'\nworkers: 2\nout: there\n", encoding="utf-8")
    sweep = load_sweep(spec, ["seed=0,1"])
    assert sweep.mission_path == (tmp_path / "m" / "circle.yaml").resolve()
    assert sweep.keys == ("ik.rho_default", "manipulator.link_radius_m", "seed")
    assert sweep.case_count == 12 and sweep.workers == 2 and sweep.out_dir == Path("there")
    spec.write_text("mission: circle.yaml\nsweep: {ik.rho_default: [1.6]}\nworker: 2\n", encoding="utf-8")
    with pytest.raises(InvalidInputError, match="unknown key"):
        load_sweep(spec)
    example = load_sweep(ROOT / "missions" / "sweep_truss.yaml")
    assert example.mission_path == TRUSS.resolve() and example.case_count >= 2


# ------------------------------------------------------------------------------------- validation first


def test_an_invalid_case_exits_2_and_nothing_runs(tmp_path, capsys):
    out = tmp_path / "bad"
    code = main(["sweep", str(CIRCLE), "--set", "ik.rho_default=1.6,2.5", "--set", "seed=0,1",
                 "--out", str(out), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2
    assert "2 of 4 sweep cases are not valid missions; nothing was run" in err
    assert "case c003-ik.rho_default=2.5-seed=0 (ik.rho_default=2.5, seed=0): ik.rho_default: must lie" in err
    assert "c004-ik.rho_default=2.5-seed=1" in err and "c001" not in err
    assert not out.exists()


def test_a_key_that_is_not_in_the_mission_exits_2(tmp_path, capsys):
    out = tmp_path / "bad"
    assert main(["sweep", str(CIRCLE), "--set", "ik.rho_dflt=1.6", "--out", str(out)]) == 2
    assert "sweep key ik.rho_dflt: no key 'rho_dflt' in ik" in capsys.readouterr().err
    assert not out.exists()


# --------------------------------------------------------------------------------- running and resuming


def test_six_cases_on_two_workers_write_six_rows(local_sweep):
    rows = _csv(local_sweep / "sweep.csv")
    assert list(rows[0]) == COLUMNS
    assert [(float(r["ik.rho_default"]), float(r["manipulator.link_radius_m"])) for r in rows] == [
        (r, w) for r in (1.6, 1.7) for w in (0.02, 0.025, 0.03)]
    assert all(r["success"] == "true" and r["reason"] == "" for r in rows)
    for row in rows:  # the table holds each case's own plan: the swept values reached it
        folder = local_sweep / "cases" / row["case"]
        summary = json.loads((folder / "summary.json").read_text(encoding="utf-8"))
        mission = yaml.safe_load((folder / "mission.yaml").read_text(encoding="utf-8"))
        assert summary["link_radius_m"] == float(row["manipulator.link_radius_m"])
        assert mission["ik"]["rho_default"] == float(row["ik.rho_default"])
        assert float(row["duration_s"]) == summary["duration_s"]
        assert float(row["max_position_error_m"]) == summary["max_position_error_m"]
        assert row["min_clearance_m"] == "" and summary["min_clearance_m"] is None  # free space
    pids = {json.loads(p.read_text())["pid"] for p in (local_sweep / "records").glob("*.json")}
    assert os.getpid() not in pids and 1 <= len(pids) <= 2
    page = (local_sweep / "sweep.html").read_text(encoding="utf-8")
    assert page.count("data:image/png;base64,") == 3 and "http://" not in page and "https://" not in page
    assert {p.name for p in (local_sweep / "plots").iterdir()} == {
        "heatmap.png", "vs_ik.rho_default.png", "vs_manipulator.link_radius_m.png"}


def test_running_again_redoes_nothing(local_sweep, capsys):
    before = _mtimes(local_sweep)
    folders = {p.name: p.stat().st_mtime_ns for p in (local_sweep / "cases").iterdir()}
    assert main(["sweep", str(CIRCLE), "--set", SETS[0], "--set", SETS[1], "--out", str(local_sweep),
                 "--no-report"]) == 0
    assert "(0 run now, 6 done before)" in capsys.readouterr().out
    assert _mtimes(local_sweep) == before and len(before) == 6
    assert {p.name: p.stat().st_mtime_ns for p in (local_sweep / "cases").iterdir()} == folders


def test_report_rebuilds_the_table_plots_and_page(local_sweep, tmp_path):
    out = tmp_path / "copy"
    shutil.copytree(local_sweep, out)
    table = (out / "sweep.csv").read_text(encoding="utf-8")
    for name in ("sweep.csv", "sweep.html", "plots"):
        shutil.rmtree(out / name) if (out / name).is_dir() else (out / name).unlink()
    assert main(["report", str(out)]) == 0
    assert (out / "sweep.csv").read_text(encoding="utf-8") == table
    assert (out / "sweep.html").is_file() and (out / "plots" / "heatmap.png").is_file()


def test_resume_runs_only_the_cases_without_a_finished_record(local_sweep, tmp_path):
    out = tmp_path / "resume"
    shutil.copytree(local_sweep, out)
    cases = load_sweep(CIRCLE, SETS).cases()
    lost, half = cases[1].case_id, cases[4].case_id
    record_path(out, lost).unlink()  # killed after its folder, before its record
    record_path(out, half).unlink()  # killed while writing: a folder without record and a temporary folder
    shutil.rmtree(out / "cases" / half)
    (out / "cases" / f".{half}.x1y2.partial").mkdir()
    (out / "cases" / f".{half}.x1y2.partial" / "nodes.csv").write_text("node,t\n0,", encoding="utf-8")
    before = _mtimes(out)
    result = run_sweep(load_sweep(CIRCLE, SETS), out, workers=2, with_report=False)
    assert sorted(result.ran) == sorted([lost, half]) and len(result.skipped) == 4
    after = _mtimes(out)
    assert {k for k in after if after[k] != before.get(k)} == {f"{lost}.json", f"{half}.json"}
    assert not list((out / "cases").glob(".*")) and (out / "cases" / half / "summary.json").is_file()
    assert [r["success"] for r in _csv(out / "sweep.csv")] == ["true"] * 6


def test_another_sweep_into_the_same_folder_is_refused(local_sweep, capsys):
    before = _mtimes(local_sweep)
    code = main(["sweep", str(CIRCLE), "--set", "ik.rho_default=1.6,1.8", "--set", SETS[1], "--out",
                 str(local_sweep), "--quiet"])
    assert code == 2
    assert "holds another sweep: the values of ik.rho_default differ" in capsys.readouterr().err
    assert main(["sweep", str(CIRCLE), "--set", SETS[0], "--out", str(local_sweep), "--quiet"]) == 2
    assert "it sweeps ik.rho_default, manipulator.link_radius_m, this sweep sets ik.rho_default" in \
        capsys.readouterr().err
    assert _mtimes(local_sweep) == before


def test_a_changed_mission_is_refused_but_not_a_new_comment(tmp_path):
    mission = tmp_path / "circle.yaml"
    shutil.copy(CIRCLE, mission)
    out = tmp_path / "out"
    first = run_sweep(load_sweep(mission, ["seed=0"]), out, workers=1, with_report=False)
    assert len(first.ran) == 1
    mission.write_text("# a new comment\n" + CIRCLE.read_text(encoding="utf-8"), encoding="utf-8")
    assert run_sweep(load_sweep(mission, ["seed=0"]), out, workers=1, with_report=False).ran == ()
    mission.write_text(CIRCLE.read_text(encoding="utf-8").replace("radius_m: 0.15", "radius_m: 0.14"),
                       encoding="utf-8")
    with pytest.raises(InvalidInputError, match=r"holds another sweep: its mission .* differs"):
        run_sweep(load_sweep(mission, ["seed=0"]), out, workers=1, with_report=False)


def _dying_work(task: CaseTask) -> dict:
    """Runs in a worker: its process dies in the middle of case c002 (after the case has started), the first
    time only, or every time when the sweep folder is named "always"."""
    out = Path(task.out_dir)
    once = out / f"died-{task.case_id}"
    if task.case_id.startswith("c002") and (out.name == "always" or not once.exists()):
        started_path(out, task.case_id).parent.mkdir(parents=True, exist_ok=True)
        started_path(out, task.case_id).write_text("{}", encoding="utf-8")
        once.touch()
        os._exit(9)
    return run_case(task)


def test_a_worker_killed_in_a_case_runs_that_case_again(tmp_path):
    sweep = load_sweep(CIRCLE, ["ik.rho_default=1.6,1.65,1.7,1.75"])
    out = tmp_path / "once"
    result = run_sweep(sweep, out, workers=2, with_report=False, work=_dying_work)
    assert (out / f"died-{result.cases[1].case_id}").exists()  # its worker did die
    assert [result.records[c.case_id]["status"] for c in result.cases] == [STATUS_SUCCEEDED] * 4
    assert sorted(result.ran) == sorted(c.case_id for c in result.cases)
    assert not list((out / "cases").glob(".*")) and not list((out / "records").glob("*.started"))
    assert [r["success"] for r in _csv(out / "sweep.csv")] == ["true"] * 4


def test_a_case_that_always_kills_its_worker_is_an_error_and_stops_no_other(tmp_path):
    sweep = load_sweep(CIRCLE, ["ik.rho_default=1.6,1.65,1.7"])
    out = tmp_path / "always"
    result = run_sweep(sweep, out, workers=2, with_report=False, work=_dying_work)
    status = [result.records[c.case_id]["status"] for c in result.cases]
    assert status == [STATUS_SUCCEEDED, STATUS_ERROR, STATUS_SUCCEEDED]
    c002 = result.cases[1].case_id
    assert "worker process died" in result.records[c002]["reason"]
    assert not (out / "cases" / c002).exists() and not list((out / "cases").glob(".*"))
    rows = _csv(out / "sweep.csv")
    assert rows[1]["success"] == "false" and rows[1]["reason"].startswith("error:")
    # a rerun keeps the error; --retry-failed runs that case (alone) again
    assert run_sweep(sweep, out, workers=2, with_report=False).ran == ()
    retried = run_sweep(sweep, out, workers=2, with_report=False, retry_failed=True)
    assert retried.ran == (c002,) and retried.records[c002]["status"] == STATUS_SUCCEEDED


def test_an_exception_in_a_case_becomes_its_record(tmp_path, monkeypatch):
    sweep = load_sweep(CIRCLE, ["ik.rho_default=1.6"])
    case = sweep.cases()[0]
    task = CaseTask(case.case_id, sweep.keys, list(case.values), copy.deepcopy(case.data), str(CIRCLE),
                    str(tmp_path), with_report=False)

    def broken_plan(mission, progress=None):
        raise RuntimeError("solver exploded")

    monkeypatch.setattr("hyperik.planning.plan.plan_mission", broken_plan)
    record = run_case(task)
    assert record["status"] == STATUS_ERROR and record["reason"] == "error: RuntimeError: solver exploded"
    assert json.loads(record_path(tmp_path, case.case_id).read_text(encoding="utf-8")) == record
    assert not (tmp_path / "cases").exists()


def test_a_failed_plan_is_recorded_with_its_reason(tmp_path):
    # joints limited to 5 degrees cannot bend the arm to the circle: valid input, a failed plan
    data = _circle()
    sweep = Sweep(CIRCLE, data, CIRCLE.read_text(encoding="utf-8"),
                  (Axis("manipulator.joint_limit_deg", (90, 5)),))
    result = run_sweep(sweep, tmp_path / "f", workers=1, with_report=False)
    ok, failed = (result.records[c.case_id] for c in result.cases)
    assert ok["success"] is True and failed["success"] is False and failed["reason"]
    assert failed["folder"].endswith(".failed")
    assert (tmp_path / "f" / failed["folder"] / "failure.txt").is_file()
    rows = _csv(tmp_path / "f" / "sweep.csv")
    assert rows[1]["success"] == "false" and rows[1]["reason"] == failed["reason"]


# ------------------------------------------------------------------------------------------------- Dask


def test_dask_cluster_gives_the_same_table_as_local(local_sweep, tmp_path):
    distributed = pytest.importorskip(
        "distributed", reason="Dask distributed is not installed (pip install 'hyperik[dask]')")
    out = tmp_path / "dask"
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        code = main(["sweep", str(CIRCLE), "--set", SETS[0], "--set", SETS[1], "--out", str(out),
                     "--scheduler", cluster.scheduler_address, "--no-report", "--quiet"])
    assert code == 0
    local, remote = _csv(local_sweep / "sweep.csv"), _csv(out / "sweep.csv")
    same = [c for c in COLUMNS if c != "solve_time_s"]  # the only column that is a measurement
    assert [[r[c] for c in same] for r in remote] == [[r[c] for c in same] for r in local]
    pids = {json.loads(p.read_text())["pid"] for p in (out / "records").glob("*.json")}
    assert os.getpid() not in pids
    for row in local:  # the same joint angles, errors and parameters at every node
        a, b = (_csv(folder / "cases" / row["case"] / "nodes.csv") for folder in (local_sweep, out))
        assert [{k: v for k, v in n.items() if k != "solve_time_s"} for n in a] == [
            {k: v for k, v in n.items() if k != "solve_time_s"} for n in b]


def test_without_dask_the_scheduler_option_names_the_extra(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed -> ImportError
    out = tmp_path / "nodask"
    args = ["sweep", str(CIRCLE), "--set", SETS[0], "--out", str(out), "--scheduler", "tcp://127.0.0.1:1"]
    assert main(args) == 2
    assert "pip install 'hyperik[dask]'" in capsys.readouterr().err
    assert not out.exists()


def test_the_plots_label_each_quantity_with_its_own_unit(local_sweep):
    from hyperik.sweep.page import plot_against_key, plot_heatmaps
    from hyperik.sweep.record import read_results

    results = read_results(local_sweep)
    fig = plot_against_key(results, 1)
    panels = {ax.get_title(): ax for ax in fig.axes if ax.get_title()}
    assert panels["max position error at the nodes"].get_ylabel() == "position error (m)"
    assert panels["max position error at the nodes"].get_yscale() == "log"  # errors of 1e-16 m and so
    assert panels["time solving the nodes (IK and clearance search)"].get_ylabel() == "time (s)"
    assert panels["duration of the motion"].get_ylabel() == "duration (s)"
    # no label puts a unit after a column name that carries another ("max_position_error_m (mm)")
    labels = [ax.get_ylabel() for ax in fig.axes] + [ax.get_ylabel() for ax in plot_heatmaps(results).axes]
    assert not [label for label in labels if "_m (" in label or "_s (" in label], labels
    # the swept values are the ticks of the key's axis, written as given
    fig.canvas.draw()
    ticks = [t.get_text() for t in panels["duration of the motion"].get_xticklabels()]
    assert ticks == ["0.02", "0.025", "0.03"]


def test_a_plan_loads_its_kernels_before_timing_its_first_node(monkeypatch):
    """The solve times of a sweep's cases (and of any plan) leave out the kernels' loading in a fresh worker
    process, which is not solving: the plan loads them in a stage of its own before the first node."""
    from hyperik import jit
    from hyperik.mission import load_mission
    from hyperik.planning.nodes import NodeSolver
    from hyperik.planning.plan import plan_mission

    calls = []
    load, solve = NodeSolver.load_kernels, NodeSolver.solve
    import numba

    def loads(self):  # with a compile inside, as in a process that meets an uncached kernel
        calls.append("kernels")
        numba.njit(lambda x: 2.0 * x)(1.0)
        load(self)

    monkeypatch.setattr(NodeSolver, "load_kernels", loads)
    monkeypatch.setattr(NodeSolver, "solve",
                        lambda self, *args, **kwargs: calls.append("node") or solve(self, *args, **kwargs))
    compiled_before = jit.compile_time_s()
    plan = plan_mission(load_mission(CIRCLE))
    assert plan.success and calls[0] == "kernels" and calls[1:] == ["node"] * len(plan.nodes)
    # the plan's compile time is what the process's compile clock counted meanwhile, and kept out of its stages
    assert plan.stage_times_s["kernels_s"] > 0 and plan.compile_s == jit.compile_time_s() - compiled_before > 0


def _readme_sweeps() -> list[list[str]]:
    """The sweep commands of the README's "Sweeps" section, as arguments after ``hyperik``."""
    import shlex

    section = (ROOT / "README.md").read_text(encoding="utf-8").split("\n## Sweeps\n", 1)[1].split("\n## ", 1)[0]
    return [shlex.split(line.split("#", 1)[0])[1:] for line in section.splitlines()
            if line.startswith("    hyperik sweep ")]


def test_each_example_sweep_of_the_readme_has_its_own_default_folder(tmp_path, monkeypatch):
    """Issue 22: run one after the other as the README shows, the second sweep was refused ("holds another
    sweep"), both defaulting to results/sweeps/truss-inspection-20dof."""
    import hyperik.sweep.run as run_module

    commands = _readme_sweeps()
    assert len(commands) == 3
    folders = []

    def ran(sweep, dest, **options):  # the folder the command chose, without planning its cases
        folders.append(dest)
        raise KeyboardInterrupt

    monkeypatch.setattr(run_module, "run_sweep", ran)
    monkeypatch.chdir(ROOT)
    for args in commands:
        assert main([a for a in args if not a.startswith("tcp://") and a != "--scheduler"]) == 130
    assert folders == [Path("results/sweeps/truss-inspection-20dof_link_radius_m"),
                       Path("results/sweeps/sweep_truss"), Path("results/sweeps/circle-12dof_rho_default")]
    # a sweep file's own out: key, and --out, still choose
    sweep_file = tmp_path / "s.yaml"
    sweep_file.write_text(f"mission: {TRUSS}\nsweep:\n  ik.rho_default: [1.6, 1.7]\nout: elsewhere\n")
    assert load_sweep(sweep_file).out_dir == Path("elsewhere")
    assert load_sweep(sweep_file, ["seed=0,1"]).default_out_dir == Path("results/sweeps/s_seed")
    assert load_sweep(TRUSS, ["trajectory.nodes[2].position_m=[0.6,0.3,0.1]", "ik.rho=[1.6,1.6,1.6]"]
                      ).default_out_dir == Path("results/sweeps/truss-inspection-20dof_nodes2.position_m_rho")
