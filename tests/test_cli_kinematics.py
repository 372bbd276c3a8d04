import csv
import json
import subprocess
import sys

import numpy as np
import pytest

from hyperik.cli.main import main
from hyperik.kinematics.chain import Chain, forward_kinematics


def run(capsys, *args):
    code = main(list(args))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_fk_json_keys_and_values(capsys):
    q_deg = np.linspace(-40, 40, 12)
    code, out, _ = run(capsys, "fk", "--dof", "12", "--link-length", "0.1", "--joints-deg", ",".join(map(str, q_deg)),
                       "--json")
    assert code == 0
    data = json.loads(out)
    assert set(data) == {"position", "direction", "joint_positions"}
    pose = forward_kinematics(Chain(12, 0.1), np.radians(q_deg))
    np.testing.assert_allclose(data["position"], pose.p_base_tip, atol=1e-12)
    np.testing.assert_allclose(data["direction"], pose.k_base_tip, atol=1e-12)
    assert len(data["joint_positions"]) == 7  # U1..U6 then T


def test_solve_json_round_trips_through_fk(capsys):
    code, out, _ = run(capsys, "solve", "--dof", "20", "--link-length", "0.15", "--position", "0.75,0.2,0.1",
                       "--direction", "0,0.7071068,0.7071068", "--json")
    assert code == 0
    data = json.loads(out)
    assert {"success", "joints_rad", "joints_deg", "position_error_m", "direction_error_rad", "reason",
            "parameters"} <= set(data)
    assert data["success"] is True and data["reason"] is None
    pose = forward_kinematics(Chain(20, 0.15), np.array(data["joints_rad"]))
    np.testing.assert_allclose(pose.p_base_tip, [0.75, 0.2, 0.1], atol=1e-9)
    np.testing.assert_allclose(data["joints_deg"], np.degrees(data["joints_rad"]))
    assert data["position_error_m"] <= 1e-9


def test_solve_with_psi_and_rho_options(capsys):
    code, out, _ = run(capsys, "solve", "--dof", "20", "--link-length", "0.15", "--position", "0.75,0.2,0.1",
                       "--direction", "0,1,1", "--psi-deg", "10,20,30,40", "--rho", "1.6", "--json")
    assert code == 0
    data = json.loads(out)
    np.testing.assert_allclose(np.degrees(data["parameters"]["psi_rad"][:4]), [10, 20, 30, 40])


def test_unsolvable_target_exits_1_with_a_reason(capsys):
    code, out, _ = run(capsys, "solve", "--dof", "20", "--link-length", "0.15", "--position", "2,0,0",
                       "--direction", "1,0,0", "--json")
    assert code == 1
    data = json.loads(out)
    assert data["success"] is False and data["reason"].startswith("out of reach")


def test_batch_writes_one_row_per_target_in_order(tmp_path, capsys):
    chain = Chain(20, 0.15)
    rng = np.random.default_rng(7)
    pose = forward_kinematics(chain, rng.uniform(-0.7, 0.7, (4, 20)))
    targets = tmp_path / "targets.csv"
    rows = ["x,y,z,kx,ky,kz"] + [",".join(repr(float(v)) for v in [*p, *k]) for p, k in zip(pose.p_base_tip, pose.k_base_tip)]
    rows.append("3,0,0,1,0,0")  # out of reach
    targets.write_text("\n".join(rows) + "\n")
    out = tmp_path / "solutions.csv"
    code, _, err = run(capsys, "solve", "--dof", "20", "--link-length", "0.15", "--targets", str(targets),
                       "--out", str(out))
    assert code == 1 and "4 of 5 targets solved in" in err and "ms per target" in err
    with out.open() as fh:
        table = list(csv.DictReader(fh))
    assert [r["index"] for r in table] == ["0", "1", "2", "3", "4"]
    header = list(table[0])
    assert header == ["index", "success", *[f"q{i}" for i in range(1, 21)], "position_error_m",
                      "direction_error_rad", "reason", "attempts", "batch_time_per_target_s"]
    # the batch is solved in one compiled pass: its time per target is one figure, named for what it is, and
    # the effort of each target is its count of attempts
    assert len({r["batch_time_per_target_s"] for r in table}) == 1
    assert all(int(r["attempts"]) >= 1 for r in table)
    for r, p in zip(table[:4], pose.p_base_tip):
        assert r["success"] == "true"
        q = np.array([float(r[f"q{i}"]) for i in range(1, 21)])
        np.testing.assert_allclose(forward_kinematics(chain, q).p_base_tip, p, atol=1e-9)
    assert table[4]["success"] == "false" and table[4]["reason"].startswith("out of reach")


def test_batch_all_solved_exits_0(tmp_path, capsys):
    targets = tmp_path / "t.csv"
    targets.write_text("x,y,z,kx,ky,kz\n0.75,0.2,0.1,0,1,1\n0.7,0.15,0.1,0,1,0\n")
    code, _, _ = run(capsys, "solve", "--dof", "20", "--link-length", "0.15", "--targets", str(targets),
                     "--out", str(tmp_path / "s.csv"))
    assert code == 0


