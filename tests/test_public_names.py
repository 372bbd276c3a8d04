"""Every public name the package offers exists, and every name a docstring points to is there."""

from __future__ import annotations

import importlib
import pkgutil
import re
import types
from pathlib import Path

import pytest

import hyperik

PACKAGE = Path(hyperik.__file__).parent
MODULES = sorted(m.name for m in pkgutil.walk_packages([str(PACKAGE)], "hyperik.") if not m.name.startswith("hyperik._"))
# :func:`hyperik.a.b.name`, :class:`...`, :mod:`...`, :meth:`...`, :data:`...`: dotted names from the package
REFERENCE = re.compile(r":(?:func|class|mod|meth|data|attr):`~?(hyperik(?:\.\w+)+)`")


@pytest.mark.parametrize("module", MODULES)
def test_every_name_in_all_is_there_and_no_module_in_its_place(module):
    mod = importlib.import_module(module)
    for name in getattr(mod, "__all__", ()):
        value = getattr(mod, name)  # AttributeError where __all__ names what the module lacks
        assert not isinstance(value, types.ModuleType), f"{module}.{name} is a module, not what __all__ promises"


def _resolves(dotted: str) -> bool:
    parts = dotted.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:cut]))
        except ModuleNotFoundError:
            continue
        for attr in parts[cut:]:
            if not hasattr(obj, attr):
                return False
            obj = getattr(obj, attr)
        return True
    return False


def test_every_dotted_name_in_a_docstring_exists():
    missing = []
    for path in sorted(PACKAGE.rglob("*.py")):
        for line_no, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            for dotted in REFERENCE.findall(line):
                if not _resolves(dotted):
                    missing.append(f"{path.relative_to(PACKAGE.parent)}:{line_no}: {dotted}")
    assert not missing, "\n".join(missing)
