"""The API reference (docs/) lists every public name.

Each public module has a page ``docs/api/<module>.rst`` (the dotted name
without the leading ``granfabric.``; the package itself is
``granfabric.rst``) on which every name of its ``__all__`` is documented by
an ``auto*`` directive or referred to by a cross-reference role (names
documented on another page).  A new public function without documentation
fails here, before the Sphinx build.
"""

import importlib
import pathlib
import pkgutil
import re

import pytest

import granfabric

DOCS = pathlib.Path(__file__).resolve().parent.parent / "docs"

#: Public modules that have no API page, and why.
UNDOCUMENTED = {
    "granfabric.cli": "the command line, documented by `granfabric --help` and the README",
    "granfabric.adapters.yade_export": "plain Python that runs inside YADE, documented in the README",
}

#: Public modules that are not found by walking the package (none at present).
EXTRA: tuple[str, ...] = ()


def _public_modules() -> list[str]:
    found = ["granfabric"]
    core = pathlib.Path(granfabric.__file__).parent
    for info in pkgutil.iter_modules([str(core)]):
        if not info.name.startswith("_"):
            found.append(f"granfabric.{info.name}")
    adapters = importlib.import_module("granfabric.adapters")
    for info in pkgutil.iter_modules(adapters.__path__):
        if not info.name.startswith("_"):
            found.append(f"granfabric.adapters.{info.name}")
    found = [m for m in found if m != "granfabric.adapters"]  # a namespace for the readers: they have pages
    return sorted(set(found) | set(EXTRA))


PUBLIC = [m for m in _public_modules() if m not in UNDOCUMENTED]


def _page(module: str) -> pathlib.Path:
    name = "granfabric" if module == "granfabric" else module.removeprefix("granfabric.")
    return DOCS / "api" / f"{name}.rst"


_DIRECTIVE = re.compile(r"^\.\. auto(?:function|class|exception|data|attribute|method)::\s+([\w.]+)\s*$", re.M)
_ROLE = re.compile(r":(?:func|class|exc|data|attr|meth|mod|obj):`~?([\w.]+)`")
_ROLE_TITLED = re.compile(r":(?:func|class|exc|data|attr|meth|mod|obj):`[^`<]*<([\w.]+)>`")


def _documented(text: str) -> set[str]:
    names = set(_DIRECTIVE.findall(text)) | set(_ROLE.findall(text)) | set(_ROLE_TITLED.findall(text))
    return {n.rsplit(".", 1)[-1] for n in names}


def test_the_public_modules_are_found():
    assert {"granfabric", "granfabric.stress", "granfabric.adapters.lammps", "granfabric.nscd"} <= set(PUBLIC)


@pytest.mark.parametrize("module", PUBLIC)
def test_every_public_name_is_on_its_page(module):
    page = _page(module)
    assert page.is_file(), (
        f"{module} has no API page: add {page.relative_to(DOCS.parent)} and list it in docs/index.rst"
    )
    names = getattr(importlib.import_module(module), "__all__", None)
    assert names is not None, f"{module} has no __all__: declare its public names"
    missing = sorted(set(names) - _documented(page.read_text(encoding="utf-8")))
    assert not missing, (
        f"{page.relative_to(DOCS.parent)} does not document {', '.join(missing)} (from {module}.__all__)"
    )


def test_every_page_is_in_the_index():
    index = (DOCS / "index.rst").read_text(encoding="utf-8")
    listed = set(re.findall(r"^\s+(api/[\w.]+)\s*$", index, re.M))
    pages = {f"api/{p.stem}" for p in (DOCS / "api").glob("*.rst")}
    assert pages == listed, (
        f"pages not in docs/index.rst: {sorted(pages - listed)}; listed without a page: {sorted(listed - pages)}"
    )
    assert pages == {f"api/{_page(m).stem}" for m in PUBLIC}


_AUTODATA = re.compile(r"^\.\. autodata::\s+([\w.]+)\s*$", re.M)


def _assigned_with_doc(source: list[str], name: str) -> bool | None:
    """None when ``name`` is not assigned at the top of the module; else whether the assignment has a doc comment.

    Sphinx documents a module constant by the ``#:`` comment lines above its assignment (a tuple assignment
    included) or a string literal on the line after it.
    """
    target = re.compile(rf"^(?:{name}|(?:\w+\s*,\s*)*{name}(?:\s*,\s*\w+)*)\s*(?::[^=]*)?=(?!=)")
    at = [i for i, ln in enumerate(source) if target.match(ln)]
    if not at:
        return None
    i = at[0]
    above = i > 0 and source[i - 1].startswith("#:")
    below = i + 1 < len(source) and source[i + 1].lstrip().startswith(('"""', 'r"""'))
    return above or below


@pytest.mark.parametrize("module", PUBLIC)
def test_every_autodata_constant_is_documented_where_it_is_assigned(module):
    """``autodata`` of a constant imported from another module shows its type's docstring (``int([x]) -> integer``).

    Each constant on a page is named by the module that assigns it, and has a doc comment there.
    """
    page = _page(module)
    for name in _AUTODATA.findall(page.read_text(encoding="utf-8")):
        owner, _, short = name.rpartition(".")
        owner = owner or module
        mod = importlib.import_module(owner)
        source = pathlib.Path(mod.__file__).read_text(encoding="utf-8").splitlines()
        found = _assigned_with_doc(source, short)
        assert found is not None, (
            f"{page.name}: {short} is not assigned in {owner} (imported there): name the module that assigns it "
            f"(.. autodata:: <module>.{short}), or assign it in {owner} with a '#:' comment"
        )
        assert found, f"{owner}.{short} has no '#:' comment above its assignment (nor a docstring after it)"
