"""The one place hyperik imports numba: its compiled hot loops are decorated with :func:`njit` from here.

Compiled functions are cached on disk, so only the first run on a machine pays the compilation; a later process
loads the machine code.  Nothing is compiled at import: a function compiles (or loads) on its first call.

numba checks a cached function against its own source file only, yet a kernel inlines the compiled functions
it calls from other modules: after a change to ``odd_joints.py`` the cached first pass of ``first_pass.py``
would still run the old fitting.  So the cache lives in a directory named by a hash of every compiled module's
source (:func:`cache_key`): any change to any of them starts a fresh cache, and the caches of other versions
are removed.  The directory is ``__pycache__/numba-<key>`` inside the package, or
``$XDG_CACHE_HOME/hyperik/numba-<key>`` (default ``~/.cache``) where the package is read-only;
``HYPERIK_CACHE_DIR`` chooses another parent.

Compiling is a one-time cost, not solving: :func:`compile_time_s` counts the seconds this process has spent
compiling (numba's ``numba:compile`` events, a kernel compiled inside another counted once), and
:func:`work_clock` is a clock that stands still meanwhile, so that the solve times it measures leave the compile
out.  :func:`on_first_compile` registers what to do when the process starts compiling for the first time (the
command line says so on the terminal).
"""

from __future__ import annotations

import hashlib
import os
import shutil
import time
from collections.abc import Callable
from pathlib import Path

import numba
from numba.core import event

PACKAGE_DIR = Path(__file__).resolve().parent
MARKER = "from hyperik.jit import njit"


def compiled_modules(package_dir: Path = PACKAGE_DIR) -> list[Path]:
    """The package's modules that define compiled functions (they import :func:`njit`), in every subpackage,
    sorted by path."""
    return sorted(p for p in package_dir.rglob("*.py") if MARKER in p.read_text(encoding="utf-8"))


def cache_key(paths: list[Path]) -> str:
    """16 hex digits of a SHA-256 over the paths (relative to the package) and contents of ``paths`` (and numba's
    version)."""
    digest = hashlib.sha256(numba.__version__.encode())
    for path in paths:
        name = os.path.relpath(path, PACKAGE_DIR).replace(os.sep, "/")
        digest.update(name.encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()[:16]


def _cache_parent() -> Path:
    if os.environ.get("HYPERIK_CACHE_DIR"):
        return Path(os.environ["HYPERIK_CACHE_DIR"])
    in_tree = PACKAGE_DIR / "__pycache__"
    if os.access(in_tree if in_tree.exists() else PACKAGE_DIR, os.W_OK):
        return in_tree
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "hyperik"


def _prepare_cache_dir() -> Path | None:
    """The cache directory of this version of the compiled modules, created, the other versions' removed; None
    where it cannot be created (numba then falls back to its own locations)."""
    parent = _cache_parent()
    cache_dir = parent / f"numba-{cache_key(compiled_modules())}"
    try:
        cache_dir.mkdir(parents=True, exist_ok=True)
    except OSError:
        return None
    for old in parent.glob("numba-*"):
        if old != cache_dir and old.is_dir():
            shutil.rmtree(old, ignore_errors=True)
    return cache_dir


CACHE_DIR = _prepare_cache_dir()


def njit(func):
    """``numba.njit`` with hyperik's settings: cached (in :data:`CACHE_DIR`), no fast-math (results stay
    IEEE-exact), GIL released."""
    previous = numba.config.CACHE_DIR
    # numba places a function's cache where config.CACHE_DIR points when the function is decorated.
    numba.config.CACHE_DIR = str(CACHE_DIR) if CACHE_DIR is not None else previous
    try:
        return numba.njit(cache=True, nogil=True, fastmath=False)(func)
    finally:
        numba.config.CACHE_DIR = previous


class _CompileClock(event.Listener):
    """The seconds spent inside the outermost ``numba:compile`` events of this process (a kernel compiles the
    kernels it calls inside its own compile: those are counted once), and the callbacks of the first one."""

    def __init__(self) -> None:
        self.depth = 0
        self.started_s = 0.0
        self.total_s = 0.0
        self.first_callbacks: list[Callable[[], None]] = []
        self.compiled = False

    def on_start(self, ev) -> None:
        if self.depth == 0:
            self.started_s = time.perf_counter()
            if not self.compiled:
                self.compiled = True
                for callback in self.first_callbacks:
                    callback()
        self.depth += 1

    def on_end(self, ev) -> None:
        self.depth -= 1
        if self.depth == 0:
            self.total_s += time.perf_counter() - self.started_s


_CLOCK = _CompileClock()
event.register("numba:compile", _CLOCK)


def kernels_cached() -> bool:
    """Whether the cache holds compiled kernels of this version (False: their first use will compile them)."""
    return CACHE_DIR is not None and any(CACHE_DIR.rglob("*.nbi"))


def compile_time_s() -> float:
    """Seconds this process has spent compiling kernels (0 when every kernel it used came from the cache)."""
    return _CLOCK.total_s


def work_clock() -> float:
    """A clock in seconds, like ``time.perf_counter``, that stands still while kernels compile: the difference
    of two readings is the time taken without any compile between them."""
    return time.perf_counter() - _CLOCK.total_s


def on_first_compile(callback: Callable[[], None]) -> None:
    """Call ``callback()`` when this process starts compiling a kernel for the first time: never when every
    kernel comes from the cache, nor when the first compile is over already; a callback registered twice is
    called once."""
    if callback not in _CLOCK.first_callbacks:
        _CLOCK.first_callbacks.append(callback)
