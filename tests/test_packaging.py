"""Packaging: what the package imports is declared, its floors are the versions CI installs.

* ``.ci/min-deps.txt`` pins the oldest releases the suite is run with (the min-deps stage of
  ``.ci/run``); every floor in ``pyproject.toml`` of a runtime dependency and of the test,
  docs and viz extras is exactly its pin, so a floor cannot drift from what was tested.
* Every module the package imports is the standard library, the package, or a declared
  dependency; an optional extra's package (ray, plotly) is imported only inside a function,
  in a ``try`` that turns the ImportError into an error naming the extra; the test-only
  extra (toppra) is never imported.
* The data files in the package (configs, built-in maps) are covered by the package-data
  globs, so a wheel carries them, and are found through ``importlib.resources``.

Fast, no network, no build.
"""

from __future__ import annotations

import ast
import functools
import sys
import tomllib
from collections.abc import Mapping
from importlib import metadata, resources
from pathlib import Path

import pytest
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name
from packaging.version import Version

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
PROJECT = PYPROJECT["project"]
EXTRAS: dict[str, list[str]] = PROJECT["optional-dependencies"]
MIN_DEPS = ROOT / ".ci" / "min-deps.txt"
PACKAGE = ROOT / "tgaco_jax"

#: the extras whose floors the min-deps stage installs (bench's toppra and cluster's ray are
#: heavy and run by no test of the min-deps stage)
PINNED_EXTRAS = ("test", "docs", "viz")
#: packages pinned although no floor of ours names them: jax's own compiled half
PINNED_ALSO = {"jaxlib"}
#: floors the min-deps stage does not install: mypy's verdict depends on the numpy it reads
#: the stubs of, so it runs (at its floor, by hand; in CI at the newest) with the newest numpy
UNPINNED = {"mypy"}


def _pins() -> dict[str, Version]:
    """``name -> version`` of the ``name==version`` lines of the constraints file."""
    pins = {}
    for line in MIN_DEPS.read_text(encoding="utf-8").splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        req = Requirement(line)
        (spec,) = req.specifier
        assert spec.operator == "==", f"{MIN_DEPS.name}: {line!r} is not an exact pin"
        name = canonicalize_name(req.name)
        assert name not in pins, f"{MIN_DEPS.name}: {req.name} pinned twice"
        pins[name] = Version(spec.version)
    return pins


def _floor(requirement: str) -> tuple[str, Version]:
    """``(name, version)`` of a ``name>=version`` requirement (the only form pyproject uses)."""
    req = Requirement(requirement)
    specs = list(req.specifier)
    assert len(specs) == 1 and specs[0].operator == ">=", (
        f"pyproject: {requirement!r} should be a plain floor, name>=version"
    )
    return canonicalize_name(req.name), Version(specs[0].version)


def _requirements(*extras: str) -> list[str]:
    return list(PROJECT["dependencies"]) + [r for e in extras for r in EXTRAS[e]]


def test_constraints_pin_exactly_the_pyproject_floors():
    pins = _pins()
    floors = dict(_floor(r) for r in _requirements(*PINNED_EXTRAS))
    missing = sorted(set(floors) - set(pins) - UNPINNED)
    assert not missing, f"{MIN_DEPS.name} pins no version of {missing}"
    differ = {
        n: (str(floors[n]), str(pins[n]))
        for n in pins.keys() & floors.keys()
        if floors[n] != pins[n]
    }
    assert not differ, f"pyproject floor != {MIN_DEPS.name} pin (floor, pin): {differ}"
    extra = sorted(set(pins) - set(floors) - PINNED_ALSO)
    assert not extra, f"{MIN_DEPS.name} pins {extra}, which pyproject does not floor"


def test_jaxlib_is_pinned_with_jax():
    pins = _pins()
    assert pins["jaxlib"] == pins["jax"]  # jax X.Y.Z needs jaxlib X.Y.Z


def test_every_optional_dependency_has_a_floor():
    for extra, reqs in EXTRAS.items():
        for r in reqs:
            _floor(r)  # asserts the form
        assert reqs, f"extra {extra!r} is empty"


def _import_name(requirement: str) -> str:
    """The top-level module of a distribution (each of ours imports under its own name)."""
    return canonicalize_name(Requirement(requirement).name).replace("-", "_")


@functools.cache
def _installed() -> Mapping[str, list[str]]:
    return metadata.packages_distributions()


def _distributions(module: str) -> set[str]:
    """The installed distributions that provide top-level ``module`` (matplotlib provides
    ``mpl_toolkits`` too); for one not installed, the distribution of that name."""
    found = _installed().get(module, [])
    return {canonicalize_name(d) for d in found} or {canonicalize_name(module)}


class _Import:
    def __init__(self, path: Path, node: ast.Import | ast.ImportFrom, parents: list[ast.AST]):
        self.path = path.relative_to(ROOT)
        self.line = node.lineno
        self.top = (node.module or "").split(".")[0] if isinstance(node, ast.ImportFrom) else ""
        self.names = (
            [a.name.split(".")[0] for a in node.names] if isinstance(node, ast.Import) else []
        )
        self.relative = isinstance(node, ast.ImportFrom) and node.level > 0
        self.in_function = any(
            isinstance(p, ast.FunctionDef | ast.AsyncFunctionDef) for p in parents
        )
        # in a try whose handlers catch ImportError (the import in the try's body)
        self.guarded = any(
            isinstance(p, ast.Try)
            and any(_catches_import_error(h) for h in p.handlers)
            and any(node is n for stmt in p.body for n in ast.walk(stmt))
            for p in parents
        )

    def modules(self) -> list[str]:
        return [] if self.relative else ([self.top] if self.top else self.names)

    def __repr__(self) -> str:
        return f"{self.path}:{self.line}"


