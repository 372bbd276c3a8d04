import shutil

import pytest

from hyperik import jit
from hyperik.kinematics.odd_joints import fit_odd


def test_the_cache_key_changes_with_any_compiled_module(tmp_path):
    for name in ("a.py", "b.py"):
        (tmp_path / name).write_text(f"{jit.MARKER}\n# {name}\n")
    (tmp_path / "plain.py").write_text("x = 1\n")
    modules = jit.compiled_modules(tmp_path)
    assert [p.name for p in modules] == ["a.py", "b.py"]
    before = jit.cache_key(modules)
    assert jit.cache_key(modules) == before
    (tmp_path / "b.py").write_text(f"{jit.MARKER}\n# b.py, changed\n")
    assert jit.cache_key(modules) != before


def test_the_package_caches_under_the_key_of_its_compiled_modules():
    key = jit.cache_key(jit.compiled_modules())
    assert jit.cache_dir() is not None and jit.cache_dir().name == f"numba-{key}"
    assert {p.name for p in jit.compiled_modules()} >= {"odd_joints.py", "first_pass.py", "backbone.py"}
    # a kernel defined in another module than the ones it calls still caches in the keyed directory
    assert str(fit_odd._cache._cache_path).startswith(str(jit.cache_dir()))


def test_other_versions_caches_are_removed(tmp_path, monkeypatch):
    monkeypatch.setenv("HYPERIK_CACHE_DIR", str(tmp_path))
    stale = tmp_path / "numba-0123456789abcdef"
    stale.mkdir()
    (stale / "x.nbi").write_text("old")
    made = jit._prepare_cache_dir()
    assert made is not None and made.is_dir() and made.parent == tmp_path
    assert not stale.exists()
    shutil.rmtree(made)


def test_the_work_clock_leaves_a_compile_out_and_the_compile_is_counted():
    import time

    from hyperik.cli.app import announce_compile

    jit.on_first_compile(announce_compile)
    jit.on_first_compile(announce_compile)  # registered twice, called once
    assert jit._CLOCK.first_callbacks.count(announce_compile) == 1

    def fresh(x):  # compiled anew on each call of the test: no cache
        return x * 2.5 + 1.0

    compiled_before, wall_0, work_0 = jit.compile_time_s(), time.perf_counter(), jit.work_clock()
    kernel = jit.njit(fresh, cache=False)
    assert kernel(2.0) == 6.0  # the first call compiles it
    compile_s = jit.compile_time_s() - compiled_before
    wall_s, work_s = time.perf_counter() - wall_0, jit.work_clock() - work_0
    assert compile_s > 0.01  # (numba takes tens of milliseconds at least for any function)
    assert work_s == pytest.approx(wall_s - compile_s, abs=2e-3)  # (the clocks are read one after the other)
    t0 = jit.work_clock()
    assert kernel(3.0) == 8.5  # compiled: nothing more counted
    assert jit.compile_time_s() == compiled_before + compile_s and jit.work_clock() >= t0


def test_the_compile_message_goes_to_stderr_unless_quiet(capsys):
    from hyperik.cli import app

    app.quiet_notices(False)  # (capsys: stderr is no terminal, as in a log file; issue 22)
    app.announce_compile()
    err = capsys.readouterr().err
    assert err.startswith("hyperik: compiling the kernels") and f"about {app.FIRST_COMPILE_ABOUT_S} s" in err
    app.quiet_notices(True)
    app.announce_compile()
    assert capsys.readouterr().err == ""
    app.quiet_notices(False)
