"""MovingAI's voxel formats (Brewer & Sturtevant, SoCS 2018): read and write.

* ``.3dmap``: a header line ``voxel X Y Z``, then one blocked voxel ``x y z`` per line
  (0-based);
* ``.3dmap.3dscen``: a line ``version 1``, the map name, then one problem per line,
  ``sx sy sz gx gy gz optimal_cost ratio`` (costs for 26 moves of length 1/√2/√3 under the
  ``strict`` corner rule).

Every reader raises ``ValueError`` with one line naming the file, the line number and what
is allowed. Lines are split at ``\\n`` only, fields at spaces and tabs; every integer field
is read by :func:`int_field` (ASCII digits, at most 18), so no input reaches Python's
``int()`` with thousands of digits.
"""

from __future__ import annotations

import io
import math
import os
import re
from collections.abc import Iterable
from pathlib import Path
from typing import NamedTuple

import numpy as np

from ..errors import InputError
from ..memory import check_map_size
from ..provenance import read_text_input, write_text_atomic
from ..schema import FINITE_PATTERN, INT_PATTERN
from ..world import as_occupancy, parse_cell

__all__ = [
    "Scenario",
    "load_3dmap",
    "save_3dmap",
    "load_3dscen",
    "save_3dscen",
    "int_field",
    "read_lines",
]

PathLike = str | os.PathLike


class Scenario(NamedTuple):
    """One problem of a MovingAI ``.3dscen`` file."""

    start: np.ndarray  # int32[3]
    goal: np.ndarray  # int32[3]
    optimal_cost: float  # the benchmark's optimal path cost (26 moves, strict rule)
    ratio: float  # the benchmark's difficulty ratio (optimal cost / heuristic)


# --------------------------------------------------------------------------- MovingAI .3dmap

_INT = INT_PATTERN
_INT32_MAX = 2**31 - 1
#: Fields are separated by spaces and tabs; a line may end in a carriage return (CRLF).
_SP = r"[ \t]"
_VOXEL_LINE = re.compile(rf"{_SP}*({_INT}){_SP}+({_INT}){_SP}+({_INT}){_SP}*\r?")
_HEADER = re.compile(rf"{_SP}*voxel{_SP}+({_INT}){_SP}+({_INT}){_SP}+({_INT}){_SP}*\r?")
_BLANK = " \t\r"


def read_lines(path: PathLike) -> list[str]:
    """The lines of an ASCII text file, split at ``\\n`` only (a form feed or a group
    separator is a character of its line, never a line break that would shift the numbers)."""
    return read_text_input(path, "text file", encoding="ascii").split("\n")


def _shown(line: str) -> str:
    """A line of a file for a message: at most 60 characters, control characters escaped."""
    t = line.strip(_BLANK)
    return repr(t if len(t) <= 60 else t[:57] + "...")


def _fields(path, lineno: int, line: str, fields: str) -> list[str]:
    """The fields of a data line (split at spaces and tabs); a control character is an error
    that names it."""
    bad = next((ch for ch in line.rstrip("\r") if not (ch.isprintable() or ch == "\t")), None)
    if bad is not None:
        raise InputError(
            f"{path}:{lineno}: control character {bad!r} in {_shown(line)}; expected '{fields}' "
            "separated by spaces or tabs"
        )
    return line.split()


def int_field(part: str, path, lineno: int, fields: str, what: str = "") -> int:
    """One integer field of a text file: ASCII digits with an optional sign, at most 18 of
    them; anything else is one error naming the file, the line and what is allowed."""
    if re.fullmatch(_INT, part):
        return int(part)
    shown = part if len(part) <= 24 else part[:21] + "..."
    if re.fullmatch(r"[+-]?[0-9]+", part):
        raise InputError(
            f"{path}:{lineno}: {what}{shown!r} ({len(part.lstrip('+-'))} digits) is out of range; "
            f"expected '{fields}' with integers of at most 18 digits"
        )
    raise InputError(f"{path}:{lineno}: {what}{shown!r} is not an integer; expected '{fields}'")


