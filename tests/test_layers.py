"""The package's layering, from the import statements of ``src/swashplate`` (function-local ones included): no
package imports one above it in the order ``docs/architecture.md`` states (its ``layers`` block, read here), so
there is no cycle between packages; the compile layer imports only numba, numpy and the standard library."""

import ast
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "src" / "swashplate"
ARCHITECTURE = ROOT / "docs" / "architecture.md"


def layers() -> list[list[str]]:
    """The ``layers`` block of docs/architecture.md: one layer a line, lowest first, peers on one line."""
    text = ARCHITECTURE.read_text()
    start = text.index("```layers\n") + len("```layers\n")
    block = text[start:text.index("```", start)]
    return [line.split() for line in block.splitlines() if line.strip()]


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports(path: Path) -> list[tuple[int, str]]:
    """``(line, absolute module)`` of every import statement in ``path``, function-local ones included."""
    name = _module_name(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - (node.level - 1)]
                mod = ".".join(base + ([node.module] if node.module else []))
                if not node.module:  # from . import x: the submodules
                    out += [(node.lineno, f"{mod}.{a.name}") for a in node.names]
                    continue
            else:
                mod = node.module or ""
            out.append((node.lineno, mod))
    return out


def _package_of(module: str) -> str | None:
    """The package a module of swashplate belongs to (``swashplate.systems.blocks.drive`` -> ``systems``; a module
    directly under swashplate is its own); None for the root, ``python -m swashplate`` and other libraries."""
    parts = module.split(".")
    if parts[0] != "swashplate" or len(parts) == 1 or parts[1] == "__main__":  # the entry point: above all
        return None
    is_module = (PACKAGE / f"{parts[1]}.py").is_file() or (PACKAGE / parts[1] / "__init__.py").is_file()
    return parts[1] if is_module else None  # else a name of the root package (__version__)


def _edges():
    for path in sorted(PACKAGE.rglob("*.py")):
        src = _package_of(_module_name(path))
        for line, target in imports(path):
            dst = _package_of(target)
            if src and dst and dst != src:
                yield path.relative_to(ROOT), line, src, dst


def test_every_package_is_in_a_layer():
    known = {p for layer in layers() for p in layer}
    present = {p.stem if p.is_file() else p.name for p in PACKAGE.iterdir()
               if (p.suffix == ".py" and p.stem not in ("__init__", "__main__")) or (p / "__init__.py").is_file()}
    assert present - known == set(), "add these packages to the layers block of docs/architecture.md"
    assert known - present == set(), "the layers block names packages that do not exist"


def test_no_import_against_the_layers():
    rank = {p: k for k, layer in enumerate(layers()) for p in layer}
    wrong = [f"{path}:{line}: {src} imports {dst}" for path, line, src, dst in _edges() if rank[dst] >= rank[src]]
    assert wrong == [], "imports against the order of docs/architecture.md:\n" + "\n".join(wrong)


def test_no_cycle_between_packages():
    graph: dict[str, set[str]] = {}
    for _, _, src, dst in _edges():
        graph.setdefault(src, set()).add(dst)

    def reach(a, seen):
        for b in graph.get(a, ()):
            if b not in seen:
                seen.add(b)
                reach(b, seen)
        return seen

    cyclic = sorted(p for p in graph if p in reach(p, set()))
    assert cyclic == []


def test_the_compile_layer_imports_only_numba_numpy_and_the_standard_library():
    allowed = {"numba", "numpy", "llvmlite"} | set(sys.stdlib_module_names)
    bad = [f"{p.name}:{line}: {mod}" for p in (PACKAGE / "compile").rglob("*.py") for line, mod in imports(p)
           if not mod.startswith("swashplate.compile") and mod.split(".")[0] not in allowed]
    assert bad == []


@pytest.mark.parametrize("source, expected", [
    ("from ...solve import x\n", "swashplate.solve"),
    ("from ..block import y\n", "swashplate.systems.block"),
    ("def f():\n    from ...params import y\n", "swashplate.params"),
    ("def f():\n    import swashplate.cli\n", "swashplate.cli"),
])
def test_imports_are_resolved_with_function_local_ones(tmp_path, source, expected, monkeypatch):
    """The reader itself: relative and function-local imports resolve to absolute modules (a check that can fail:
    a missed import would let a violation through)."""
    path = PACKAGE / "systems" / "blocks" / "drive.py"
    monkeypatch.setattr(Path, "read_text", lambda self, *a, **k: source)
    assert [m for _, m in imports(path)] == [expected]


def test_the_blocks_and_the_composition_import_no_model():
    """Inside ``systems``: the models (``systems/models/``) compose the blocks; no block and no part of the
    composition machinery imports a model."""
    systems = PACKAGE / "systems"
    wrong = [f"{p.relative_to(ROOT)}:{line}: {mod}" for p in sorted(systems.rglob("*.py"))
             if "models" not in p.relative_to(systems).parts
             for line, mod in imports(p) if mod.startswith("swashplate.systems.models")]
    assert wrong == []
