"""Where compiled code lives on disk, and when it is stale.

**One setting.** ``$SWASHPLATE_CACHE_DIR`` (default ``$XDG_CACHE_HOME/swashplate`` or ``~/.cache/swashplate``) is
the root of every file the package generates: ``systems/`` (the composed models' modules), ``rosenbrock/`` (the
integrators' entry points). numba caches the functions of those modules beside
them, and the package's own functions beside their sources (``__pycache__``), as usual.

**Stale means a dependency changed.** numba keys a function's disk cache on its own source file's time stamp only,
so a cached kernel outlives an edit of a function it calls in another module. The package's cached functions
(:func:`swashplate.compile.njit`, ``@kernel``, ``@compiled_only``) replace that stamp by :func:`dependency_stamp`:
a hash of the contents of the function's file and of every file of the package it imports, transitively (found
from the files' import statements). An edit recompiles the functions whose files depend on the edited one, and only
those: a block's kernels and the models that use the block, not the library. Generated modules import what they
call by name, so the same holds for them, and their file names hash their own source text.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib.util
import os
import pickle
import re
import sys
from pathlib import Path

__all__ = ["CACHE_ENV", "cache_dir", "dependency_stamp", "text_digest", "write_source", "load_generated",
           "numba_cached", "compile_lock", "lock_held"]

#: The environment variable naming the cache root.
CACHE_ENV = "SWASHPLATE_CACHE_DIR"

_PACKAGE_ROOT = Path(__file__).resolve().parents[1]  # .../swashplate


def cache_dir(sub: str | None = None) -> Path:
    """The cache root (read each call: tests and users change the environment), or its subdirectory ``sub``."""
    d = os.environ.get(CACHE_ENV)
    root = Path(d) if d else Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "swashplate"
    return root / sub if sub else root


def text_digest(text: str, n: int = 16) -> str:
    """A short content hash, for the file names of generated modules."""
    return hashlib.sha1(text.encode()).hexdigest()[:n]


# ---------------------------------------------------------------------------------------------- dependencies
_IMPORTS: dict = {}  # (path, mtime_ns, size) -> (content hash, package files it imports)


_INSTALLED = tuple({sys.prefix, sys.base_prefix, sys.exec_prefix})


def _package_file(module: str) -> Path | None:
    """The source file of ``swashplate.<...>`` (a module or a package's ``__init__``), or of a user's module that
    is loaded and not installed (a kernel of one's own); None for anything else (numpy, the standard library)."""
    parts = module.split(".")
    if parts[0] != _PACKAGE_ROOT.name:
        f = getattr(sys.modules.get(module), "__file__", None)
        return Path(f) if f and f.endswith(".py") and not f.startswith(_INSTALLED) else None
    base = _PACKAGE_ROOT.joinpath(*parts[1:])
    for f in (base.with_suffix(".py"), base / "__init__.py"):
        if f.is_file():
            return f
    return None


#: ``from <dots><module> import <names>`` (names parenthesised over several lines, or to the end of the line) and
#: ``import <modules>``, anywhere in a file: function-local imports count, and so do import lines inside string
#: templates (more dependencies than needed, never fewer)
_FROM = re.compile(r"^[ \t]*from[ \t]+(\.*)([\w.]*)[ \t]+import[ \t]+(\([^)]*\)|[^\n]*)", re.M)
_IMPORT = re.compile(r"^[ \t]*import[ \t]+([\w., \t]+)", re.M)


def _resolve(path: Path, dots: str, module: str) -> str:
    """The absolute name of ``from <dots><module> import ...`` written in ``path``."""
    if not dots:
        return module
    try:
        rel = path.resolve().relative_to(_PACKAGE_ROOT.parent)
    except ValueError:
        return ""
    pkg = list(rel.parts[:-1])  # the package of a module and of a package's __init__ alike
    pkg = pkg[:len(pkg) - (len(dots) - 1)] if len(dots) > 1 else pkg
    return ".".join(pkg + ([module] if module else []))


def _scan(path: Path) -> tuple[bytes, tuple[Path, ...]]:
    """The content hash of ``path`` and the package files its import statements name (a ``from m import x`` also
    names ``m.x`` where that is a module), memoised on the file's stat. The statements are found by a pattern, not
    by parsing: a stamp is computed in every process that loads a cached function."""
    st = path.stat()
    key = (str(path), st.st_mtime_ns, st.st_size)
    hit = _IMPORTS.get(key)
    if hit is not None:
        return hit
    data = path.read_bytes()
    text = data.decode("utf-8", errors="replace")
    names: list[str] = []
    for dots, module, what in _FROM.findall(text):
        mod = _resolve(path, dots, module)
        names.append(mod)
        for item in what.strip("() \t\n").replace("\n", ",").split(","):
            item = item.split("#")[0].split(" as ")[0].strip()
            if item.isidentifier():
                names.append(f"{mod}.{item}" if mod else item)
    for group in _IMPORT.findall(text):
        names += [n.split(" as ")[0].strip() for n in group.split(",")]
    deps = {f for f in map(_package_file, filter(None, names)) if f is not None}
    hit = _IMPORTS[key] = (hashlib.sha1(data).digest(), tuple(sorted(deps)))
    return hit


def dependency_stamp(source_file: str | os.PathLike) -> str:
    """A hash of ``source_file`` and of every package file it imports, transitively (module docstring)."""
    start = Path(source_file)
    seen: dict[Path, bytes] = {}
    todo = [start]
    while todo:
        f = todo.pop()
        if f in seen:
            continue
        digest, deps = _scan(f)
        seen[f] = digest
        todo.extend(d for d in deps if d not in seen)
    h = hashlib.sha1()
    for f in sorted(seen, key=str):
        name = f.relative_to(_PACKAGE_ROOT).as_posix() if f.is_relative_to(_PACKAGE_ROOT) else f.name
        h.update(name.encode())
        h.update(seen[f])
    return h.hexdigest()


# ------------------------------------------------------------------------------------------------ files
def write_source(path: Path, src: str) -> None:
    """Write ``src`` to ``path`` atomically, unless the file holds it already."""
    path.parent.mkdir(parents=True, exist_ok=True)
    if not path.is_file() or path.read_text() != src:
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(src)
        os.replace(tmp, path)


def load_generated(path: Path, src: str, lock: bool = False, before_waiting=None):
    """:func:`write_source`, then import ``path`` as the module named ``path.stem``. ``lock``: under
    :func:`compile_lock`, for a module whose import compiles (explicit signatures); ``before_waiting()`` runs first
    when another process holds that lock."""
    write_source(path, src)
    spec = importlib.util.spec_from_file_location(path.stem, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[path.stem] = module
    if lock and before_waiting is not None and lock_held(path.with_suffix(".lock")):
        before_waiting()
    with compile_lock(path.with_suffix(".lock")) if lock else contextlib.nullcontext():
        spec.loader.exec_module(module)
    return module


def numba_cached(path: Path, *fns: str) -> bool:
    """Whether numba's disk cache holds a compilation, not stale, of every function ``fns`` of the module file
    ``path``: an index ``<module>.<fn>-<line>.pyXY.nbi`` beside it (or under ``$NUMBA_CACHE_DIR``) whose stamp is
    the file's :func:`dependency_stamp` and which lists at least one compilation."""
    import numba

    wanted = {f"{path.stem}.{fn}-" for fn in fns}
    roots = [path.parent / "__pycache__"]
    if os.environ.get("NUMBA_CACHE_DIR"):
        roots.append(Path(os.environ["NUMBA_CACHE_DIR"]))
    stamp = None
    for root in roots:
        for dirpath, _, files in os.walk(root):
            for name in files:
                hit = next((w for w in wanted if name.startswith(w)), None)
                if hit is None or not name.endswith(".nbi"):
                    continue
                try:
                    with open(Path(dirpath) / name, "rb") as f:
                        version = pickle.load(f)
                        saved, overloads = pickle.loads(f.read())
                except Exception:  # noqa: BLE001 - an unreadable index is a miss
                    continue
                stamp = stamp or dependency_stamp(path)
                if version == numba.__version__ and saved == stamp and overloads:
                    wanted.discard(hit)
                    if not wanted:
                        return True
    return not wanted


# ------------------------------------------------------------------------------------------------ locks
@contextlib.contextmanager
def compile_lock(path: Path):
    """An exclusive ``flock`` on ``path`` for the block (nothing where the platform or file system has none):
    parallel processes that need the same generated code wait for one to compile it, then load numba's cache."""
    try:
        import fcntl

        f = open(path, "a")  # noqa: SIM115 - held for the block
    except (ImportError, OSError):
        yield
        return
    try:
        with contextlib.suppress(OSError):
            fcntl.flock(f, fcntl.LOCK_EX)
        yield
    finally:
        f.close()  # releases the lock


def lock_held(path: Path) -> bool:
    """Whether another process holds :func:`compile_lock` on ``path`` now (False where it cannot be known)."""
    try:
        import fcntl

        f = open(path, "a")  # noqa: SIM115 - closed below
    except (ImportError, OSError):
        return False
    try:
        fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    except OSError:
        return False
    finally:
        f.close()  # releases it if taken
    return False