SOLVE = ["solve", "--dof", "20", "--link-length", "0.15", "--position", "0.75,0.2,0.1", "--direction", "0,1,1"]


@pytest.mark.parametrize(
    "args, needle",
    [
        (["fk", "--dof", "12", "--link-length", "0.1", "--joints-deg", "1,2,3"],
         "--joints-deg: expected 12 joint angles"),
        (["fk", "--dof", "13", "--link-length", "0.1", "--joints-deg", "1"], "--dof: must be even"),
        (["fk", "--dof", "12", "--link-length", "0", "--joints-deg", ",".join(["0"] * 12)],
         "--link-length: must be a positive"),
        (["solve", "--dof", "20", "--link-length", "0.15", "--position", "1,2,x", "--direction", "1,0,0"],
         "--position: not a number"),
        (["solve", "--dof", "20", "--link-length", "0.15", "--position", "1,2,3", "--direction", "0,0,0"],
         "--direction: must be a non-zero"),
        (["solve", "--dof", "20", "--link-length", "0.15", "--position", "1,2", "--direction", "1,0,0"],
         "--position: expected 3"),
        (["solve", "--dof", "20", "--link-length", "0.15", "--targets", "/no/such/file.csv", "--out", "x.csv"],
         "targets file not found"),
        ([*SOLVE, "--rho", "2.5"], "--rho: every value must lie in [sqrt 2, 2]"),
        # the library names its fields (link_length_m, psi, joint_limit); the command line names the options
        (["solve", "--dof", "20", "--link-length", "-0.15", *SOLVE[5:]], "--link-length: must be a positive"),
        (["solve", "--dof", "21", *SOLVE[3:]], "--dof: must be even"),
        ([*SOLVE, "--psi-deg", "0,30,0"], "--psi-deg: expected 1 or 4 values"),
        ([*SOLVE, "--rho", "1.6,1.7"], "--rho: expected 1 or 3 values"),
        ([*SOLVE, "--rho-target", "2.5"], "--rho-target: must lie in [sqrt 2, 2]"),
        ([*SOLVE, "--joint-limit-deg", "200"], "--joint-limit-deg: must lie in (0, 180] deg"),
    ],
)
def test_bad_input_exits_2_with_a_named_problem(capsys, args, needle):
    code, _, err = run(capsys, *args)
    assert code == 2
    assert err.startswith("hyperik: error: ") and needle in err, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize(
    "content, needle",
    [
        ("x,y,z,kx,ky,kz\n0.5,0.1,abc,1,0,0\n", "line 2: z: not a number"),
        ("x,y,z,kx,ky,kz\n0.5,0.1,0.2,1,0\n", "line 2: expected 6 values"),
        ("a,b,c\n1,2,3\n", "expected the header"),
        ("x,y,z,kx,ky,kz\n0.5,0.1,0.2,0,0,0\n", "line 2: direction"),
        ("", "empty"),
    ],
)
def test_malformed_targets_file(tmp_path, capsys, content, needle):
    targets = tmp_path / "t.csv"
    targets.write_text(content)
    out = tmp_path / "s.csv"
    code, _, err = run(capsys, "solve", "--dof", "20", "--link-length", "0.15", "--targets", str(targets),
                       "--out", str(out))
    assert code == 2 and needle in err and str(targets) in err
    assert not out.exists()


def test_console_script_prints_no_traceback_and_debug_does():
    cmd = [sys.executable, "-m", "hyperik", "solve", "--dof", "21", "--link-length", "0.15", "--position", "1,0,0",
           "--direction", "1,0,0"]
    plain = subprocess.run(cmd, check=False, capture_output=True, text=True)
    assert plain.returncode == 2 and "Traceback" not in plain.stderr and "dof" in plain.stderr
    debug = subprocess.run(cmd[:3] + ["--debug"] + cmd[3:], check=False, capture_output=True, text=True)
    assert debug.returncode != 0 and "Traceback" in debug.stderr


def test_missing_option_is_a_usage_error():
    r = subprocess.run([sys.executable, "-m", "hyperik", "solve", "--dof", "20"], check=False, capture_output=True, text=True)
    assert r.returncode == 2 and "link-length" in r.stderr


def test_console_script_ends_at_once_with_its_status_and_whole_output():
    """The console script ends its process as soon as the command returns (skipping the interpreter's tear-down),
    with the command's exit status and every line it printed to a pipe, unbuffered or not."""
    joints = ",".join(["10"] * 20)
    cmd = [sys.executable, "-m", "hyperik", "fk", "--dof", "20", "--link-length", "0.15", "--joints-deg", joints,
           "--json"]
    ok = subprocess.run(cmd, check=False, capture_output=True, text=True)
    assert ok.returncode == 0, ok.stderr
    assert len(json.loads(ok.stdout)["joint_positions"]) == 11
    bad = subprocess.run(cmd[:4] + ["21"] + cmd[5:], check=False, capture_output=True, text=True)
    assert bad.returncode == 2 and "dof" in bad.stderr and not bad.stdout
