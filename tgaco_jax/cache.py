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

__all__ = ["cache_dir", "enable_compilation_cache"]

_ENABLED: list[str] = []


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
