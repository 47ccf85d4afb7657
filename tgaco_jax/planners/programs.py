"""The compiled colony programs of a plan, kept once per size class and static config.

* :func:`compiled_run`: the whole run, ``lax.scan`` over ``n_iters`` iterations;
* :func:`compiled_anytime`: a time-limited run's two programs, the colony's start and a
  block of ``k`` iterations with ``k`` an argument (another block length never recompiles).

A second call with other dynamic parameters (or another time limit) neither retraces nor
recompiles: the programs stay in a :class:`~tgaco_jax.cache.ProgramCache`.
"""

from __future__ import annotations

import time

import jax
import jax.numpy as jnp

from ..cache import ProgramCache, program_options, tree_key
from ..engine.colony import IterStats, make_colony, run
from ..feedback import compiling
from ..params import ColonyParams, Config
from ..serial import serial_kernels

__all__ = ["compiled_run", "compiled_anytime", "empty_history"]

_COMPILED = ProgramCache()


def _what(world_dev, config: Config) -> str:
    size = world_dev.size
    return (
        f"the colony ({config.n_ants} ants x {config.n_iters} iterations, "
        f"maps of up to {size.cells:,} cells)"
    )


def _program_key(world_dev, problem_dev, params, config: Config) -> tuple:
    """What a compiled colony program depends on: the static config, the world's size class
    (its structure) and every shape; never the map's own dimensions (they are data)."""
    return (config, *tree_key((world_dev, problem_dev, params)))


def _compiled(key: tuple, what: str, build):
    """``(program, compile_s, traces)`` from the cache, else ``build(traces, options)``
    (which appends to ``traces`` each time it traces) compiled and kept."""
    hit = _COMPILED.get(key)
    if hit is not None:
        return hit, 0.0, 0
    traces: list = []
    t0 = time.perf_counter()
    with compiling(what), serial_kernels():
        made = build(traces, program_options())
    _COMPILED.put(key, made)
    return made, time.perf_counter() - t0, len(traces)


def compiled_run(world_dev, problem_dev, params: ColonyParams, config: Config):
    """The compiled engine for this size class and config: ``(executable, compile_s, traces)``.

    ``traces`` counts how often the engine was traced to build it (1 on a new class or
    config, 0 when the executable came from the cache, and then ``compile_s`` is 0 too).
    """
    config = config.engine()  # the host-only fields (the tube refinement) are no part of it

    def build(traces, opts):
        def traced(*args):
            traces.append(1)
            return run(*args)

        lowered = jax.jit(traced, static_argnums=4).lower(
            jax.random.key(0), world_dev, problem_dev, params, config
        )
        return lowered.compile(opts)

    key = _program_key(world_dev, problem_dev, params, config)
    return _compiled(key, _what(world_dev, config), build)


def empty_history(n_iters: int) -> IterStats:
    """The per-iteration statistics of a time-limited run before it starts: NaN each."""
    return IterStats(*([jnp.full((n_iters,), jnp.nan, jnp.float32)] * len(IterStats._fields)))


def compiled_anytime(world_dev, problem_dev, params: ColonyParams, config: Config):
    """The two programs of a time-limited run: ``(init_exe, block_exe, compile_s, traces)``.

    ``block_exe(state, history, k, world, problem, params) -> (state, history)`` runs the
    next ``k`` iterations (``int32``, data: no recompile for another ``k``) of
    :func:`~tgaco_jax.engine.colony.run`'s steps, stopping at ``n_iters``, and writes each
    iteration's :class:`IterStats` into ``history`` (``float32[n_iters]`` each, from
    :func:`empty_history`) at its index: its states after ``k`` iterations are a full run's."""
    config = config.engine()
    colony = make_colony(config, world_dev.size)
    args = (world_dev, problem_dev, params)

    def start(key, world, problem, params):
        return colony.init(key, world, problem, params)

    def block(state, history, k, world, problem, params):
        step = colony.step(world, problem, params)
        stop = jnp.minimum(state.t + k, config.n_iters)

        def body(carry):
            s, h = carry
            t = s.t
            s, stats = step(s)
            return s, jax.tree.map(lambda a, v: a.at[t].set(v), h, stats)

        return jax.lax.while_loop(lambda c: c[0].t < stop, body, (state, history))

    def build(traces, opts):
        def counted(fn):
            def traced(*a):
                traces.append(1)
                return fn(*a)

            return traced

        init_exe = jax.jit(counted(start)).lower(jax.random.key(0), *args).compile(opts)
        state = jax.eval_shape(lambda k: start(k, *args), jax.random.key(0))
        history = jax.eval_shape(lambda: empty_history(config.n_iters))
        lowered = jax.jit(counted(block)).lower(state, history, jnp.int32(1), *args)
        return init_exe, lowered.compile(opts)

    key = ("anytime", *_program_key(world_dev, problem_dev, params, config))
    (init_exe, block_exe), compile_s, traces = _compiled(
        key, _what(world_dev, config) + " in blocks", build
    )
    return init_exe, block_exe, compile_s, traces