def _field_error(path, lineno: int, line: str, fields: str, n: int) -> InputError:
    """The error for a data line that does not match the expected integer fields."""
    parts = _fields(path, lineno, line, fields)
    if len(parts) != n:
        return InputError(
            f"{path}:{lineno}: expected {n} fields '{fields}', got {len(parts)}: {_shown(line)}"
        )
    for part in parts:
        int_field(part, path, lineno, fields)
    return InputError(f"{path}:{lineno}: cannot parse {_shown(line)}; expected '{fields}'")


def load_3dmap(path: PathLike) -> np.ndarray:
    """Read a MovingAI ``.3dmap`` file into ``bool[X, Y, Z]`` (True = blocked).

    Blank lines are skipped. A malformed file raises ``ValueError`` naming the file and the
    line number: a bad header, a wrong field count, a non-integer, a voxel outside the
    declared size.
    """
    p = Path(path)
    lines = read_lines(p)
    if not lines or not lines[0].strip(_BLANK):
        raise InputError(f"{p}:1: empty first line; expected the header 'voxel X Y Z'")
    m = _HEADER.fullmatch(lines[0])
    if m is None:
        parts = _fields(p, 1, lines[0], "voxel X Y Z")
        if len(parts) == 4 and parts[0] == "voxel":
            for part in parts[1:]:
                int_field(part, p, 1, "voxel X Y Z")
        raise InputError(
            f"{p}:1: bad header {_shown(lines[0])}; expected 'voxel X Y Z' with three positive integers"
        )
    shape = tuple(int(v) for v in m.groups())
    if min(shape) < 1:
        raise InputError(f"{p}:1: map size {shape} must be three positive integers")
    # before anything of the map's size is allocated: the map and its legal-move mask
    check_map_size(f"{p}:1", shape)
    linenos: list[int] = []
    coords: list[tuple[str, ...]] = []
    for i, line in enumerate(lines[1:], start=2):
        mv = _VOXEL_LINE.fullmatch(line)
        if mv is None:
            if not line.strip(_BLANK):
                continue
            raise _field_error(p, i, line, "x y z", 3)
        linenos.append(i)
        coords.append(mv.groups())
    occ = np.zeros(shape, dtype=bool)
    if not coords:
        return occ
    v = np.array(coords, dtype=np.int64)  # (N, 3); every field has at most 18 digits
    out = ((v < 0) | (v >= np.array(shape))).any(axis=1)
    if out.any():
        k = int(np.argmax(out))
        raise InputError(
            f"{p}:{linenos[k]}: voxel {tuple(int(c) for c in v[k])} is outside the declared size "
            f"{shape}; allowed: 0 <= x < {shape[0]}, 0 <= y < {shape[1]}, 0 <= z < {shape[2]}"
        )
    occ[v[:, 0], v[:, 1], v[:, 2]] = True
    return occ


def save_3dmap(path: PathLike, occupancy) -> None:
    """Write ``occupancy`` (``bool[X, Y, Z]``, True = blocked) as a MovingAI ``.3dmap``.

    The blocked voxels are listed in row-major order (x, then y, then z).
    """
    p = Path(path)
    occ = as_occupancy(occupancy, name=str(p))
    X, Y, Z = occ.shape
    cells = np.argwhere(occ)  # (N, 3)
    buf = io.StringIO()
    buf.write(f"voxel {X} {Y} {Z}\n")
    if len(cells):
        np.savetxt(buf, cells, fmt="%d", delimiter=" ")
    write_text_atomic(p, buf.getvalue())


# --------------------------------------------------------------------------- MovingAI .3dscen

_SCEN_FIELDS = "sx sy sz gx gy gz optimal_cost ratio"
_FLOAT = FINITE_PATTERN


