"""Map readers and writers: ``.npy``, ``.npz``, MovingAI ``.3dmap`` and ``.3dmap.3dscen``.

Conventions (DESIGN §1): an occupancy array is ``bool[X, Y, Z]`` with **True = blocked**.
The paper stores ``0 = obstacle, 1 = free``; the NumPy loaders take that convention only
when asked with ``free_is_one=True``.

Every reader raises ``ValueError`` (or ``TypeError`` for a wrong dtype) with one line that
says what was wrong, where (file and, for the text formats, the line number) and what is
allowed.

MovingAI formats (Brewer & Sturtevant, SoCS 2018):

* ``.3dmap``: a header line ``voxel X Y Z``, then one blocked voxel ``x y z`` per line
  (0-based);
* ``.3dmap.3dscen``: a line ``version 1``, the map name, then one problem per line,
  ``sx sy sz gx gy gz optimal_cost ratio`` (costs for 26 moves of length 1/√2/√3 under the
  ``strict`` corner rule).
"""

from __future__ import annotations

import io
import math
import os
import re
import zipfile
from collections.abc import Iterable
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from ..errors import InputError, show
from ..provenance import input_file, read_text_input, write_bytes_atomic, write_text_atomic
from ..world import as_occupancy, check_cell, parse_cell

__all__ = [
    "MapData",
    "Scenario",
    "MAP_SUFFIXES",
    "load_npy",
    "load_npz",
    "load_3dmap",
    "save_3dmap",
    "load_3dscen",
    "save_3dscen",
    "file_suffix",
    "save_map",
    "default_endpoint",
    "default_endpoints",
]

#: The suffixes :func:`load_map` and :func:`save_map` understand.
MAP_SUFFIXES: tuple[str, ...] = (".npy", ".npz", ".3dmap")

PathLike = str | os.PathLike


class MapData(NamedTuple):
    """A loaded map: its name, occupancy and, when the source stores them, start and goal."""

    name: str  # a built-in name, or the file name
    occupancy: np.ndarray  # bool[X, Y, Z], True = blocked
    start: np.ndarray | None  # int32[3], or None when the source has none
    goal: np.ndarray | None  # int32[3], or None when the source has none


class Scenario(NamedTuple):
    """One problem of a MovingAI ``.3dscen`` file."""

    start: np.ndarray  # int32[3]
    goal: np.ndarray  # int32[3]
    optimal_cost: float  # the benchmark's optimal path cost (26 moves, strict rule)
    ratio: float  # the benchmark's difficulty ratio (optimal cost / heuristic)


# --------------------------------------------------------------------------- NumPy files


def _check_header(where: str, shape: tuple[int, ...], dtype: np.dtype) -> None:
    """Refuse, before anything is allocated, an array whose header declares more cells or
    memory than a map can have: the array itself plus what the map costs once
    (:func:`~tgaco_jax.memory.map_bytes`), against :func:`~tgaco_jax.memory.available_bytes`."""
    from ..memory import available_bytes, check_memory, map_bytes

    n = 1
    for v in shape:
        n *= int(v)
    if len(shape) == 3 and n > _MAX_CELLS:
        raise InputError(
            f"{where}: map size {tuple(int(v) for v in shape)} is too large; at most {_MAX_CELLS} cells"
        )
    if len(shape) == 3:
        check_memory(
            f"{where}: a map of {'x'.join(str(int(v)) for v in shape)} cells ({dtype})",
            n * dtype.itemsize + map_bytes(shape),
            available_bytes(),
            explicit=False,
        )


def _npy_header(f, where: str, size: int | None = None) -> tuple[tuple[int, ...], np.dtype] | None:
    """``(shape, dtype)`` from the header of the ``.npy`` stream ``f`` (at its start), or
    ``None`` when the header is unreadable (the loader then says why). ``size``: the
    stream's length, when known; bytes after the array are refused (never ignored)."""
    fmt = np.lib.format
    try:
        version = fmt.read_magic(f)
        if version == (1, 0):
            shape, _, dtype = fmt.read_array_header_1_0(f)
        else:
            shape, _, dtype = fmt.read_array_header_2_0(f)
        shape = tuple(int(v) for v in shape)
        dtype = np.dtype(dtype)
    except (ValueError, OSError, EOFError, SyntaxError, TypeError, OverflowError):
        return None
    if size is not None and not dtype.hasobject and all(v >= 0 for v in shape):
        n = 1
        for v in shape:
            n *= v
        extra = size - f.tell() - n * dtype.itemsize
        if extra > 0:
            raise InputError(
                f"{where}: holds {extra} bytes after its {'x'.join(map(str, shape))} array; "
                "a .npy file is one array and nothing else"
            )
    return shape, dtype


