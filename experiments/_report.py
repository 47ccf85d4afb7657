"""What the experiment scripts share to report their results: statistics, formatting,
markdown tables, the results JSON with its environment block, and prose from templates.

Prose that describes results is written by :func:`fill` / :func:`fill_rows`: a ``str.format``
template filled from the measured rows (``None`` and NaN print as :data:`MISSING`), and every
comparison in it ("12.3 % above", "4× faster") is computed by :func:`above_below` or
:func:`faster_slower` from the numbers, never written by hand.
"""

from __future__ import annotations

import json
import math
import re
import shlex
import string
import sys
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from tgaco_jax.provenance import environment, write_text_atomic

__all__ = [
    "MISSING",
    "above_below",
    "clean",
    "command_line",
    "env_line",
    "env_table",
    "faster_slower",
    "fill",
    "fill_rows",
    "finite",
    "json_text",
    "md_table",
    "mean_std",
    "num",
    "pct",
    "pm",
    "span",
    "write_results_json",
]

#: What a missing number (``None``, NaN) prints as.
MISSING = "—"
NAN_PAIR = (math.nan, math.nan)


# --------------------------------------------------------------------------- statistics


def finite(v: Any) -> float | None:
    """``float(v)``, or ``None`` when it is not finite (inf, NaN)."""
    v = float(v)
    return v if math.isfinite(v) else None


def mean_std(values: Iterable[Any], empty: Any = NAN_PAIR) -> Any:
    """Mean and sample standard deviation (0 for one value) of the values that are not None;
    ``empty`` (NaN, NaN by default) when there is none."""
    a = np.asarray([v for v in values if v is not None], dtype=np.float64)
    if a.size == 0:
        return empty
    return float(a.mean()), float(a.std(ddof=1)) if a.size > 1 else 0.0


# --------------------------------------------------------------------------- formatting


def _missing(v: Any) -> bool:
    return v is None or (isinstance(v, float | np.floating) and math.isnan(v))


def num(v: float | None, nd: int = 3, missing: str = MISSING) -> str:
    """``v`` with ``nd`` decimals; ``missing`` for None, NaN or inf."""
    return missing if v is None or not math.isfinite(v) else f"{v:.{nd}f}"


def pm(ms: Sequence[float] | None, nd: int = 2, *, hide_zero_std: bool = False) -> str:
    """``mean ± std`` with ``nd`` decimals (the mean alone when the std is 0 and
    ``hide_zero_std``); :data:`MISSING` for no value or a non-finite mean."""
    if ms is None or not math.isfinite(ms[0]):
        return MISSING
    m, s = ms
    return f"{m:.{nd}f}" if hide_zero_std and not s > 0 else f"{m:.{nd}f} ± {s:.{nd}f}"


def pct(v: float | None, nd: int = 1, signed: bool = False) -> str:
    """A percentage (``+1.5 %`` when ``signed``); :data:`MISSING` for None."""
    if _missing(v):
        return MISSING
    return f"{v:+.{nd}f} %" if signed else f"{v:.{nd}f} %"


def span(values: Iterable[float | None], fmt: str = ".0f", unit: str = "") -> str:
    """``lo–hi`` of the values that are not missing (one number when they are equal)."""
    vs = [v for v in values if not _missing(v)]
    if not vs:
        return MISSING
    lo, hi = f"{min(vs):{fmt}}", f"{max(vs):{fmt}}"
    return f"{lo}{unit}" if lo == hi else f"{lo}–{hi}{unit}"


def above_below(value: float, ref: float, nd: int = 0, what: str = "") -> str:
    """``value`` against ``ref`` as words computed from them: "12 % above", "3 % below",
    "equal to" (with ``what``: "12 % above what")."""
    d = 100.0 * (value / ref - 1.0)
    word = "equal to" if round(d, nd) == 0 else f"{abs(d):.{nd}f} % {'above' if d > 0 else 'below'}"
    return f"{word} {what}".rstrip()


def faster_slower(t: float, ref: float, nd: int = 0) -> str:
    """How a time ``t`` compares with ``ref``: "4× faster", "2× slower", "as fast"."""
    if t == ref:
        return "as fast"
    return f"{ref / t:.{nd}f}× faster" if t < ref else f"{t / ref:.{nd}f}× slower"


class _Formatter(string.Formatter):
    """``str.format`` where ``None`` and NaN print as :data:`MISSING` whatever the spec."""

    def format_field(self, value: Any, format_spec: str) -> str:
        return MISSING if _missing(value) else super().format_field(value, format_spec)


_FORMATTER = _Formatter()


