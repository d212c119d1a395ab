"""The compile layer's disk cache: a cached function is recompiled when a file it depends on changes, and only
then (swashplate.compile.cache.dependency_stamp)."""

import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from swashplate.compile import cache

SRC = Path(cache.__file__).resolve().parents[2]


def _run(tmp_path: Path, env_dir: Path) -> str:
    code = "import kern_mod; print(kern_mod.f(1.0))"
    env = {**os.environ, "PYTHONPATH": f"{tmp_path}{os.pathsep}{SRC}", "NUMBA_CACHE_DIR": str(env_dir)}
    env.pop("NUMBA_DISABLE_JIT", None)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=tmp_path,
                         timeout=300)
    assert out.returncode == 0, out.stderr
    return out.stdout.strip()


def test_an_edit_of_a_called_module_recompiles_the_caller(tmp_path):
    """numba alone keys a function's cache on its own file: after an edit of the helper it calls in another module
    it would return the old value from its cache. The dependency stamp makes it compile again."""
    (tmp_path / "helper_mod.py").write_text(textwrap.dedent("""
        from swashplate.compile import njit

        @njit(cache=True)
        def h(x):
            return x + 1.0
    """))
    (tmp_path / "kern_mod.py").write_text(textwrap.dedent("""
        from swashplate.compile import njit
        from helper_mod import h

        @njit(cache=True)
        def f(x):
            return h(x) * 10.0
    """))
    numba_cache = tmp_path / "numba-cache"
    assert _run(tmp_path, numba_cache) == "20.0"
    assert list(numba_cache.rglob("kern_mod.f-*.nbi"))  # cached
    assert _run(tmp_path, numba_cache) == "20.0"  # loaded
    helper = tmp_path / "helper_mod.py"
    helper.write_text(helper.read_text().replace("x + 1.0", "x + 2.0"))
    assert _run(tmp_path, numba_cache) == "30.0"


@pytest.fixture()
def package_copy(tmp_path, monkeypatch):
    """A copy of the package's sources, the stamp's root pointed at it."""
    root = tmp_path / "swashplate"
    shutil.copytree(SRC / "swashplate", root, ignore=shutil.ignore_patterns("__pycache__"))
    monkeypatch.setattr(cache, "_PACKAGE_ROOT", root)
    monkeypatch.setattr(cache, "_IMPORTS", {})
    return root


def _stamps(root: Path) -> dict[str, str]:
    return {f.relative_to(root).as_posix(): cache.dependency_stamp(f) for f in sorted(root.rglob("*.py"))}


def test_an_edit_of_one_blocks_physics_changes_the_stamps_of_its_dependants_only(package_copy):
    before = _stamps(package_copy)
    physics = package_copy / "physics" / "friction.py"
    physics.write_text(physics.read_text() + "\n# an edit\n")
    after = _stamps(package_copy)
    changed = {f for f in before if before[f] != after[f]}
    assert {"physics/friction.py", "systems/blocks/lugre_nut.py", "systems/blocks/dahl_nut.py"} <= changed
    # the blocks that do not use it, and the physics it does not use, keep their compiled code
    assert {"systems/blocks/drive.py", "systems/blocks/pump_chambers.py", "physics/fluid.py",
            "systems/blocks/swash_plate.py", "solve/_engine.py"}.isdisjoint(changed)
    # a model that uses the friction block does change (it is recompiled with it)
    assert "systems/models/mechanism.py" in changed


def test_a_package_init_resolves_its_relative_imports(package_copy):
    """``params/__init__.py``'s ``from .mechanism import ...`` is params/mechanism.py: an edit there reaches a block
    through systems/block.py, which imports ``..params``."""
    block = package_copy / "systems" / "blocks" / "drive.py"
    stamp = cache.dependency_stamp(block)
    f = package_copy / "params" / "mechanism.py"
    f.write_text(f.read_text() + "\n# an edit\n")
    assert cache.dependency_stamp(block) != stamp


def test_the_stamp_follows_content_not_time(package_copy):
    f = package_copy / "physics" / "fluid.py"
    stamp = cache.dependency_stamp(f)
    os.utime(f, (1e9, 1e9))  # touched, not edited
    assert cache.dependency_stamp(f) == stamp


def test_the_cache_root_is_one_setting(tmp_path, monkeypatch):
    monkeypatch.setenv(cache.CACHE_ENV, str(tmp_path))
    assert cache.cache_dir() == tmp_path
    assert cache.cache_dir("systems") == tmp_path / "systems"
    monkeypatch.delenv(cache.CACHE_ENV)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cache.cache_dir("rosenbrock") == tmp_path / "xdg" / "swashplate" / "rosenbrock"