def load_npy(
    path: PathLike, *, free_is_one: bool = False, threshold: float | None = None
) -> np.ndarray:
    """Read a ``.npy`` occupancy array, ``bool[X, Y, Z]`` (True = blocked).

    The header is read first: a map larger than memory allows is refused before any of it
    is allocated.

    Args:
      path: the file.
      free_is_one: the paper's convention (0 = obstacle, 1 = free) instead of ours.
      threshold: values ``>= threshold`` count as 1 (see :func:`~tgaco_jax.world.as_occupancy`).
    """
    p = input_file(path, "map file")
    try:
        with p.open("rb") as f:
            head = _npy_header(f, str(p), p.stat().st_size)
    except FileNotFoundError:
        raise InputError(f"{p}: file not found") from None
    except OSError as e:
        raise InputError(f"{p}: cannot read the file ({e.strerror or e})") from None
    if head is not None:
        _check_header(str(p), *head)
    try:
        a = np.load(p, allow_pickle=False)
    except FileNotFoundError:
        raise InputError(f"{p}: file not found") from None
    except (ValueError, OSError, EOFError, TypeError, OverflowError) as e:
        raise InputError(f"{p}: not a readable .npy array without pickles ({e})") from None
    except MemoryError:
        raise InputError(f"{p}: the array does not fit in memory") from None
    if not isinstance(a, np.ndarray):
        raise InputError(f"{p}: expected a single .npy array, got {type(a).__name__}")
    return as_occupancy(a, name=str(p), free_is_one=free_is_one, threshold=threshold)


def _unpack_bits(npz, where: str) -> np.ndarray:
    """The packed form of the built-in files: ``occupancy_bits`` (np.packbits) and ``shape``."""
    raw_shape = np.asarray(_member(npz, "shape", where)).ravel()
    if raw_shape.dtype.kind not in "iu" or raw_shape.size != 3 or (raw_shape < 1).any():
        raise InputError(
            f"{where}: 'shape' must hold three positive integers, got {show(raw_shape[:4])}"
        )
    shape = tuple(int(v) for v in raw_shape)
    _check_header(f"{where}: occupancy_bits", shape, np.dtype(bool))
    bits = np.asarray(_member(npz, "occupancy_bits", where))
    n = shape[0] * shape[1] * shape[2]
    if bits.dtype != np.uint8 or bits.ndim != 1 or bits.size != (n + 7) // 8:
        raise InputError(
            f"{where}: 'occupancy_bits' must be uint8[{(n + 7) // 8}] for shape {shape}, "
            f"got {bits.dtype}{list(bits.shape)}"
        )
    return np.unpackbits(bits, count=n).astype(bool).reshape(shape)


def _member(npz, key: str, where: str) -> np.ndarray:
    """The array ``key`` of an open ``.npz``, its header checked against memory first."""
    try:
        info = npz.zip.getinfo(f"{key}.npy")
        with npz.zip.open(info) as f:
            head = _npy_header(f, f"{where}: {key}", info.file_size)
    except (KeyError, OSError, EOFError, zipfile.BadZipFile, RuntimeError, NotImplementedError):
        head = None
    if head is not None:
        _check_header(f"{where}: {key}", *head)
    try:
        return npz[key]
    except (ValueError, TypeError, OverflowError, OSError, EOFError, zipfile.BadZipFile) as e:
        raise InputError(f"{where}: cannot read the array {key!r} ({e})") from None


def _optional_cell(npz, key: str, occ: np.ndarray, where: str) -> np.ndarray | None:
    if key not in npz.files:
        return None
    what = f"{where}: {key}"
    try:
        cell = parse_cell(np.asarray(_member(npz, key, where)), what=what)
    except OverflowError:
        raise InputError(f"{what}: coordinates out of the int32 range: {npz[key]!r}") from None
    return check_cell(occ, cell, what=what)


