"""The one place hyperik imports numba: its compiled functions are decorated with :func:`njit` from here, as
:class:`Kernel` objects that import numba and compile (or load from the cache) on their first call.

numba checks a cached function against its own source file only, yet a kernel inlines the kernels it calls
from other modules; so the cache lives in a directory named by a hash of every compiled module's source
(:func:`cache_key`), and the caches of other versions are removed.  The clock of compile time
(:func:`compile_time_s`, :func:`work_clock`) lets solve times leave the compile out.
"""

from __future__ import annotations

import functools
import hashlib
import os
import shutil
import time
from collections.abc import Callable
from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent
MARKER = "from hyperik.jit import njit"
NUMBA_OPTIONS = {"cache": True, "nogil": True, "fastmath": False}


def compiled_modules(package_dir: Path = PACKAGE_DIR) -> list[Path]:
    """The package's modules that define compiled functions (they import :func:`njit`), sorted by path."""
    return sorted(p for p in package_dir.rglob("*.py") if MARKER in p.read_text(encoding="utf-8"))


def cache_key(paths: list[Path]) -> str:
    """16 hex digits of a SHA-256 over the paths (relative to the package) and contents of ``paths`` (and numba's
    version)."""
    from importlib.metadata import version

    digest = hashlib.sha256(version("numba").encode())
    for path in paths:
        name = os.path.relpath(path, PACKAGE_DIR).replace(os.sep, "/")
        digest.update(name.encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()[:16]


def _cache_parent() -> Path:
    """``$HYPERIK_CACHE_DIR``, else the package's ``__pycache__``, else ``$XDG_CACHE_HOME/hyperik``."""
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


cache_dir = functools.cache(_prepare_cache_dir)  # prepared on the first call


class Kernel:
    """``py_func`` compiled by numba with ``options`` when it first runs (or a kernel that calls it compiles).
    Any other attribute is its numba dispatcher's; numba sees a kernel as that one (``_numba_type_``)."""

    def __init__(self, py_func: Callable, options: dict) -> None:
        functools.update_wrapper(self, py_func)
        self.py_func = py_func
        self.options = options
        self._dispatcher = None

    @property
    def dispatcher(self):
        """The numba dispatcher, made on first use."""
        if self._dispatcher is None:
            self._dispatcher = _dispatcher_of(self.py_func, self.options)
        return self._dispatcher

    @property
    def _numba_type_(self):
        return self.dispatcher._numba_type_

    def __call__(self, *args, **kwargs):
        return self.dispatcher(*args, **kwargs)

    def typed(self, *args) -> Callable:
        """The compiled function for exactly the types of ``args``, without the dispatch: its call skips typing
        the arguments (a named tuple of arrays takes microseconds), so it must be given arguments of those very
        types (layout, dtype and all), or it reads memory wrongly."""
        d = self.dispatcher
        return d.compile(tuple(d.typeof_pyval(a) for a in args))

    def __getattr__(self, name: str):
        if name.startswith("__") or name in ("_dispatcher", "py_func", "options"):
            raise AttributeError(name)
        return getattr(self.dispatcher, name)

    def __repr__(self) -> str:
        return f"<hyperik kernel {self.__module__}.{self.__qualname__}>"


def njit(func: Callable | None = None, **options) -> Kernel | Callable[[Callable], Kernel]:
    """Decorate a function as a :class:`Kernel`: ``numba.njit`` with hyperik's settings: cached, no fast-math
    (results stay IEEE-exact), GIL released.  ``@njit`` alone, or ``@njit(inline="always")`` (numba's option:
    the function's code is inlined into each kernel that calls it instead of being compiled on its own)."""
    if func is None:
        return lambda f: Kernel(f, {**NUMBA_OPTIONS, **options})
    return Kernel(func, {**NUMBA_OPTIONS, **options})


def _dispatcher_of(py_func: Callable, options: dict):
    numba = _numba()
    previous = numba.config.CACHE_DIR
    directory = cache_dir()
    # numba places a function's cache where config.CACHE_DIR points when the function is decorated.
    numba.config.CACHE_DIR = str(directory) if directory is not None else previous
    try:
        return numba.njit(**options)(py_func)
    finally:
        numba.config.CACHE_DIR = previous


def _numba():
    """numba, imported (the first time: with the compile clock listening to its compile events)."""
    import numba

    if not _CLOCK.registered:
        from numba.core import event

        class _Listener(event.Listener):
            def on_start(self, ev) -> None:
                _CLOCK.on_start(ev)

            def on_end(self, ev) -> None:
                _CLOCK.on_end(ev)

        event.register("numba:compile", _Listener())
        _CLOCK.registered = True
        _plain_slice_errors()
    return numba


def _plain_slice_errors() -> None:
    """Give numba's CPU target the plain message of its generic target for a slice assignment whose shapes
    differ: the CPU's own formats both shapes, so every kernel that assigns a slice compiles numba's string
    formatting (a quarter of the first compile: the IK's 46 s -> 33 s of CPU)."""
    try:
        from numba.core.typing.templates import builtin_registry
        from numba.np import arrayobj

        plain = arrayobj.ol_raise_with_shape_context_generic
        for func, function_type in builtin_registry.globals:
            if func is arrayobj.raise_with_shape_context:
                for template in function_type.templates:
                    if template.metadata.get("target") == "CPU":
                        template._overload_func = staticmethod(plain)
    except (ImportError, AttributeError):  # another numba: its own messages, and its longer compile
        return


class _CompileClock:
    """The seconds spent inside the outermost ``numba:compile`` events of this process (a kernel compiled
    inside another's compile is counted once), and the callbacks of the first one."""

    def __init__(self) -> None:
        self.depth = 0
        self.started_s = 0.0
        self.total_s = 0.0
        self.first_callbacks: list[Callable[[], None]] = []
        self.compiled = False
        self.registered = False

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
_HELPER: list = []  # the compile helper of this process (hyperik.planning.compile), while it runs


def start_helper(argv: list[str]) -> None:
    """Run ``argv`` beside this process, a helper that compiles kernels into the same cache (its output
    dropped), ended with this process."""
    import atexit
    import subprocess

    helper = subprocess.Popen(argv, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _HELPER.append(helper)
    atexit.register(_end_helpers)


def helper_running() -> bool:
    """Whether this process has a compile helper (:func:`start_helper`) not yet waited for."""
    return bool(_HELPER)


def wait_for_helper() -> None:
    """Wait until the compile helper, if there is one, has finished; the wait counts as compile time."""
    while _HELPER:
        t0 = time.perf_counter()
        _HELPER.pop().wait()
        _CLOCK.total_s += time.perf_counter() - t0


def _end_helpers() -> None:
    while _HELPER:
        helper = _HELPER.pop()
        if helper.poll() is None:
            helper.terminate()
            helper.wait()


def kernels_cached() -> bool:
    """Whether the cache holds compiled kernels of this version (False: their first use will compile them)."""
    directory = cache_dir()
    return directory is not None and any(directory.rglob("*.nbi"))


def compile_time_s() -> float:
    """Seconds this process has spent compiling kernels (0 when every kernel it used came from the cache)."""
    return _CLOCK.total_s


def work_clock() -> float:
    """A clock in seconds, like ``time.perf_counter``, that stands still while kernels compile."""
    return time.perf_counter() - _CLOCK.total_s


def on_first_compile(callback: Callable[[], None]) -> None:
    """Call ``callback()`` (once, however often registered) when this process first starts compiling."""
    if callback not in _CLOCK.first_callbacks:
        _CLOCK.first_callbacks.append(callback)
