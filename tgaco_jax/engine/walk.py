"""One ant's walk: a ``lax.scan`` over steps with a masked backtrack stack (paper §3.3, §3.5).

A walk step either moves forward to a chosen candidate or, when the ant has no candidate,
backtracks (anti-deadlock) or fails (classic ACO). Every step has the same shapes; what
changes is selected with ``jnp.where``, so the walk vmaps over ants and over sweeps. What
differs between colonies (heuristic, pheromone layout, deadlock policy) arrives as the
static :class:`Plugins` of :mod:`tgaco_jax.engine.plugins`.

The blocked set of an ant is one bit per cell (``uint32[ceil(N/32)]``). Because an ant
enters each cell at most once a walk, and a dead cell stays blocked for the rest of the
walk, "on the current path or marked dead" is exactly "entered during this walk": one
bitset holds both, with no undo. At 32 cells a word it costs N/8 bytes an ant (125 kB on
100³, 8 MB on a 65 M-cell map).

What a stuck ant does, and how long its dead marks last, is the deadlock plug-in's
(:mod:`~tgaco_jax.engine.deadlock`: backtrack, backtrack and release the marks at the next
forward move as in the paper's §3.3, or fail); a plug-in with marks of its own carries them
in ``AntState.marks``.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from ..grid import (
    MOVE_TYPE,
    MOVES,
    TURN_CLASS,
    TURN_CLASS_DEG,
)
from .ant import EXHAUSTED, FAILED, REACHED, WALKING, AntState, WalkTables
from .choice import Choice, move_weights
from .draws import walk_uniforms
from .loops import any_in_batch
from .pheromone import log_tau_table
from .plugins import Plugins

__all__ = [
    "walk_step",
    "walk_chunk",
    "walk_colony",
    "walk_chunk_lockstep",
    "walk_colony_lockstep",
    "walk_uniforms",
]


def _tally(ant: AntState, move, last_move, prev_move, prev2_move, fwd, can_back):
    """The path's exact counts after a step: the moves of each length (Σ l) and the turns of
    each angle class (Σ θ) — the turn into the new cell on a forward move (from the move that
    entered the current one), the turn into the popped cell taken off on a backtrack."""
    typ_f = jnp.asarray(MOVE_TYPE)[move]
    typ_b = jnp.asarray(MOVE_TYPE)[last_move]
    counts = ant.counts + jnp.where(fwd, jax.nn.one_hot(typ_f, 3, dtype=jnp.int32), 0)
    counts = counts - jnp.where(can_back, jax.nn.one_hot(typ_b, 3, dtype=jnp.int32), 0)
    cls = jnp.asarray(TURN_CLASS)
    k = len(TURN_CLASS_DEG)
    cls_f = cls[prev_move, move]
    cls_b = cls[prev2_move, prev_move]
    turns = ant.turns + jnp.where(fwd, jax.nn.one_hot(cls_f, k, dtype=jnp.int32), 0)
    turns = turns - jnp.where(can_back, jax.nn.one_hot(cls_b, k, dtype=jnp.int32), 0)
    return counts, turns


def walk_step(
    ant: AntState, u, tab: WalkTables, ch: Choice, tau, plugins: Plugins, n_steps: int
) -> AntState:
    """One step of one ant, given one uniform draw ``u`` in [0, 1) (roulette wheel)."""
    walking = ant.status == WALKING
    # the moves that entered the current and the previous cell, in one gather: two reads of
    # the stack that the step then writes made XLA copy the whole stack every step
    two = ant.moves[jnp.stack([ant.depth, jnp.maximum(ant.depth - 1, 0)])]
    prev_move, prev2_move = two[0], two[1]
    w, has, mask = move_weights(ant, tab, ch, tau, plugins, prev_move)
    move = plugins.rule.pick(w, mask, u, ch.q0)
    fwd = walking & has
    back = walking & ~has
    new_pos = ant.pos + tab.flat_off[move]
    s = n_steps + 1

    # forward: push the chosen cell. The stack is only ever written inside the walk (the
    # previous cell is recomputed from the move), so XLA updates it in place.
    d_f = ant.depth + 1
    stack = ant.stack.at[jnp.where(fwd, d_f, s)].set(new_pos, mode="drop")
    moves = ant.moves.at[jnp.where(fwd, d_f, s)].set(move, mode="drop")
    word_i = new_pos >> 5
    bit = jnp.left_shift(jnp.uint32(1), (new_pos & 31).astype(jnp.uint32))
    # a forward move may release the marks of the dead end it leaves (paper §3.3)
    visited = plugins.deadlock.release(ant.visited, ant.marks, fwd)
    visited = visited.at[jnp.where(fwd, word_i, visited.shape[0])].set(
        visited[word_i] | bit, mode="drop"
    )
    entered = ant.entered.at[jnp.where(fwd, ant.n_entered, s)].set(new_pos, mode="drop")
    n_entered = ant.n_entered + fwd.astype(jnp.int32)
    # stuck: the deadlock plug-in decides; a backtrack pops the current cell (it stays
    # blocked: marked dead) and returns to the previous one
    can_back = back & plugins.deadlock.can_backtrack(ant.depth)
    last_move = jnp.minimum(prev_move, 25)
    prev_pos = ant.pos - tab.flat_off[last_move]
    counts, turns = _tally(ant, move, last_move, prev_move, prev2_move, fwd, can_back)
    mv = jnp.asarray(MOVES)
    xyz = jnp.where(fwd, ant.xyz + mv[move], jnp.where(can_back, ant.xyz - mv[last_move], ant.xyz))
    pos = jnp.where(fwd, new_pos, jnp.where(can_back, prev_pos, ant.pos))
    depth = jnp.where(fwd, d_f, jnp.where(can_back, ant.depth - 1, ant.depth))
    steps = ant.steps + walking.astype(jnp.int32)

    reached = fwd & (new_pos == tab.goal_flat)
    stuck = back & ~can_back
    exhausted = walking & ~reached & ~stuck & (steps >= jnp.minimum(tab.budget, n_steps))
    status = jnp.where(
        reached, REACHED, jnp.where(stuck, FAILED, jnp.where(exhausted, EXHAUSTED, ant.status))
    )
    status = status.astype(jnp.int32)
    return AntState(
        pos,
        xyz,
        depth,
        stack,
        moves,
        visited,
        counts,
        turns,
        status,
        steps,
        entered,
        n_entered,
        plugins.deadlock.mark(ant.marks, ant.pos, fwd, can_back),
    )


def walk_chunk(
    ants: AntState, us, tab: WalkTables, ch: Choice, tau, plugins: Plugins, n_steps: int
) -> AntState:
    """``us.shape[1]`` steps of a colony: a ``lax.scan`` over steps for one ant, vmapped over ants.

    ``us float32[A, chunk]`` holds one uniform draw per ant and step.
    """

    def one_ant(ant, u_row):
        def body(a, u):
            return walk_step(a, u, tab, ch, tau, plugins, n_steps), None

        return jax.lax.scan(body, ant, u_row)[0]

    return jax.vmap(one_ant)(ants, us)


def walk_colony(
    key,
    ants: AntState,
    tab: WalkTables,
    ch: Choice,
    tau,
    plugins: Plugins,
    n_steps: int,
    chunk: int,
    log_table: bool = False,
) -> AntState:
    """Walk a colony (a leading ant axis on ``ants``) until every ant finished or the budget.

    Chunks of :func:`walk_chunk` in a ``lax.while_loop`` that stops as soon as no ant is
    walking; :func:`~tgaco_jax.engine.colony.colony_step` calls it once per iteration. Each
    chunk draws its own steps' numbers (:func:`walk_uniforms`). ``log_table`` (static): the
    ants read ``log τ`` from a table of every row computed once before the walk
    (:func:`~tgaco_jax.engine.pheromone.log_tau_table`, the same values), not from the store.
    """
    if log_table:
        tau = log_tau_table(tau, ch.log_keep, ch.tau_min)

    def advance(a, us):
        return walk_chunk(a, us, tab, ch, tau, plugins, n_steps)

    return _chunks(key, ants, lambda a: a, n_steps, chunk, advance)


def _chunks(key, carry, ants_of, n_steps: int, chunk: int, advance):
    """Chunks of ``chunk`` steps, ``carry = advance(carry, us)``, in a ``lax.while_loop`` that
    stops as soon as no ant (``ants_of(carry)``) is walking or the budget is spent; each
    chunk draws its own steps' numbers (:func:`walk_uniforms`)."""
    n_ants = ants_of(carry).pos.shape[0]
    chunk = min(chunk, n_steps)  # a chunk longer than the budget would only walk finished ants
    n_chunks = -(-n_steps // chunk)

    def cond(c):
        i, x = c
        # a finished ant's step is a no-op, so under a vmap over runs the loop may run as
        # long as the longest run (no per-run select of the whole colony state)
        return (i < n_chunks) & any_in_batch(ants_of(x).status == WALKING)

    def body(c):
        i, x = c
        us = walk_uniforms(key, n_ants, i * chunk + jnp.arange(chunk, dtype=jnp.int32))
        return i + 1, advance(x, us)

    return jax.lax.while_loop(cond, body, (jnp.int32(0), carry))[1]


def walk_chunk_lockstep(
    ants: AntState, tau, us, tab: WalkTables, ch: Choice, plugins: Plugins, n_steps: int
):
    """``us.shape[1]`` steps of a colony in lockstep: a ``lax.scan`` over steps of one
    vmapped step of every ant, then the local update of τ by every move of that step
    (:mod:`~tgaco_jax.engine.acs`). Returns ``(ants, tau)``."""
    node = plugins.pheromone.values_per_cell == 1

    def body(carry, u_col):
        a, t = carry
        new = jax.vmap(lambda one, u: walk_step(one, u, tab, ch, t, plugins, n_steps))(a, u_col)
        return (new, plugins.local.update(t, a, new, node, ch.tau0, ch.xi)), None

    return jax.lax.scan(body, (ants, tau), us.T)[0]


def walk_colony_lockstep(
    key, ants: AntState, tab: WalkTables, ch: Choice, tau, plugins: Plugins, n_steps, chunk
):
    """:func:`walk_colony` in lockstep with the local update: the same draws, the walk's
    τ carried from step to step and returned with the ants, ``(ants, tau)``."""

    def advance(x, us):
        return walk_chunk_lockstep(x[0], x[1], us, tab, ch, plugins, n_steps)

    return _chunks(key, (ants, tau), lambda x: x[0], n_steps, chunk, advance)