def load_npz(
    path: PathLike, *, free_is_one: bool = False, threshold: float | None = None
) -> MapData:
    """Read a ``.npz`` map.

    The occupancy is the array ``occupancy``, or the packed pair ``occupancy_bits`` +
    ``shape`` of the built-in files, or else the single array of the file. Optional arrays
    ``start`` and ``goal`` (three integers, checked to be inside the map and free) and
    ``name`` (a string) are read when present.

    Args:
      path: the file.
      free_is_one: the paper's convention (0 = obstacle, 1 = free) instead of ours.
      threshold: values ``>= threshold`` count as 1 (see :func:`~tgaco_jax.world.as_occupancy`).
    """
    p = input_file(path, "map file")
    where = str(p)
    try:
        npz = np.load(p, allow_pickle=False)
    except FileNotFoundError:
        raise InputError(f"{p}: file not found") from None
    except (ValueError, OSError, EOFError, zipfile.BadZipFile) as e:
        raise InputError(f"{p}: not a readable .npz archive ({e})") from None
    if not isinstance(npz, np.lib.npyio.NpzFile):
        raise InputError(f"{p}: expected a .npz archive, found a single .npy array")
    with npz:
        keys = list(npz.files)
        names = npz.zip.namelist() if npz.zip is not None else []
        if len(set(names)) != len(names):
            dup = next(n for n in names if names.count(n) > 1)
            raise InputError(
                f"{p}: holds the member {dup!r} more than once; which one is the map is ambiguous"
            )
        try:
            if "occupancy" in keys:
                raw = _member(npz, "occupancy", where)
            elif "occupancy_bits" in keys and "shape" in keys:
                raw = _unpack_bits(npz, where)
            elif len(keys) == 1:
                raw = _member(npz, keys[0], where)
            else:
                raise InputError(
                    f"{p}: no 'occupancy' array among {show(keys[:8])}; store the map as "
                    "'occupancy' (or as the only array of the file)"
                )
        except ValueError as e:
            if str(e).startswith(where):
                raise
            raise InputError(f"{p}: cannot read the occupancy array ({e})") from None
        except (OSError, EOFError, zipfile.BadZipFile) as e:
            raise InputError(f"{p}: cannot read the occupancy array ({e})") from None
        except MemoryError:
            raise InputError(f"{p}: the occupancy array does not fit in memory") from None
        occ = as_occupancy(raw, name=where, free_is_one=free_is_one, threshold=threshold)
        start = _optional_cell(npz, "start", occ, where)
        goal = _optional_cell(npz, "goal", occ, where)
        name = _stored_name(npz, where) if "name" in keys else p.name
    return MapData(name=name, occupancy=occ, start=start, goal=goal)


def _stored_name(npz, where: str) -> str:
    """The ``name`` of a ``.npz`` map: one line of printable text (a 0-d string array, or
    UTF-8 bytes), else an error; never shown as ``b'…'`` or ``['a' 'b']``."""
    a = np.asarray(_member(npz, "name", where))
    if a.ndim != 0 or a.dtype.kind not in "US":
        raise InputError(
            f"{where}: 'name' must be a single string, got a {a.dtype} array of shape {a.shape}"
        )
    v = a.item()
    if isinstance(v, bytes):
        try:
            v = v.decode("utf-8")
        except UnicodeDecodeError:
            raise InputError(f"{where}: 'name' is not UTF-8 text") from None
    if not v.strip() or not v.isprintable():
        raise InputError(
            f"{where}: 'name' must be one non-empty line of printable text, got {show(v[:60])}"
        )
    return v


# --------------------------------------------------------------------------- MovingAI .3dmap

#: An integer field: ASCII digits, at most 18 (every value fits in int64; a longer one is
#: out of range, and Python's int() is never asked to convert thousands of digits).
_INT = r"[+-]?[0-9]{1,18}"
_INT32_MAX = 2**31 - 1
_MAX_CELLS = 2**31  # 2 GiB of bool: far beyond any map this project plans on
#: Fields are separated by spaces and tabs; a line may end in a carriage return (CRLF).
_SP = r"[ \t]"
_VOXEL_LINE = re.compile(rf"{_SP}*({_INT}){_SP}+({_INT}){_SP}+({_INT}){_SP}*\r?")
_HEADER = re.compile(rf"{_SP}*voxel{_SP}+({_INT}){_SP}+({_INT}){_SP}+({_INT}){_SP}*\r?")
_BLANK = " \t\r"


