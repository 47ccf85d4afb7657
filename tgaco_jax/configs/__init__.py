"""The configuration files that ship with the package (in a clone also at ``configs/``).

``tgaco config list`` lists them, ``tgaco config show NAME`` prints one, ``tgaco config init
NAME FILE`` copies one to edit; every ``--config`` option takes a file path or one of these
names (``tgaco sweep --config table1``), so they work from an installed package too.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from ..errors import InputError

__all__ = ["names", "text", "summary", "resolve"]


def _files():
    return resources.files(__name__)


def names() -> list[str]:
    """The names of the shipped configurations (file names without ``.toml``), sorted."""
    return sorted(p.name[: -len(".toml")] for p in _files().iterdir() if p.name.endswith(".toml"))


def _entry(name: str):
    stem = name[: -len(".toml")] if name.endswith(".toml") else name
    if stem not in names():
        raise InputError(f"unknown configuration {name!r}; shipped ones: {', '.join(names())}")
    return _files() / f"{stem}.toml"


def text(name: str) -> str:
    """The text of the shipped configuration ``name`` (``InputError`` listing them if unknown)."""
    return _entry(name).read_text(encoding="utf-8")


def summary(name: str) -> str:
    """The first comment line of a shipped configuration: what it is for."""
    for line in text(name).splitlines():
        if line.startswith("#"):
            return line.lstrip("#").strip()
    return ""


def resolve(spec: str | Path) -> Path:
    """A ``--config`` value as a file: an existing path as it is, else a shipped name.

    ``configs/table1.toml`` from a clone, ``table1`` anywhere. A value that is neither gets
    one line naming it and the shipped names."""
    p = Path(spec)
    if p.is_file():
        return p
    stem = p.name[: -len(".toml")] if p.name.endswith(".toml") else p.name
    if p.parent == Path(".") and stem in names():
        with resources.as_file(_files() / f"{stem}.toml") as f:
            return Path(f)
    if p.exists():
        raise InputError(f"{spec}: not a file (a --config is a TOML file or a shipped name)")
    raise InputError(
        f"{spec}: no such file, and not a shipped configuration ({', '.join(names())}; "
        "see `tgaco config list`)"
    )
