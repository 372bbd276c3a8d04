"""The benchmark scripts run with their own folder first on sys.path: none may shadow an installed module."""

import importlib.util
import sys
from pathlib import Path

BENCHMARKS = Path(__file__).resolve().parent.parent / "benchmarks"
# Modules hyperik's dependencies import (numba imports ``coverage`` when it is installed): a benchmark script of
# such a name broke every benchmark that imports hyperik.
KNOWN_TOP_LEVEL = {"coverage", "numba", "numpy", "scipy", "trimesh", "fcl", "toppra", "yaml", "typer", "rich"}


def test_no_benchmark_script_shadows_an_installed_or_known_module():
    saved = list(sys.path)
    try:
        sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != BENCHMARKS]
        for script in BENCHMARKS.glob("*.py"):
            assert script.stem not in KNOWN_TOP_LEVEL, script.name
            spec = importlib.util.find_spec(script.stem)
            assert spec is None or spec.origin is None or Path(spec.origin).parent == BENCHMARKS, script.name
    finally:
        sys.path[:] = saved


def test_the_compiled_backbone_loads_with_the_benchmarks_folder_first(tmp_path):
    import subprocess

    code = (
        f"import sys; sys.path.insert(0, {str(BENCHMARKS)!r}); import numpy as np; "
        "from hyperik.kinematics.backbone import solve_coefficients; "
        "print(solve_coefficients(np.array([0.3, 0.6, 0.1]), 1.0).shape[0])"
    )
    out = subprocess.run([sys.executable, "-c", code], check=False, capture_output=True, text=True, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert int(out.stdout.strip()) >= 1
