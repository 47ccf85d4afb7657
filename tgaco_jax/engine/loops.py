"""Loops whose trip count stays one number when the colony is vmapped (sweeps, ``plan_many``).

A ``lax.while_loop`` whose condition depends on per-run data becomes, under ``vmap``, a loop
that runs until every run is done and *selects* between the new and the old carry of every
run at every trip: an O(carry) pass per trip. For the colony's loops that carry a run's
whole pheromone store or bitsets, that select costs more than the loop's own work (on a
1.5 M-cell map, 30 MB per trip). The loops here instead take their trip count from
:func:`any_in_batch` / :func:`max_in_batch`, which under ``vmap`` reduce over the batch too
and return an *unbatched* value (``jax.custom_batching.custom_vmap``): the loop runs as long
as the longest run needs, with no select, and each loop body is written to be a no-op for a
run that is already done (its entries masked out), so the result of every run is what it
is alone.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

__all__ = ["any_in_batch", "max_in_batch", "BLOCK", "over_columns"]


def _batch_reduction(reduce):
    """``reduce(x)`` alone; under ``vmap`` the same reduction over the batch too, unbatched
    (the rule calls the function again, so that an outer vmap — runs around ants — reduces
    over its batch as well)."""

    @jax.custom_batching.custom_vmap
    def f(x):
        return reduce(x)

    @f.def_vmap
    def _rule(axis_size, in_batched, x):
        return f(x), False

    return f


#: ``jnp.any(x)``; under ``vmap``, whether any element of any run is true (unbatched).
any_in_batch = _batch_reduction(jnp.any)
#: ``jnp.max(x)``; under ``vmap``, the largest element over every run (unbatched).
max_in_batch = _batch_reduction(jnp.max)


#: Columns of the stacks handled together by the per-iteration passes over paths (the bitset
#: reset of :func:`~tgaco_jax.engine.walk.reset_ants`, the deposit of
#: :func:`~tgaco_jax.engine.pheromone.deposit_paths`): a pass stops after the block that holds
#: the longest walk, so its cost follows the walks, not the step budget.
BLOCK = 64


def over_columns(top, body, init, block: int = BLOCK):
    """``carry = body(cols, carry)`` for the column blocks ``cols = int32[block]`` (0, 1, ...)
    up to the one holding column ``top`` (none when ``top < 0``); under ``vmap`` up to the
    largest ``top`` of the batch (:func:`max_in_batch`), so ``body`` must leave a run whose own
    columns are past unchanged (mask by column). Columns may run past the stacks' width:
    clip them before gathering."""
    n_blocks = (jnp.maximum(max_in_batch(top), -1) + block) // block

    def step(c):
        b, carry = c
        return b + 1, body(b * block + jnp.arange(block, dtype=jnp.int32), carry)

    return jax.lax.while_loop(lambda c: c[0] < n_blocks, step, (jnp.int32(0), init))[1]
