"""Map readers and writers: ``.npy`` and ``.npz`` here, MovingAI ``.3dmap`` and
``.3dmap.3dscen`` in :mod:`~tgaco_jax.maps.movingai` (re-exported), and :func:`save_map`,
which picks the format by the file's ending.

Conventions (DESIGN §1): an occupancy array is ``bool[X, Y, Z]`` with **True = blocked**.
The paper stores ``0 = obstacle, 1 = free``; the NumPy loaders take that convention only
when asked with ``free_is_one=True``.

Every reader raises ``ValueError`` (or ``TypeError`` for a wrong dtype) with one line that
says what was wrong, where (file and, for the text formats, the line number) and what is
allowed.
"""

from __future__ import annotations

import io
import os
import zipfile
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from ..errors import InputError, show
from ..memory import check_map_size
from ..provenance import input_file, write_bytes_atomic
from ..world import as_occupancy, check_cell, parse_cell
from .movingai import Scenario, load_3dmap, load_3dscen, save_3dmap, save_3dscen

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


# --------------------------------------------------------------------------- NumPy files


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
        check_map_size(str(p), *head)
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
    check_map_size(f"{where}: occupancy_bits", shape, np.dtype(bool))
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
        check_map_size(f"{where}: {key}", *head)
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
