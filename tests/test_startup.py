"""Start-up that costs what the command uses (issue 20): the command line and its help import none of the heavy
libraries, a plan imports each only where it uses it.  Each check runs in a fresh interpreter and reads its
``sys.modules``."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
MISSIONS = ROOT / "missions"
HEAVY = ("numba", "matplotlib", "ompl", "trimesh", "scipy.optimize", "toppra", "fcl", "scipy.stats")

PROBE = """
import json, sys
{code}
print(json.dumps(sorted(m for m in {heavy!r} if m in sys.modules)))
"""


def imported(code: str) -> list[str]:
    """The heavy modules a fresh interpreter holds after running ``code``."""
    out = subprocess.run([sys.executable, "-c", PROBE.format(code=code, heavy=HEAVY)], capture_output=True,
                         text=True, cwd=ROOT, timeout=600, check=False)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_importing_the_command_line_imports_no_heavy_library():
    assert imported("import hyperik.cli.main") == []


@pytest.mark.parametrize("command", ["", "plan", "solve", "sweep", "report", "export-urdf", "fk", "validate"])
def test_the_help_imports_no_heavy_library(command):
    args = [command, "--help"] if command else ["--help"]
    code = (f"from hyperik.cli.main import main\nimport contextlib, io\n"
            f"with contextlib.redirect_stdout(io.StringIO()):\n    assert main({args!r}) == 0")
    assert imported(code) == []


def test_timing_a_path_imports_toppra_without_matplotlib():
    code = ("import numpy as np\nfrom hyperik.planning.timing import time_parameterize\n"
            "time_parameterize(np.array([[0.0, 0.0], [1.0, 0.5]]), 1.0, 2.0)")
    assert imported(code) == ["scipy.optimize", "toppra"]  # (scipy.interpolate imports scipy.optimize)


def test_a_plan_in_free_space_without_report_imports_neither_ompl_nor_trimesh_nor_matplotlib(tmp_path):
    code = (f"from hyperik.cli.main import main\n"
            f"assert main(['plan', {str(MISSIONS / 'circle_12dof.yaml')!r}, '--out', {str(tmp_path / 'c')!r}, "
            f"'--no-report', '--quiet']) == 0")
    assert imported(code) == ["numba", "scipy.optimize"]  # a schedule: no toppra either


@pytest.mark.parametrize("given", [None, "3"])
def test_the_console_script_runs_one_blas_thread_unless_the_user_chose(given):
    """The console script sets OPENBLAS_NUM_THREADS (and OMP's, MKL's) to 1 before numpy loads, where the user
    set none: hyperik's matrices are small and OpenBLAS's idle threads spin beside the forked planners."""
    import os

    from hyperik.threads import BLAS_THREAD_VARIABLES

    env = {k: v for k, v in os.environ.items() if k not in BLAS_THREAD_VARIABLES}
    if given is not None:
        env["OPENBLAS_NUM_THREADS"] = given
    code = ("import os, sys\nimport hyperik.cli.main as cli\nassert 'numpy' not in sys.modules\n"
            "cli.main = lambda argv=None: print(os.environ['OPENBLAS_NUM_THREADS'], os.environ['OMP_NUM_THREADS'],"
            " 'numpy' in sys.modules) or 0\ncli.run()")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, env=env, timeout=600,
                         check=False)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == [given or "1", "1", "False"]
