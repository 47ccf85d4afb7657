"""Checks for the tables of a TOML config: every error names the file (``where``) and the key.

Shared by the sweep files (:func:`tgaco_jax.batch.load_sweep_config`) and the tune files
(:func:`tgaco_jax.tune.load_tune_config`). Every reader is strict: a bool is not an integer,
an integer is a number, and a value of the wrong type is a ``ValueError``, never a
``TypeError`` from deeper down.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from .errors import InputError, show

__all__ = [
    "table",
    "check_keys",
    "choice",
    "integer",
    "number",
    "seed_list",
    "INT_PATTERN",
    "FINITE_PATTERN",
    "NUMBER_PATTERN",
]

#: An integer as text, in files and on the command line alike: ASCII digits with an optional
#: sign, at most 18 (every value fits in int64). Python's ``int()`` would also take ``'１'``,
#: ``'٤'`` and ``'1_0'``, and spend its time converting thousands of digits.
INT_PATTERN = r"[+-]?[0-9]{1,18}"
#: A finite decimal number as text (ASCII digits, an optional exponent).
FINITE_PATTERN = r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?"
#: A number as ``float()`` spells it in ASCII: finite, or ``inf``/``infinity``/``nan`` in any
#: case (the range checks after it say what is allowed).
NUMBER_PATTERN = rf"(?:{FINITE_PATTERN}|[+-]?(?i:inf|infinity|nan))"


def table(d: Mapping[str, Any], key: str, where: str) -> dict[str, Any]:
    """The table ``[key]`` of ``d`` (empty when it is missing); not a table is an error."""
    v = d.get(key, {})
    if not isinstance(v, Mapping):
        raise InputError(f"{where}: [{key}] must be a table")
    return dict(v)


def check_keys(d: Mapping[str, Any], allowed: Sequence[str], where: str) -> None:
    """Every key of ``d`` is one of ``allowed``; the first one that is not is an error."""
    for k in d:
        if k not in allowed:
            raise InputError(f"{where}: unknown key {k!r}; allowed: {', '.join(sorted(allowed))}")


def choice(v: Any, allowed: Sequence[str], where: str, key: str) -> str:
    """``v`` if it is one of ``allowed`` (listed in the error in their order)."""
    if v not in allowed:
        raise InputError(f"{where}: {key} {v!r} is not allowed; allowed: {', '.join(allowed)}")
    return v


def integer(v: Any, where: str, key: str, lo: int = 1) -> int:
    """``v`` as an integer ``>= lo`` (a bool or a float is an error)."""
    if isinstance(v, bool) or not isinstance(v, int) or v < lo:
        raise InputError(f"{where}: {key} must be an integer >= {lo}, got {v!r}")
    return int(v)


def number(v: Any, where: str, key: str, *, positive: bool = True) -> float:
    """``v`` as a finite float (and ``> 0`` when ``positive``); a bool is an error."""
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(float(v)):
        raise InputError(f"{where}: {key} must be a finite number, got {v!r}")
    if positive and float(v) <= 0:
        raise InputError(f"{where}: {key} must be positive, got {v!r}")
    return float(v)


#: The most seeds a count or a list may name (each seed is a map to build or a run to make).
MAX_SEEDS = 100_000


def seed_list(v: Any, where: str, key: str) -> tuple[int, ...]:
    """A count ``n`` (the seeds ``0..n-1``, ``1 <= n <=`` :data:`MAX_SEEDS`) or a list of
    distinct integer seeds in ``[0, 2**32)``."""
    if isinstance(v, int) and not isinstance(v, bool):
        if not 1 <= v <= MAX_SEEDS:
            raise InputError(
                f"{where}: {key} must be a count from 1 to {MAX_SEEDS} or a list, got {v}"
            )
        v = list(range(v))
    if (
        not isinstance(v, list)
        or not v
        or len(v) > MAX_SEEDS
        or not all(isinstance(s, int) and not isinstance(s, bool) and 0 <= s < 2**32 for s in v)
    ):
        raise InputError(
            f"{where}: {key} must be a count or a non-empty list of at most {MAX_SEEDS} integer "
            f"seeds in [0, 2**32), got {show(v)}"
        )
    if len(set(v)) != len(v):
        raise InputError(f"{where}: {key} repeats a seed: {show(v)}")
    return tuple(int(s) for s in v)
