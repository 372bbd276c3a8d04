"""The 0.1 module names still import, as their new modules, with a DeprecationWarning (hyperik/_moved.py)."""

from __future__ import annotations

import importlib
import subprocess
import sys

import pytest

from hyperik._moved import MOVED


@pytest.mark.parametrize("old", sorted(MOVED))
def test_an_old_module_name_imports_as_its_new_module_with_a_warning(old):
    sys.modules.pop(old, None)
    with pytest.warns(DeprecationWarning, match=f"{old} moved to {MOVED[old]}"):
        module = importlib.import_module(old)
    new = importlib.import_module(MOVED[old])
    assert module is new
    assert new.__spec__.name == MOVED[old]  # the new module keeps its own spec
    sys.modules.pop(old, None)


def test_from_an_old_name_import_a_function_in_a_fresh_interpreter():
    code = ("import warnings; warnings.simplefilter('error', DeprecationWarning)\n"
            "try:\n    from hyperik.chain import Chain\nexcept DeprecationWarning as w:\n    print(w)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert "hyperik.chain moved to hyperik.kinematics.chain" in out
