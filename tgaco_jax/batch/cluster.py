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

__all__ = ["ray_available", "run_chunks_on_ray", "run_queries_on_ray"]

#: The device arrays a worker process built last, with what they were built for.
_WORKER_CACHE: dict[str, Any] = {}


def _per_worker(key, build):
    """``build()`` once per worker process and ``key`` (one sweep or map at a time)."""
    if _WORKER_CACHE.get("key") != key:
        _WORKER_CACHE.clear()
        _WORKER_CACHE.update(key=key, value=build())
    return _WORKER_CACHE["value"]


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
    from .runner import prepare_device_world

    geos = [s["geodesic"] for s in host.spec.param_sets]
    dev = _per_worker(
        ("sweep", host.spec.fingerprint(host.world)),
        lambda: prepare_device_world(host.world, host.spec.config, geos),
    )
    return dataclasses.replace(host, dev_world=dev, devices=_devices_for(host.chunk))


def _run_task(host, c: int):
    from .sweeps import chunk_records

    return chunk_records(_worker_setup(host), c)


def _ray():
    try:
        import ray
    except ImportError:
        raise InputError(
            'executor "ray" needs Ray: pip install "tgaco-jax[cluster]" (or pip install ray)'
        ) from None
    return ray


def _on_ray(task_fn, payload, items: Sequence[int], done, address: str | None) -> None:
    """``done(item, *task_fn(payload, item))`` for every item, each a Ray task, in the order
    they finish; ``payload`` goes to the object store once."""
    ray = _ray()
    if not ray.is_initialized():
        ray.init(address=address, log_to_driver=False, include_dashboard=False)
    ref = ray.put(payload)
    task = ray.remote(task_fn)
    pending = {task.remote(ref, i): i for i in items}
    while pending:
        ready, _ = ray.wait(list(pending), num_returns=1)
        for r in ready:
            done(pending.pop(r), *ray.get(r))


def run_chunks_on_ray(
    su, todo: Sequence[int], done: Callable[..., None], *, address: str | None = None
) -> None:
    """Run chunks ``todo`` of the prepared sweep ``su`` as Ray tasks; ``done(c, records,
    compile_s, run_s, traces)`` is called in the driver as each one finishes."""
    _on_ray(_run_task, dataclasses.replace(su, dev_world=None, devices=None), todo, done, address)


def _devices_for(chunk: int):
    """This worker's devices, as many as divide ``chunk``."""
    import jax

    devices = list(jax.devices())
    while chunk % len(devices):
        devices = devices[:-1]
    return devices


def _query_task(q, lo: int):
    from ..many import _base_device_world, query_chunk
    from ..planners.per_map import legal_digest

    base = _per_worker(("queries", legal_digest(q.worlds[0].legal)), lambda: _base_device_world(q))
    return (query_chunk(q, lo, _devices_for(q.chunk), base),)


def run_queries_on_ray(q, los: Sequence[int], done, *, address: str | None = None) -> None:
    """plan_many's chunks of colony queries (starting at ``los``) as Ray tasks;
    ``done(lo, results)`` in the driver as each finishes."""
    _on_ray(_query_task, q, los, done, address)