def _catches_import_error(handler: ast.ExceptHandler) -> bool:
    types = handler.type.elts if isinstance(handler.type, ast.Tuple) else [handler.type]
    return any(
        isinstance(t, ast.Name) and t.id in ("ImportError", "ModuleNotFoundError") for t in types
    )


@functools.cache
def _imports() -> tuple[_Import, ...]:
    """Every import statement of the package, with the nodes that enclose it."""
    out = []
    for path in sorted(PACKAGE.rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        stack: list[tuple[ast.AST, list[ast.AST]]] = [(tree, [])]
        while stack:
            node, parents = stack.pop()
            if isinstance(node, ast.Import | ast.ImportFrom):
                out.append(_Import(path, node, parents))
            stack.extend((child, [*parents, node]) for child in ast.iter_child_nodes(node))
    return tuple(out)


def test_every_import_is_stdlib_the_package_or_declared():
    runtime = {_floor(r)[0] for r in PROJECT["dependencies"]}
    optional = {_floor(r)[0] for e in EXTRAS for r in EXTRAS[e]}
    builtin = set(sys.stdlib_module_names) | {"__future__", "tgaco_jax"}
    bad = []
    for imp in _imports():
        for mod in imp.modules():
            if mod in builtin:
                continue
            dists = _distributions(mod)
            if dists & runtime:
                continue
            if not dists & optional:
                bad.append(f"{imp}: {mod} is not from a declared dependency")
            elif not imp.in_function:
                bad.append(f"{imp}: {mod} (an optional extra) imported at module level")
    assert not bad, "\n".join(bad)


def test_optional_imports_are_guarded_with_a_hint_naming_the_extra():
    extra_of = {_import_name(r): e for e in EXTRAS for r in EXTRAS[e]}
    runtime = {_import_name(r) for r in PROJECT["dependencies"]}
    test_tools = {_import_name(r) for r in EXTRAS["test"] + EXTRAS["docs"]}
    seen, bad = set(), []
    for imp in _imports():
        for mod in imp.modules():
            if mod not in extra_of or mod in runtime:
                continue
            seen.add(mod)
            extra = extra_of[mod]
            if mod in test_tools or extra == "bench":
                bad.append(f"{imp}: the package imports {mod} (extra {extra!r})")
            elif not imp.guarded:
                bad.append(f"{imp}: import of {mod} is not in a try/except ImportError")
            elif f"tgaco-jax[{extra}]" not in (ROOT / imp.path).read_text(encoding="utf-8"):
                bad.append(f"{imp}: no install hint 'tgaco-jax[{extra}]' in {imp.path}")
    assert not bad, "\n".join(bad)
    # the extras that exist for the package itself are really used lazily somewhere
    assert {"ray", "plotly"} <= seen


def _data_files() -> list[Path]:
    return sorted(
        p
        for p in PACKAGE.rglob("*")
        if p.is_file() and p.suffix not in (".py", ".pyc") and "__pycache__" not in p.parts
    )


def _package_of(path: Path) -> list[str]:
    """The packages (dotted) whose folder holds ``path``, nearest first."""
    out = []
    d = path.parent
    while d != ROOT:
        if (d / "__init__.py").exists():
            out.append(".".join(d.relative_to(ROOT).parts))
        d = d.parent
    return out


def test_package_data_globs_cover_every_data_file():
    globs: dict[str, list[str]] = PYPROJECT["tool"]["setuptools"]["package-data"]
    files = _data_files()
    assert any(p.suffix == ".toml" for p in files) and any(p.suffix == ".npz" for p in files)
    uncovered = []
    for f in files:
        covered = False
        for pkg in _package_of(f):
            folder = ROOT.joinpath(*pkg.split("."))
            for pattern in globs.get(pkg, []) + globs.get("*", []) + globs.get("", []):
                if f in set(folder.glob(pattern)):
                    covered = True
        if not covered:
            uncovered.append(str(f.relative_to(ROOT)))
    assert not uncovered, f"no [tool.setuptools.package-data] glob ships {uncovered}"


def test_configs_and_builtin_maps_are_package_resources():
    configs = {p.name for p in resources.files("tgaco_jax.configs").iterdir()}
    want = {p.name for p in (PACKAGE / "configs").glob("*.toml")}
    assert want and want <= configs
    maps = {p.name for p in (resources.files("tgaco_jax.maps") / "builtin").iterdir()}
    want_maps = {p.name for p in (PACKAGE / "maps" / "builtin").glob("*.npz")}
    assert want_maps and want_maps <= maps


@pytest.mark.parametrize("name", ["tgaco.toml", "tune.toml"])
def test_a_shipped_config_reads_as_toml(name):
    text = (resources.files("tgaco_jax.configs") / name).read_text(encoding="utf-8")
    assert tomllib.loads(text)