def load_3dscen(path: PathLike, *, shape: Iterable[int] | None = None) -> list[Scenario]:
    """Read a MovingAI ``.3dmap.3dscen`` file into a list of :class:`Scenario`.

    Args:
      path: the file: ``version 1``, the map name, then ``sx sy sz gx gy gz optimal_cost
        ratio`` per line. Blank lines are skipped.
      shape: when given, the map shape ``(X, Y, Z)``; every start and goal must lie inside.

    A malformed file raises ``ValueError`` naming the file and the line number.
    """
    p = Path(path)
    lines = read_lines(p)
    if not lines or _fields(p, 1, lines[0], "version 1") != ["version", "1"]:
        raise InputError(
            f"{p}:1: bad header {_shown(lines[0]) if lines else ''}; expected 'version 1'"
        )
    if len(lines) < 2 or not lines[1].strip(_BLANK):
        raise InputError(f"{p}:2: missing map name; expected the name of the .3dmap file")
    lim = None if shape is None else np.array([int(v) for v in shape], dtype=np.int64)
    out: list[Scenario] = []
    for i, line in enumerate(lines[2:], start=3):
        parts = _fields(p, i, line, _SCEN_FIELDS)
        if not parts:
            continue
        if len(parts) != 8:
            raise InputError(
                f"{p}:{i}: expected 8 fields '{_SCEN_FIELDS}', got {len(parts)}: {_shown(line)}"
            )
        c = [int_field(part, p, i, _SCEN_FIELDS, "coordinate ") for part in parts[:6]]
        costs = []
        for what, part in zip(("optimal cost", "ratio"), parts[6:], strict=True):
            shown = part if len(part) <= 24 else part[:21] + "..."
            v = float(part) if len(part) <= 64 and re.fullmatch(_FLOAT, part) else math.nan
            if not math.isfinite(v):
                raise InputError(
                    f"{p}:{i}: {what} {shown!r} is not a finite number; expected '{_SCEN_FIELDS}'"
                )
            if v < 0:
                raise InputError(
                    f"{p}:{i}: {what} {shown!r} is negative; a path cost and its ratio are >= 0"
                )
            costs.append(v)
        if costs[0] < 1.0 and c[:3] != c[3:]:  # two cells are at least one move apart
            raise InputError(
                f"{p}:{i}: optimal cost {parts[6]!r} is below 1, the length of one move; a path "
                "between two different cells costs at least 1"
            )
        if any(abs(v) > _INT32_MAX for v in c):
            raise InputError(f"{p}:{i}: coordinate out of the int32 range in {line.strip()!r}")
        ca = np.array(c, dtype=np.int64)
        if lim is not None:
            for what, cell in (("start", ca[:3]), ("goal", ca[3:])):
                if np.any(cell < 0) or np.any(cell >= lim):
                    raise InputError(
                        f"{p}:{i}: {what} {tuple(int(v) for v in cell)} is outside the map of "
                        f"shape {tuple(int(v) for v in lim)}"
                    )
        out.append(
            Scenario(
                start=ca[:3].astype(np.int32),
                goal=ca[3:].astype(np.int32),
                optimal_cost=costs[0],
                ratio=costs[1],
            )
        )
    return out


def save_3dscen(path: PathLike, map_name: str, scenarios: Iterable[Scenario]) -> None:
    """Write ``scenarios`` as a MovingAI ``.3dmap.3dscen`` file for the map ``map_name``."""
    p = Path(path)
    if not map_name or any(ch in map_name for ch in "\r\n"):
        raise InputError(f"{p}: map name must be one non-empty line, got {map_name!r}")
    lines = [f"version 1\n{map_name}\n"]
    for k, s in enumerate(scenarios):
        a = parse_cell(s.start, what=f"scenario {k} start")
        b = parse_cell(s.goal, what=f"scenario {k} goal")
        lines.append(
            f"{a[0]} {a[1]} {a[2]} {b[0]} {b[1]} {b[2]} "
            f"{float(s.optimal_cost):.8f} {float(s.ratio):.3f}\n"
        )
    write_text_atomic(p, "".join(lines))
