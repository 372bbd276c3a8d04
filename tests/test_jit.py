import shutil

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
    assert jit.CACHE_DIR is not None and jit.CACHE_DIR.name == f"numba-{key}"
    assert {p.name for p in jit.compiled_modules()} >= {"odd_joints.py", "first_pass.py", "backbone.py"}
    # a kernel defined in another module than the ones it calls still caches in the keyed directory
    assert str(fit_odd._cache._cache_path).startswith(str(jit.CACHE_DIR))


def test_other_versions_caches_are_removed(tmp_path, monkeypatch):
    monkeypatch.setenv("HYPERIK_CACHE_DIR", str(tmp_path))
    stale = tmp_path / "numba-0123456789abcdef"
    stale.mkdir()
    (stale / "x.nbi").write_text("old")
    made = jit._prepare_cache_dir()
    assert made is not None and made.is_dir() and made.parent == tmp_path
    assert not stale.exists()
    shutil.rmtree(made)
