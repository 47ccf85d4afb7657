"""One memory estimate for every planner and batch, checked before anything big is allocated.

:func:`run_bytes` is the memory of one colony run (the ants' carried state, their draws,
the pheromone, the best path, the per-iteration statistics); :func:`map_bytes` what a map
costs once (occupancy, legal-move mask, the geodesic field of TGACO-plus and its
temporaries); :func:`exact_bytes` the bound of A* and the exact optimum (every state). A plan, a
sweep and a tune call :func:`check_memory` with the sum before they compile: above the
budget (default :func:`available_bytes`, the memory the machine has free) the call is one
:class:`~tgaco_jax.errors.InputError` that says how much is needed and which setting would fit.
"""

from __future__ import annotations

import os

import numpy as np

from .errors import InputError
from .exact.status import ENTRY_BYTES, PAGE, STATE_BYTES
from .sizes import cell_class, size_of

#: Default memory budget of one batched chunk of a sweep or tune, MiB (all devices together).
DEFAULT_BUDGET_MB = 2048

__all__ = [
    "available_bytes",
    "run_bytes",
    "map_bytes",
    "check_map_size",
    "MAX_CELLS",
    "exact_bytes",
    "search_bytes",
    "memory_message",
    "budget_bytes",
    "check_memory",
    "fmt_bytes",
]


def _meminfo_available() -> int | None:
    """``MemAvailable`` of ``/proc/meminfo`` in bytes, else ``None``."""
    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return None


def _read_int(path: str) -> int | None:
    """The integer a one-line control file holds (``max`` or unreadable: ``None``)."""
    try:
        with open(path, encoding="ascii") as f:
            text = f.read(64).strip()
    except OSError:
        return None
    return int(text) if text.isdigit() else None


def _cgroup_room() -> int | None:
    """What this process's memory cgroup still allows (limit minus usage), else ``None``.

    cgroup v2 (``memory.max`` - ``memory.current``) and v1 (``memory.limit_in_bytes`` -
    ``memory.usage_in_bytes``), found through ``/proc/self/cgroup``; v1's "no limit" is a
    number near 2**63, which counts as none."""
    try:
        with open("/proc/self/cgroup", encoding="ascii") as f:
            lines = f.read().splitlines()
    except OSError:
        return None
    rooms = []
    for line in lines:
        parts = line.split(":", 2)
        if len(parts) != 3:
            continue
        _, ctrl, rel = parts
        rel = rel.lstrip("/")
        if ctrl == "":
            files = [(f"/sys/fs/cgroup/{rel}", "memory.max", "memory.current")]
        elif "memory" in ctrl.split(","):
            files = [
                (f"/sys/fs/cgroup/memory/{rel}", "memory.limit_in_bytes", "memory.usage_in_bytes"),
                ("/sys/fs/cgroup/memory", "memory.limit_in_bytes", "memory.usage_in_bytes"),
            ]
        else:
            continue
        for base, lim_name, use_name in files:
            lim = _read_int(f"{base.rstrip('/')}/{lim_name}")
            if lim is None or lim >= 2**62:
                continue
            use = _read_int(f"{base.rstrip('/')}/{use_name}") or 0
            rooms.append(max(lim - use, 0))
            break
    return min(rooms) if rooms else None


def _address_space_room() -> int | None:
    """What ``RLIMIT_AS`` (``ulimit -v``) still allows this process: the soft limit minus the
    address space in use (``VmSize``), else ``None`` when there is no limit."""
    try:
        import resource

        soft, _ = resource.getrlimit(resource.RLIMIT_AS)
    except (ImportError, OSError, ValueError):
        return None
    if soft == resource.RLIM_INFINITY or soft < 0:
        return None
    used = 0
    try:
        with open("/proc/self/status", encoding="ascii") as f:
            for line in f:
                if line.startswith("VmSize:"):
                    used = int(line.split()[1]) * 1024
                    break
    except (OSError, ValueError, IndexError):
        pass
    return max(int(soft) - used, 0)


def available_bytes() -> int:
    """The memory a new allocation can have: the tightest of ``MemAvailable``
    (``/proc/meminfo``), what the memory cgroup still allows (v1 or v2) and what
    ``RLIMIT_AS`` still allows; without ``/proc``, the physical memory, else 8 GiB."""
    rooms = [
        r for r in (_meminfo_available(), _cgroup_room(), _address_space_room()) if r is not None
    ]
    if rooms:
        return min(rooms)
    try:
        return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return 8 * 2**30


def fmt_bytes(n: float) -> str:
    """``n`` bytes for a person: ``"512 MiB"``, ``"7.6 GiB"``, ``"1.0 TiB"``."""
    for unit, size in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20)):
        if n >= size:
            return f"{n / size:.1f} {unit}" if n < 100 * size else f"{n / size:.0f} {unit}"
    return f"{n / 2**10:.0f} KiB"


def _run_terms(shape, config) -> tuple[int, int, int]:
    """``(per ant, per iteration, fixed)`` bytes of one colony run (the engine's own count)."""
    # imported here: the memory checks of the CLI's input validation need no JAX
    from .engine.colony import make_colony

    per_ant, per_iter, fixed = make_colony(config, size_of(shape)).memory
    return per_ant, per_iter, fixed


def run_bytes(shape, config) -> int:
    """An upper estimate of the device memory of one colony run on a map of ``shape``."""
    per_ant, per_iter, fixed = _run_terms(shape, config)
    return config.n_ants * per_ant + config.n_iters * per_iter + fixed


