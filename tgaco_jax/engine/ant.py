"""An ant: its state (position, backtrack stack, blocked-set bitset, exact Σl and Σθ counts,
status) and the per-run tables of its walk; a new ant, and a colony's ants reset for the next
iteration (work in proportion to their walks). The walk itself is :mod:`tgaco_jax.engine.walk`.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from ..grid import (
    MOVE_PITCH_DEG,
    MOVES,
    NO_MOVE,
    TURN_CLASS_DEG,
    TURN_EXT,
)
from ..problem import pitch_mask, turn_mask
from .deadlock import BACKTRACK, Deadlock
from .loops import over_columns

__all__ = [
    "WALKING",
    "REACHED",
    "FAILED",
    "EXHAUSTED",
    "AntState",
    "WalkTables",
    "make_tables",
    "init_ant",
    "reset_ants",
]


#: An ant's status: walking, at the goal, stuck (no candidate and no way back: a dead end),
#: or out of its step budget.
WALKING, REACHED, FAILED, EXHAUSTED = 0, 1, 2, 3


class AntState(NamedTuple):
    """The state of one ant (add a leading ant axis for a colony)."""

    pos: jax.Array  # int32[], flat index of the current cell
    xyz: jax.Array  # int32[3], the current cell
    depth: jax.Array  # int32[], the current cell is stack[depth]
    stack: jax.Array  # int32[S+1], flat cells of the path; the path is stack[:depth+1]
    moves: jax.Array  # int32[S+1], moves[d] entered stack[d]; moves[0] = NO_MOVE
    visited: jax.Array  # uint32[W], bit set: entered this walk (on the path or dead)
    counts: jax.Array  # int32[3], path moves of length 1, √2, √3 (exact Σ l_i)
    turns: jax.Array  # int32[K], path turns of each angle class of TURN_CLASS_DEG (exact Σ θ_j)
    status: jax.Array  # int32[], WALKING | REACHED | FAILED (stuck) | EXHAUSTED (budget)
    steps: jax.Array  # int32[], steps used (forward moves and backtracks)
    entered: jax.Array  # int32[S+1], every cell entered this walk, in order (dead ones too)
    n_entered: jax.Array  # int32[], how many of ``entered`` are this walk's
    marks: Any = None  # the deadlock plug-in's own state (engine.deadlock), or None


class WalkTables(NamedTuple):
    """Per-run constants of the walk from the map and the problem (once per run, not per step)."""

    legal: jax.Array  # uint32[N], legal-move bits of every cell (bounds, obstacles, corner rule)
    flat_off: jax.Array  # int32[26], flat index offset of every move
    goal_flat: jax.Array  # int32[]
    goal_xyz: jax.Array  # int32[3]
    turn_ok: jax.Array  # bool[27, 26], turn limit (Eq. 2) by previous move
    pitch_ok: jax.Array  # bool[26], pitch limit (Eq. 3)
    l_max: jax.Array  # float32[], L_max (Eq. 4)
    geo: Any  # float32[N] geodesic distance to the goal, or None when the colony has none
    limit_bits: jax.Array  # uint32[27]: turn_ok[prev] & pitch_ok as move bits, by prev
    budget: jax.Array  # int32[], the walk's step budget (at most the stack's capacity)


#: The budget of :func:`make_tables` when none is given: the stack's capacity decides.
NO_BUDGET = 2**30


def make_tables(legal, goal, problem, geo=None, *, dims=None, budget=NO_BUDGET) -> WalkTables:
    """The map's and the problem's constants of every step of every ant.

    ``legal``: the legal-move bits, ``uint32[X, Y, Z]`` or flat (then ``dims`` gives the
    map's ``(X, Y, Z)``, data, and the array may be padded past the map's cells)."""
    X, Y, Z = legal.shape if dims is None else dims
    strides = jnp.stack([jnp.asarray(v, jnp.int32) for v in (Y * Z, Z, 1)])
    flat_off = (jnp.asarray(MOVES, jnp.int32) @ strides).astype(jnp.int32)
    goal = jnp.asarray(goal, jnp.int32)
    goal_flat = (goal[0] * Y + goal[1]) * Z + goal[2]
    turn_ok = turn_mask(problem.max_turn_deg, jnp.asarray(TURN_EXT[:, :26]))
    pitch_ok = pitch_mask(problem.max_pitch_deg, jnp.asarray(MOVE_PITCH_DEG, jnp.float32))
    move_bit = jnp.left_shift(jnp.uint32(1), jnp.arange(26, dtype=jnp.uint32))
    limit_bits = jnp.sum(jnp.where(turn_ok & pitch_ok, move_bit, 0), axis=1, dtype=jnp.uint32)
    return WalkTables(
        legal=legal.reshape(-1),
        flat_off=flat_off,
        goal_flat=goal_flat.astype(jnp.int32),
        goal_xyz=goal,
        turn_ok=turn_ok,
        pitch_ok=pitch_ok,
        l_max=jnp.asarray(problem.l_max, jnp.float32),
        geo=geo,
        limit_bits=limit_bits,
        budget=jnp.asarray(budget, jnp.int32),
    )


def init_ant(
    start, dims, n_steps: int, deadlock: Deadlock = BACKTRACK, n_cells: int | None = None
) -> AntState:
    """An ant at the start cell: an empty path but for the start, which is already blocked,
    with the marks of the ``deadlock`` plug-in (:mod:`~tgaco_jax.engine.deadlock`).

    ``dims``: the map's ``(X, Y, Z)`` (data or static); ``n_cells``: the bitset's cells
    (static; default ``X·Y·Z``, a size class's when the world is padded)."""
    X, Y, Z = dims
    n = int(np.prod([int(v) for v in dims])) if n_cells is None else int(n_cells)
    start = jnp.asarray(start, jnp.int32)
    pos = (start[0] * Y + start[1]) * Z + start[2]
    visited = jnp.zeros(((n + 31) // 32,), jnp.uint32)
    visited = visited.at[pos >> 5].set(jnp.left_shift(jnp.uint32(1), (pos & 31).astype(jnp.uint32)))
    return AntState(
        pos=pos,
        xyz=start,
        depth=jnp.int32(0),
        stack=jnp.zeros((n_steps + 1,), jnp.int32).at[0].set(pos),
        moves=jnp.full((n_steps + 1,), NO_MOVE, jnp.int32),
        visited=visited,
        counts=jnp.zeros((3,), jnp.int32),
        turns=jnp.zeros((len(TURN_CLASS_DEG),), jnp.int32),
        status=jnp.int32(WALKING),
        steps=jnp.int32(0),
        entered=jnp.zeros((n_steps + 1,), jnp.int32),
        n_entered=jnp.int32(0),
        marks=deadlock.init(visited),
    )


def reset_ants(ants: AntState, ant0: AntState, deadlock: Deadlock = BACKTRACK) -> AntState:
    """The colony's ants back at the start for the next iteration, with work proportional to
    their walks: only the bitset words of the cells each ant entered are cleared (not the
    whole ``N/32``-word bitset), a block of :data:`~tgaco_jax.engine.loops.BLOCK` entries at a time up to the longest
    walk (not the whole step budget), and the start's word is set again. The stacks keep
    stale entries past depth 0, which nothing reads."""
    width = ants.entered.shape[1]
    n_words = ants.visited.shape[1]

    def clear(cols, visited):
        cells = ants.entered[:, jnp.minimum(cols, width - 1)]  # (A, BLOCK)
        words = jnp.where(cols[None, :] < ants.n_entered[:, None], cells >> 5, n_words)
        return jax.vmap(lambda v, w: v.at[w].set(0, mode="drop"))(visited, words)

    visited = over_columns(jnp.max(ants.n_entered) - 1, clear, ants.visited)
    w0 = ant0.pos >> 5
    visited = visited.at[:, w0].set(ant0.visited[w0])
    fresh = jax.tree.map(lambda x: jnp.broadcast_to(x, (ants.pos.shape[0],) + x.shape), ant0)
    fresh = fresh._replace(
        visited=visited, stack=ants.stack, moves=ants.moves, entered=ants.entered
    )
    if ants.marks is not None:

        def wipe(bits):
            return over_columns(jnp.max(ants.n_entered) - 1, clear, bits)

        fresh = fresh._replace(marks=deadlock.reset(fresh.marks, ants.marks, wipe))
    return fresh
