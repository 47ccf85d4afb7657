"""JAX's persistent compilation cache, on by default: compile a program once per machine.

The engine calls :func:`enable_compilation_cache` when it is first imported. The cache
folder is ``$JAX_COMPILATION_CACHE_DIR`` when set, else ``tgaco-jax/jax`` in the user's
cache folder (``$XDG_CACHE_HOME`` or ``~/.cache``). ``TGACO_COMPILATION_CACHE=0`` turns
it off. A folder that cannot be created leaves the cache off, with no error: it only
saves time.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .serial import compiler_options, on_cpu

__all__ = [
    "cache_dir",
    "enable_compilation_cache",
    "ProgramCache",
    "PROGRAM_OPTIONS",
    "program_options",
    "tree_key",
]

#: XLA's options for the colony programs on a CPU: LLVM at -O2 instead of XLA's default -O3
#: compiles the colony in about two thirds of the time, with the same results bit for bit
#: (the golden record) and no slower a run (``bench_cache.py``, ``bench_plan.py``).
PROGRAM_OPTIONS: dict = {"xla_backend_optimization_level": 2}

_ENABLED: list[str] = []


def program_options(devices=None) -> dict | None:
    """The ``compiler_options`` of a colony program for ``devices`` (default: JAX's default
    backend): :data:`PROGRAM_OPTIONS` on CPU devices (elsewhere XLA's defaults), with the
    opt-in one-core compile's key (:mod:`tgaco_jax.serial`)."""
    opts = {**(PROGRAM_OPTIONS if on_cpu(devices) else {}), **(compiler_options(devices) or {})}
    return opts or None


def tree_key(tree) -> tuple:
    """What a pytree of a program's arguments adds to its key: its structure (static fields
    such as a world's stack class included) and the shapes of its leaves, never their values."""
    import jax  # deferred: JAX loads with the first program, not with this module

    return jax.tree.structure(tree), tuple(np.shape(x) for x in jax.tree.leaves(tree))


class ProgramCache:
    """The compiled programs of this process by what they depend on, at most ``size`` of them
    (the oldest is forgotten first): a few programs, not every one ever made. One for the
    colony of ``plan``, one for the batched runs, one for the smoothing solver."""

    def __init__(self, size: int = 32) -> None:
        self.size = size
        self._programs: dict = {}

    def get(self, key):
        """The program compiled for ``key``, else ``None``."""
        return self._programs.get(key)

    def put(self, key, program) -> None:
        """Keep ``program`` for ``key`` (forgetting the oldest one when full)."""
        if len(self._programs) >= self.size:
            self._programs.pop(next(iter(self._programs)))
        self._programs[key] = program

    def clear(self) -> None:
        """Forget every program (the next call traces and compiles again)."""
        self._programs.clear()

    def __len__(self) -> int:
        return len(self._programs)


def cache_dir() -> Path | None:
    """The folder the cache uses (``None`` when it is turned off)."""
    if os.environ.get("TGACO_COMPILATION_CACHE", "1").strip().lower() in (
        "0",
        "false",
        "no",
        "off",
    ):
        return None
    if os.environ.get("JAX_COMPILATION_CACHE_DIR"):
        return Path(os.environ["JAX_COMPILATION_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "tgaco-jax" / "jax"


def enable_compilation_cache() -> str | None:
    """Point JAX's persistent cache at :func:`cache_dir` (once a process); its folder or None."""
    if _ENABLED:
        return _ENABLED[0] or None
    folder = cache_dir()
    if folder is not None:
        try:
            folder.mkdir(parents=True, exist_ok=True)
        except OSError:
            folder = None
    if folder is None:
        _ENABLED.append("")
        return None
    import jax

    jax.config.update("jax_compilation_cache_dir", str(folder))
    # cache every program that took a moment to compile (the walk takes seconds)
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.5)
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)
    _ENABLED.append(str(folder))
    return str(folder)
