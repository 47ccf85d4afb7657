"""Build the API reference (HTML from the docstrings, with pdoc) into ``docs/api/``.

    pip install -e ".[docs]"
    python docs/build_api.py            # writes docs/api/index.html
    python docs/build_api.py --check    # the same, and exit 1 on any warning (CI)

Every public module of ``tgaco_jax`` gets a page (pdoc alone would follow only the package's
``__all__``, which names functions, not modules); ``__main__`` modules and private ones
(``_name``) are left out. Two kinds of problem are reported, one line each:

* every warning pdoc raises while it reads and renders the package (an annotation it cannot
  evaluate, a module it cannot import, a name in ``__all__`` that does not resolve, ...);
* every Sphinx-style cross-reference in a documented docstring (``:func:`x```, ``:class:``,
  ``:mod:``, ``:meth:``, ``:attr:``, ``:data:``, ``:const:``, ``:exc:``, ``:obj:``) whose
  target does not exist. pdoc itself says nothing about those: it renders a broken one as
  plain code. A target is looked up where its docstring is written: ``.x`` relative to the
  module's package (as pdoc links it), else in the enclosing class, the module, or as a
  full dotted name. Write a target in another module in full (``:func:`~tgaco_jax.a.f```).

Two things pdoc gets wrong here are set right before rendering: the constructors of
``NamedTuple`` classes (their string annotations would each warn, pdoc issue #765), and
Sphinx's ``~`` in a target (pdoc would print it; here it links the full name).

With ``--check`` either kind of problem makes the exit status 1; without it they are only
printed.
"""

from __future__ import annotations

import argparse
import importlib
import os
import re
import sys
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = "tgaco_jax"

ROLE = re.compile(r"(?::py)?:(mod|func|data|const|class|meth|attr|exc|obj):`([^`]+)`")