#: The most cells a map may have: 2 GiB of bool, far beyond any map this project plans on.
MAX_CELLS = 2**31


def check_map_size(where: str, shape, dtype=bool) -> None:
    """Refuse, before anything is allocated, a map whose file declares more cells than
    :data:`MAX_CELLS` or more memory than is available: the array of ``dtype`` itself plus
    what the map costs once (:func:`map_bytes`). Any other shape is left to the loader."""
    if len(shape) != 3:
        return
    n = int(np.prod([int(v) for v in shape], dtype=object))
    if n > MAX_CELLS:
        raise InputError(
            f"{where}: map size {tuple(int(v) for v in shape)} is too large; at most {MAX_CELLS} cells"
        )
    check_memory(
        f"{where}: a map of {'x'.join(str(int(v)) for v in shape)} cells ({np.dtype(dtype)})",
        n * np.dtype(dtype).itemsize + map_bytes(shape),
        available_bytes(),
        explicit=False,
    )


def map_bytes(shape, *, geodesic: bool = False) -> int:
    """The host and device memory a map costs once: occupancy and legal-move mask and their
    temporaries (12 B a cell), with the geodesic field and its wavefront 40 B a cell more,
    and the device world's copy padded to its size class (4 B a cell of the class; the
    field's 4 B and its padded host copy's 4 B more)."""
    n = int(np.prod(shape))
    return n * (12 + (40 if geodesic else 0)) + 4 * cell_class(n) * (3 if geodesic else 1)


def search_bytes(states: int, entries: int | None = None) -> int:
    """The memory of a compiled exact search (:mod:`tgaco_jax.exact`) that touches
    ``states`` states and holds ``entries`` heap entries (default: as many): 16 B a state of
    its store (g and parent), 24 B an entry, 4 B a page of :data:`~tgaco_jax.exact.status.PAGE`
    states for its page table."""
    entries = states if entries is None else entries
    return states * STATE_BYTES + entries * ENTRY_BYTES + 4 * -(-states // PAGE)


def exact_bytes(shape, algorithm: str) -> int:
    """The bound an exact search states before it runs: every state of the map touched
    (one a cell for A*, 27 a cell, a cell and its incoming move, for ``optimal``) and one
    heap entry a state (:func:`search_bytes`). A search touches what it expands and its
    neighbours, far less on a map it crosses directly; it runs under a cap
    (``max_bytes``) and stops, saying so, rather than pass it."""
    n = int(np.prod(shape))
    return search_bytes(n * (27 if algorithm == "optimal" else 1))


def memory_message(expanded: int, cap: int | None) -> str:
    """The failure of a search stopped by its memory cap ``cap``."""
    return (
        f"the search stopped after {expanded} expanded states: its store and heap would pass "
        f"{fmt_bytes(cap or 0)} (16 B a state touched, 24 B a queued entry); give it more "
        "memory (memory_budget_mb) or plan on a smaller map"
    )


def budget_bytes(budget_mb: float | None) -> int:
    """A budget in bytes: ``budget_mb`` MiB (a finite positive number), or the memory
    available when ``None``."""
    if budget_mb is None:
        return available_bytes()
    if isinstance(budget_mb, bool) or not isinstance(budget_mb, int | float):
        raise InputError(f"the memory budget must be a number of MiB, got {budget_mb!r}")
    if not (np.isfinite(budget_mb) and budget_mb > 0):
        raise InputError(
            f"the memory budget must be a finite positive number of MiB, got {budget_mb!r}"
        )
    return int(float(budget_mb) * 2**20)


def _what_fits(shape, config, budget: int, other: int) -> str:
    """Which setting would bring one colony run within ``budget`` (``other``: the rest)."""
    per_ant, per_iter, fixed = _run_terms(shape, config)
    room = budget - other - fixed
    terms = {"n_ants": config.n_ants * per_ant, "n_iters": config.n_iters * per_iter}
    name = max(terms, key=terms.get)  # type: ignore[arg-type]
    if room <= 0:
        if fixed > other:
            return "lower max_steps (the best path's stacks alone do not fit)"
        return "the map alone does not fit; use a smaller map or raise the budget"
    if name == "n_ants":
        fit = int((room - config.n_iters * per_iter) // per_ant)
        if fit >= 1:
            return f"at most n_ants = {fit} fits (or lower max_steps)"
        return "lower max_steps: the step budget of one ant does not fit"
    fit = int((room - config.n_ants * per_ant) // per_iter)
    return f"at most n_iters = {fit} fits" if fit >= 1 else "lower n_ants and n_iters"


def check_memory(
    what: str, need: int, budget: int, *, explicit: bool, shape=None, config=None, other: int = 0
) -> None:
    """``InputError`` when ``need`` bytes exceed ``budget``: one line with the need, the
    budget and (for a colony: ``shape``, ``config``, ``other`` = the map's share) what fits."""
    if need <= budget:
        return
    kind = "the memory budget" if explicit else "the memory available"
    hint = (
        _what_fits(shape, config, budget, other)
        if config is not None
        else ("raise the budget or use a smaller map" if explicit else "use a smaller map")
    )
    raise InputError(
        f"{what} needs about {fmt_bytes(need)}, more than {kind} ({fmt_bytes(budget)}); {hint}"
    )