def fill(template: str, row: Mapping[str, Any] | None = None, /, **values: Any) -> str:
    """``template`` (a ``str.format`` string) filled from a measured ``row`` and ``values``."""
    return _FORMATTER.vformat(template, (), {**(row or {}), **values})


def fill_rows(template: str, rows: Iterable[Mapping[str, Any]], sep: str = "; ") -> str:
    """``template`` filled once per row, joined by ``sep``."""
    return sep.join(fill(template, r) for r in rows)


# --------------------------------------------------------------------------- markdown


def _line(cells: Iterable[Any]) -> str:
    return "|" + "|".join(f" {c} " if c != "" else " " for c in cells) + "|"


def md_table(header: Sequence[Any], rows: Iterable[Sequence[Any]], align: str = "") -> list[str]:
    """A markdown table: the header, the rule (``align``: one ``l`` or ``r`` a column, ``l``
    where it is short) and a line a row (an empty cell is one space)."""
    rule = "|" + "".join("---:|" if a == "r" else "---|" for a in align.ljust(len(header), "l"))
    return [_line(header), rule, *(_line(r) for r in rows)]


def env_line(env: Mapping[str, Any]) -> str:
    """The environment block of a results file in one sentence."""
    return fill(
        "Environment: tgaco-jax {tgaco_jax}, jax {jax} / jaxlib {jaxlib}, numpy {numpy}, "
        "Python {python}, {platform}, {processor}, {cpu_count} cores, devices {devices}.",
        env,
    )


def env_table(env: Mapping[str, Any]) -> list[str]:
    """The environment block of a results file as a key | value table."""
    return md_table(
        ("key", "value"),
        [(k, ", ".join(v) if isinstance(v, list) else v) for k, v in env.items()],
    )


def command_line(script: str, argv: Sequence[str] | None) -> str:
    """The command that ran ``experiments/<script>`` with ``argv`` (``sys.argv`` when None)."""
    shown = sys.argv[1:] if argv is None else list(argv)
    return shlex.join(["python", f"experiments/{script}", *shown])


# --------------------------------------------------------------------------- JSON


def clean(v: Any, keep_inf: bool = False) -> Any:
    """``v`` ready for ``json.dumps``: NumPy values as Python ones, paths as strings, NaN as
    ``None``, inf as ``None`` (or the strings ``"inf"``/``"-inf"`` with ``keep_inf``)."""
    if isinstance(v, dict):
        return {str(k): clean(x, keep_inf) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [clean(x, keep_inf) for x in v]
    if isinstance(v, np.ndarray):
        return clean(v.tolist(), keep_inf)
    if isinstance(v, np.generic):
        return clean(v.item(), keep_inf)
    if isinstance(v, Path):
        return str(v)
    if isinstance(v, float) and not math.isfinite(v):
        return ("inf" if v > 0 else "-inf") if keep_inf and not math.isnan(v) else None
    return v


_SCALAR = r"(?:-?[0-9][-+0-9.eE]*|null|true|false|\"(?:inf|-inf)\")"
_FLAT_LIST = re.compile(rf"\[\s*{_SCALAR}(?:\s*,\s*{_SCALAR})*\s*\]")


def json_text(
    doc: Mapping[str, Any],
    *,
    indent: int = 2,
    keep_inf: bool = False,
    one_line: str | None = None,
) -> str:
    """Indented JSON with every list of plain values on one line (paths, histories); with
    ``one_line``, the items of ``doc[one_line]`` one per line instead (one run a line)."""
    doc = clean(dict(doc), keep_inf)
    items = doc.pop(one_line) if one_line else None
    text = json.dumps(doc, indent=indent, ensure_ascii=False, allow_nan=False)
    text = _FLAT_LIST.sub(
        lambda m: "[" + ", ".join(re.split(r"\s*,\s*", m[0][1:-1].strip())) + "]", text
    )
    if items is None:
        return text + "\n"
    pad = " " * indent
    body = ",\n".join(pad * 2 + json.dumps(r, ensure_ascii=False) for r in items)
    return text[:-2] + f',\n{pad}"{one_line}": [\n{body}\n{pad}]\n}}\n'


def write_results_json(
    path: str | Path, doc: dict[str, Any], *, env_key: str | None = "environment", **fmt: Any
) -> None:
    """Write a results file atomically, with the environment block (``tgaco_jax.provenance.
    environment()``) under ``env_key`` unless the document already has one; ``fmt`` goes to
    :func:`json_text`."""
    if env_key is not None and env_key not in doc:
        doc = {**doc, env_key: environment()}
    write_text_atomic(path, json_text(doc, **fmt))