def _read_lines(path: PathLike) -> list[str]:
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
    lines = _read_lines(p)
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
    if shape[0] * shape[1] * shape[2] > _MAX_CELLS:
        raise InputError(f"{p}:1: map size {shape} is too large; at most {_MAX_CELLS} cells")
    from ..memory import available_bytes, check_memory, map_bytes

    # before anything of the map's size is allocated: the map and its legal-move mask
    check_memory(
        f"{p}:1: a map of {'x'.join(map(str, shape))} cells",
        map_bytes(shape),
        available_bytes(),
        explicit=False,
    )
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
_FLOAT = r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?"


def load_3dscen(path: PathLike, *, shape: Iterable[int] | None = None) -> list[Scenario]:
    """Read a MovingAI ``.3dmap.3dscen`` file into a list of :class:`Scenario`.

    Args:
      path: the file: ``version 1``, the map name, then ``sx sy sz gx gy gz optimal_cost
        ratio`` per line. Blank lines are skipped.
      shape: when given, the map shape ``(X, Y, Z)``; every start and goal must lie inside.

    A malformed file raises ``ValueError`` naming the file and the line number.
    """
    p = Path(path)
    lines = _read_lines(p)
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


# --------------------------------------------------------------------------- dispatch


def file_suffix(p: Path) -> str:
    """The map format a path names by its ending (``.3dscen`` for ``*.3dmap.3dscen``)."""
    name = p.name.lower()
    if name.endswith(".3dscen"):
        return ".3dscen"
    return p.suffix.lower()


def save_map(
    path: PathLike,
    occupancy,
    start=None,
    goal=None,
    *,
    name: str | None = None,
) -> None:
    """Write a map, the format chosen by the suffix of ``path`` (``.npy``, ``.npz``, ``.3dmap``).

    ``.npz`` stores ``occupancy`` (bool, True = blocked, compressed) and, when given,
    ``start``, ``goal`` (int32[3]) and ``name``. ``.npy`` and ``.3dmap`` hold the occupancy
    only: there ``start``, ``goal`` and ``name`` are not stored (a reader gets ``None``
    and falls back to :func:`default_endpoints`). Given endpoints are checked to be inside
    the map and free in every format.
    """
    p = Path(path)
    suffix = file_suffix(p)
    if suffix not in MAP_SUFFIXES:
        raise InputError(
            f"{p}: unknown map file suffix {p.suffix!r}; allowed: {', '.join(MAP_SUFFIXES)}"
        )
    occ = as_occupancy(occupancy, name=str(p))
    s = None if start is None else check_cell(occ, start, what=f"{p}: start")
    g = None if goal is None else check_cell(occ, goal, what=f"{p}: goal")
    if suffix == ".npy":
        buf = io.BytesIO()
        np.save(buf, occ, allow_pickle=False)
        write_bytes_atomic(p, buf.getvalue())
    elif suffix == ".3dmap":
        save_3dmap(p, occ)
    else:
        # Any, not np.ndarray: mypy checks a ** dict against savez's `allow_pickle: bool` too
        arrays: dict[str, Any] = {"occupancy": occ}
        if s is not None:
            arrays["start"] = s
        if g is not None:
            arrays["goal"] = g
        if name is not None:
            arrays["name"] = np.array(str(name))
        buf = io.BytesIO()  # a file object: np.savez would append '.npz' to other names
        np.savez_compressed(buf, **arrays)
        write_bytes_atomic(p, buf.getvalue())


def default_endpoint(occupancy, what: str) -> np.ndarray:
    """The default ``"start"`` (the corner ``(0, 0, 0)``) or ``"goal"`` (the opposite corner),
    ``int32[3]``. Raises ``ValueError`` when that corner is blocked, suggesting to pass the
    endpoint explicitly."""
    occ = as_occupancy(occupancy)
    if what not in ("start", "goal"):
        raise InputError(f"an endpoint is 'start' or 'goal', got {show(what)}")
    c = np.zeros(3, np.int32) if what == "start" else np.array(occ.shape, np.int32) - 1
    if occ[tuple(c)]:
        raise InputError(
            f"default {what} corner {tuple(int(v) for v in c)} is blocked; "
            f"choose a free {what} with --{what} ({what}= in the API)"
        )
    return c


def default_endpoints(occupancy) -> tuple[np.ndarray, np.ndarray]:
    """The default start and goal: the corner ``(0, 0, 0)`` and the opposite corner.

    Returns ``(start, goal)``, each ``int32[3]``. Raises ``ValueError`` when either corner
    is blocked, suggesting to pass the endpoints explicitly.
    """
    return default_endpoint(occupancy, "start"), default_endpoint(occupancy, "goal")
