"""Names a package offers from its modules, each imported when first used: importing one module of a
subpackage then does not load the rest (the collision model's fcl, the search's scipy)."""

from __future__ import annotations

import importlib
from collections.abc import Callable


def lazy_names(package: str, modules: dict[str, str]) -> tuple[Callable[[str], object], list[str]]:
    """The module ``__getattr__`` and ``__all__`` of ``package`` for ``modules`` (a module of the package ->
    its names, separated by spaces)."""
    where = {name: module for module, names in modules.items() for name in names.split()}

    def __getattr__(name: str) -> object:
        if name in where:
            return getattr(importlib.import_module(f"{package}.{where[name]}"), name)
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    return __getattr__, list(where)
