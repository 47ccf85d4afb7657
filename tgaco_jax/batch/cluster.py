"""Sweeps beyond one machine: every chunk of a sweep as a Ray task (the optional ``cluster`` extra).

``sweep(..., executor="ray", address=...)`` and ``tgaco sweep --executor ray [--address ...]``
hand each chunk with missing runs to a Ray task. A task receives the prepared sweep without
its device arrays (the spec, the host World, the chunking: chunk ``c`` covers the same runs
as locally), rebuilds the device world once per worker process, runs the chunk with
:func:`~tgaco_jax.batch.sweeps.chunk_records` — the very function of a local sweep — and
returns its records; the driver writes each chunk file to the store as its task finishes.
Random draws depend on (seed, iteration, ant, step) only, so a record is bit for bit what a
local run gives, and fingerprints, resume and the summary are unchanged.

On a real cluster: start Ray on the machines (``ray start --head`` on one, ``ray start
--address HEAD:6379`` on the others), install this package (``pip install "tgaco-jax[cluster]"``)
on every node, and run ``tgaco sweep --config FILE --out DIR --executor ray --address
HEAD:6379`` on the head; ``DIR`` is written by the driver only, so it needs no shared disk.
A worker's devices are its own: a chunk runs on as many of them as divide its size.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from typing import Any

from ..errors import InputError

__all__ = ["ray_available", "run_chunks_on_ray"]

#: Device worlds rebuilt in this (worker) process, by sweep fingerprint.
_WORKER_CACHE: dict[str, Any] = {}


def ray_available() -> bool:
    """Whether Ray is installed (``pip install "tgaco-jax[cluster]"``)."""
    try:
        import ray  # noqa: F401
    except ImportError:
        return False
    return True


def _worker_setup(host):
    """The host setup completed on this worker: its device world (once per process) and
    as many of its devices as divide the chunk."""
    import jax

    from .runner import prepare_device_world

    key = host.spec.fingerprint(host.world)
    if key not in _WORKER_CACHE:
        geos = [s["geodesic"] for s in host.spec.param_sets]
        _WORKER_CACHE.clear()  # one sweep at a time a worker
        _WORKER_CACHE[key] = prepare_device_world(host.world, host.spec.config, geos)
    devices = list(jax.devices())
    while host.chunk % len(devices):
        devices = devices[:-1]
    return dataclasses.replace(host, dev_world=_WORKER_CACHE[key], devices=devices)


def _run_task(host, c: int):
    from .sweeps import chunk_records

    return chunk_records(_worker_setup(host), c)


def run_chunks_on_ray(
    su, todo: Sequence[int], done: Callable[..., None], *, address: str | None = None
) -> None:
    """Run chunks ``todo`` of the prepared sweep ``su`` as Ray tasks; ``done(c, records,
    compile_s, run_s, traces)`` is called in the driver as each one finishes."""
    try:
        import ray
    except ImportError:
        raise InputError(
            'executor "ray" needs Ray: pip install "tgaco-jax[cluster]" (or pip install ray)'
        ) from None
    if not ray.is_initialized():
        ray.init(address=address, log_to_driver=False, include_dashboard=False)
    host = dataclasses.replace(su, dev_world=None, devices=None)
    ref = ray.put(host)
    task = ray.remote(_run_task)
    pending = {task.remote(ref, c): c for c in todo}
    while pending:
        ready, _ = ray.wait(list(pending), num_returns=1)
        for r in ready:
            done(pending.pop(r), *ray.get(r))
