"""Package hygiene: what ``import granfabric`` loads, and that errors stay in the documented hierarchy."""

import ast
import pathlib
import subprocess
import sys

import granfabric

ROOT = pathlib.Path(granfabric.__file__).parent
HEAVY = ("numba", "pandas", "matplotlib", "sympy", "tqdm", "scipy", "ase", "granfabric.nscd", "granfabric.cli")


def test_import_granfabric_loads_no_heavy_dependency():
    code = f"import sys, granfabric; print(' '.join(m for m in {HEAVY!r} if m in sys.modules))"
    # cwd: not the repository root, whose granfabric/ folder would shadow the installed package
    here = pathlib.Path(__file__).parent
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=here).stdout
    out = out.strip()
    assert out == "", f"import granfabric loaded {out}"


def _package_files():
    import granfabric.adapters

    roots = [ROOT, pathlib.Path(granfabric.adapters.__file__).parent]
    files = []
    for r in roots:
        files += [p for p in r.rglob("*.py") if "yade_export" not in p.name]
    return files


BUILTINS = {"ValueError", "TypeError", "KeyError", "IndexError", "RuntimeError", "Exception", "AssertionError"}


def _bare_raises(path):
    text = path.read_text(encoding="utf-8")
    lines = text.splitlines()
    tree = ast.parse(text)
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Raise) and node.exc is not None:
            exc = node.exc.func if isinstance(node.exc, ast.Call) else node.exc
            allowed = node.lineno >= 2 and "# builtin-raise:" in lines[node.lineno - 2]
            if isinstance(exc, ast.Name) and exc.id in BUILTINS and not allowed:
                out.append(f"{path.name}:{node.lineno} raise {exc.id}")
    return out


def test_no_builtin_exception_is_raised_by_the_package():
    """Every error a user can meet is a GranfabricError (most also a builtin: FormatError is a ValueError).

    A raise that must be a builtin (a protocol that demands it, an internal
    invariant) says why in a ``# builtin-raise:`` comment on the line above.
    """
    found = [r for p in _package_files() for r in _bare_raises(p)]
    assert not found, "raise a granfabric.errors class instead:\n" + "\n".join(found)


def test_compiled_code_is_never_cached_inside_the_package():
    """Numba's cache=True would write next to the modules; granfabric._numba points it at the user's cache."""
    from granfabric.adapters import _numparse

    from granfabric.nscd import _kernels

    package = ROOT.resolve()
    adapters = pathlib.Path(_numparse.__file__).resolve().parent
    for fn in (_kernels._gs2, _kernels._gs3, _kernels.apply_all, _numparse.parse_lines):
        where = getattr(getattr(fn, "_cache", None), "_cache_path", None)
        assert where is not None, fn
        where = pathlib.Path(where).resolve()
        for root in (package, adapters):
            assert root != where and root not in where.parents, (fn, where)