def modules(root: Path = ROOT, package: str = PACKAGE) -> list[str]:
    """The public modules of ``package`` (dotted names, the package first), from its files."""
    names = []
    for f in sorted((root / package).rglob("*.py")):
        parts = list(f.relative_to(root).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        if any(p.startswith("_") for p in parts):  # __main__, _private
            continue
        names.append(".".join(parts))
    return sorted(names, key=lambda n: (n.count("."), n))


def _lookup(dotted: str) -> bool:
    """Whether ``a.b.c`` names something: the longest importable module prefix, then
    attributes (or dataclass / NamedTuple fields, annotations) down the rest."""
    parts = dotted.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        for p in parts[i:]:
            if hasattr(obj, p):
                obj = getattr(obj, p)
            elif p in getattr(obj, "__dataclass_fields__", {}) or p in getattr(
                obj, "__annotations__", {}
            ):
                obj = None  # a field without a class-level value: it exists, nothing below it
            else:
                return False
        return True
    return False


def resolves(target: str, module: str, cls: str | None) -> bool:
    """Whether the cross-reference ``target`` (as written in a docstring of ``module``,
    inside class ``cls`` when given) names an object: ``.x`` / ``..x`` relative to the
    module's package as pdoc reads them, else in the class, the module, or as a full name."""
    name = target.strip().lstrip("~").removesuffix("()")
    if "<" in name:  # "text <target>"
        name = name.split("<", 1)[1].rstrip(">").strip()
    if name.startswith("."):
        mod = importlib.import_module(module)
        base = module if hasattr(mod, "__path__") else module.rpartition(".")[0]
        name = name[1:]
        while name.startswith("."):
            name, base = name[1:], base.rpartition(".")[0]
        return _lookup(f"{base}.{name}")
    candidates = [name, f"{module}.{name}"]
    if cls:
        candidates.insert(0, f"{module}.{cls}.{name}")
    return any(_lookup(c) for c in candidates)


def broken_references(docs) -> list[str]:
    """``module.qualname: broken reference :role:`target``` for every reference that does not
    resolve, in the docstrings of ``docs`` (pdoc Module objects) and their members,
    recursively; each docstring once, named where it is written (a re-exported object shows
    on several pages); members inherited from outside the package are skipped."""
    import pdoc.doc

    out: list[str] = []
    seen: set[tuple[str, str]] = set()

    def visit(d, cls: str | None) -> None:
        owner, qualname = d.taken_from if d.taken_from[0] else (d.modulename, d.qualname)
        if (owner, qualname) in seen:
            return
        seen.add((owner, qualname))
        if owner == PACKAGE or owner.startswith(PACKAGE + "."):
            for m in ROLE.finditer(d.docstring or ""):
                if not resolves(m.group(2), owner, cls):
                    where = f"{owner}.{qualname}" if qualname else owner
                    out.append(f"{where}: broken reference :{m.group(1)}:`{m.group(2)}`")
        if isinstance(d, pdoc.doc.Class):
            for member in d.own_members:
                visit(member, qualname)
        elif isinstance(d, pdoc.doc.Module):
            for member in d.members.values():
                if member.modulename == d.modulename:
                    visit(member, None)

    for d in docs:
        visit(d, None)
    return out


def _fix_namedtuple_constructors(names: list[str]) -> None:
    """Let pdoc evaluate the string annotations of ``NamedTuple`` constructors.

    The ``__new__`` that ``typing.NamedTuple`` makes belongs to no module, so under
    ``from __future__ import annotations`` pdoc evaluates its annotations in an empty
    namespace and warns about every field (pdoc issue #765). Giving it the class's module
    makes the annotations resolve as they do for any other class; one that is really
    broken still warns.
    """
    for name in names:
        for obj in vars(importlib.import_module(name)).values():
            if isinstance(obj, type) and issubclass(obj, tuple) and hasattr(obj, "_fields"):
                new = obj.__new__
                if getattr(new, "__module__", "").startswith("namedtuple_"):
                    new.__module__ = obj.__module__


def _rst_with_short_targets(rst):
    """pdoc's reST conversion, reading Sphinx's ``:func:`~a.b.c``` (show the last part
    only) as ``:func:`a.b.c``` instead of printing the ``~``: pdoc links the full name."""

    def convert(contents: str, source_file):
        return rst(re.sub(r"(:[a-z]+:`)~", r"\1", contents), source_file)

    return convert


def build(out_dir: Path) -> list[str]:
    """Render every public module into ``out_dir``; the problems found, one line each."""
    # importing the engine turns JAX's persistent compile cache on; a docs build compiles nothing
    os.environ.setdefault("TGACO_COMPILATION_CACHE", "0")
    sys.path.insert(0, str(ROOT))
    import pdoc.doc
    import pdoc.docstrings
    import pdoc.render

    names = modules()
    pdoc.render.configure(docformat="restructuredtext", show_source=True)
    pdoc.docstrings.rst = _rst_with_short_targets(pdoc.docstrings.rst)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        _fix_namedtuple_constructors(names)
        # what pdoc.pdoc() does, with the module list taken as it is (pdoc.pdoc() would walk
        # each package again and warn that a module listed after it was added twice)
        docs = {n: pdoc.doc.Module.from_name(n) for n in names}
        for d in docs.values():
            page = out_dir / f"{d.fullname.replace('.', '/')}.html"
            page.parent.mkdir(parents=True, exist_ok=True)
            page.write_text(pdoc.render.html_module(d, docs), encoding="utf-8")
        (out_dir / "index.html").write_text(pdoc.render.html_index(docs), encoding="utf-8")
        (out_dir / "search.js").write_text(pdoc.render.search_index(docs), encoding="utf-8")
    pdoc_dir = Path(pdoc.doc.__file__).resolve().parent
    problems = []
    for w in caught:
        # pdoc's own warnings; a dependency's deprecation warning on import is not a docs problem
        if Path(w.filename).resolve().is_relative_to(pdoc_dir):
            problems.append(f"pdoc warning: {w.message}")
    problems += broken_references(docs.values())
    return problems


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-o", "--out", type=Path, default=ROOT / "docs" / "api", help="output folder")
    ap.add_argument("--check", action="store_true", help="exit 1 on any warning (CI)")
    args = ap.parse_args(argv)
    problems = build(args.out)
    for p in problems:
        print(p, file=sys.stderr)
    index = args.out / "index.html"
    print(f"API reference: {index} ({len(modules())} modules, {len(problems)} warnings)")
    return 1 if problems and args.check else 0


if __name__ == "__main__":
    sys.exit(main())
