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

``dead_marks = "release"`` (:class:`~tgaco_jax.params.Config`) is the paper's rule (§3.3:
"mark the current point to prevent entering the enclosure again. Release the marking
information until the next feasible path node is successfully selected"): the cells that
die in a run of backtracks are kept in a short list (:data:`DEAD_LIST` of them) and their
bits are cleared when the ant next moves forward, so a later branch may enter them again.
Released literally, marks let an ant cycle: back out of a pocket, step aside, release,
walk into the same pocket, and so on until the step budget ends the walk. So a cell that
dies a second time in one walk stays dead (a second bitset remembers the first death; a
death that finds the list full is for the walk too). Then a walk ends whatever the budget:
each cell dies at most twice (backtracks ≤ 2N), a forward move enters an unblocked cell and
the path is at most N long (forward moves ≤ N + 2N), so at most 5·N steps.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from ..grid import (
    MOVE_LENGTHS,
    MOVE_PITCH_DEG,
    MOVE_TYPE,
    MOVES,
    NO_MOVE,
    TURN_CLASS,
    TURN_CLASS_DEG,
    TURN_EXT,
    TYPE_LENGTHS,
    octile_xyz,
)
from ..problem import LENGTH_TOL, pitch_mask, turn_mask
from .draws import walk_uniforms
from .loops import any_in_batch, over_columns
from .pheromone import TauState, log_tau_table, read_log_tau
from .plugins import Plugins

__all__ = [
    "WALKING",
    "REACHED",
    "FAILED",
    "EXHAUSTED",
    "NO_MOVE",
    "AntState",
    "WalkTables",
    "Choice",
    "make_tables",
    "make_choice",
    "turn_logits",
    "init_ant",
    "candidate_mask",
    "choice_logits",
    "move_weights",
    "move_probabilities",
    "walk_step",
    "walk_chunk",
    "walk_uniforms",
    "walk_colony",
    "reset_ants",
    "path_turns",
    "path_angle",
    "turns_angle",
    "path_distance",
    "fixed_dot",
]

#: An ant's status: walking, at the goal, stuck (no candidate and no way back: a dead end),
#: or out of its step budget.
WALKING, REACHED, FAILED, EXHAUSTED = 0, 1, 2, 3

_TURN_90 = (TURN_EXT[:, :26] / 90.0).astype(np.float32)  # (27, 26) θ(prev, m) / 90°, 0 at the start
_TRIU = np.triu(np.ones((26, 26), np.float32))  # (26, 26) c = w @ _TRIU is cumsum(w)
_MX, _MY, _MZ = (np.ascontiguousarray(MOVES[:, a]) for a in range(3))  # (26,) each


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
    # dead_marks = "release" only (None otherwise):
    killed: Any = None  # uint32[W], bit set: died once this walk (a second death is final)
    dead: Any = None  # int32[DEAD_LIST], the cells that died since the last forward move
    n_dead: Any = None  # int32[], how many of ``dead`` are set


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


class Choice(NamedTuple):
    """Per-run constants of the choice rule, Eq. (6), from the colony parameters."""

    log_eta: jax.Array  # float32[27, 26], the heuristic's table (log η by sign pattern)
    alpha: jax.Array  # float32[], α
    beta: jax.Array  # float32[], β
    geodesic: jax.Array  # float32[], TGACO-plus geodesic weight (0 = off)
    turn_logits: jax.Array  # float32[27, 26], TGACO-plus: log-weight of move m after move prev
    # (the straightness bonus on m == prev minus the turn penalty, θ(prev, m)/90°); 0 = faithful
    tau_min: jax.Array  # float32[], the lower pheromone bound, applied when τ is read
    log_keep: jax.Array  # float32[], log(1 − ρ): the evaporation of one iteration (Eq. 10)


def make_tables(legal3d, goal, problem, geo=None) -> WalkTables:
    """The map's and the problem's constants of every step of every ant."""
    X, Y, Z = legal3d.shape
    flat_off = jnp.asarray(MOVES @ np.array([Y * Z, Z, 1]), jnp.int32)
    goal = jnp.asarray(goal, jnp.int32)
    goal_flat = (goal[0] * Y + goal[1]) * Z + goal[2]
    turn_ok = turn_mask(problem.max_turn_deg, jnp.asarray(TURN_EXT[:, :26]))
    pitch_ok = pitch_mask(problem.max_pitch_deg, jnp.asarray(MOVE_PITCH_DEG, jnp.float32))
    move_bit = jnp.left_shift(jnp.uint32(1), jnp.arange(26, dtype=jnp.uint32))
    limit_bits = jnp.sum(jnp.where(turn_ok & pitch_ok, move_bit, 0), axis=1, dtype=jnp.uint32)
    return WalkTables(
        legal=legal3d.reshape(-1),
        flat_off=flat_off,
        goal_flat=goal_flat.astype(jnp.int32),
        goal_xyz=goal,
        turn_ok=turn_ok,
        pitch_ok=pitch_ok,
        l_max=jnp.asarray(problem.l_max, jnp.float32),
        geo=geo,
        limit_bits=limit_bits,
    )


def make_choice(params, plugins: Plugins) -> Choice:
    """The colony's constants of Eq. (6): the heuristic's table and the exponents."""
    return Choice(
        log_eta=plugins.heuristic.table(params),
        alpha=jnp.asarray(params.alpha, jnp.float32),
        beta=jnp.asarray(params.beta, jnp.float32),
        geodesic=jnp.asarray(params.geodesic, jnp.float32),
        turn_logits=turn_logits(params.straightness, params.turn_penalty),
        tau_min=jnp.asarray(params.tau_min, jnp.float32),
        log_keep=jnp.log(1.0 - jnp.asarray(params.rho, jnp.float32)),
    )


def turn_logits(straightness, turn_penalty):
    """TGACO-plus's log-weight of move ``m`` after move ``prev``, ``float32[27, 26]``, once per
    run: ``straightness`` for continuing the previous move, minus ``turn_penalty·θ(prev, m)/90°``
    (a turn costs in proportion to what it adds to Eq. (1)'s Σθ); row NO_MOVE (the start) is 0."""
    straight = np.zeros((27, 26), np.float32)
    straight[np.arange(26), np.arange(26)] = 1.0
    s = jnp.asarray(straightness, jnp.float32)
    k = jnp.asarray(turn_penalty, jnp.float32)
    return s * jnp.asarray(straight) - k * jnp.asarray(_TURN_90)


#: How many dead cells a run of backtracks can release at its next forward move (deaths
#: beyond it stay for the walk): ``dead_marks = "release"``.
DEAD_LIST = 16


def init_ant(start, shape, n_steps: int, dead_marks: str = "walk") -> AntState:
    """An ant at the start cell: an empty path but for the start, which is already blocked."""
    X, Y, Z = shape
    n = X * Y * Z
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
        **(
            {
                "killed": jnp.zeros_like(visited),
                "dead": jnp.zeros((DEAD_LIST,), jnp.int32),
                "n_dead": jnp.int32(0),
            }
            if dead_marks == "release"
            else {}
        ),
    )


def _release(visited, dead, n_dead, on):
    """``visited`` with the bits of ``dead[:n_dead]`` cleared where ``on`` (O(DEAD_LIST)):
    entries that share a word write the same value, the word without all their bits."""
    k = dead.shape[0]
    valid = on & (jnp.arange(k) < n_dead)
    words = dead >> 5
    bits = jnp.left_shift(jnp.uint32(1), (dead & 31).astype(jnp.uint32))
    same = (words[:, None] == words[None, :]) & valid[None, :]
    clear = jnp.sum(jnp.where(same, bits[None, :], jnp.uint32(0)), axis=1, dtype=jnp.uint32)
    idx = jnp.where(valid, words, visited.shape[0])
    return visited.at[idx].set(
        visited[jnp.minimum(words, visited.shape[0] - 1)] & ~clear, mode="drop"
    )


def _octile_after_moves(r):
    """The 3D octile distance to the goal after each of the 26 moves, ``float32[26]``.

    ``r = goal − current``: :func:`~tgaco_jax.grid.octile_xyz` of ``r − move`` per axis on
    ``[26]`` vectors (no reductions over a size-3 axis), which XLA fuses well.
    """
    ax = (r[0] - _MX).astype(jnp.float32)
    ay = (r[1] - _MY).astype(jnp.float32)
    az = (r[2] - _MZ).astype(jnp.float32)
    return octile_xyz(ax, ay, az).astype(jnp.float32)


def candidate_mask(ant: AntState, tab: WalkTables, prev=None):
    """The candidates of DESIGN §3, ``bool[26]``, and their flat cells ``int32[26]``.

    Legal (bounds, obstacles, corner rule), not blocked for this ant, within the turn
    limit (Eq. 2) from the move that entered the current cell, within the pitch limit
    (Eq. 3), and able to reach the goal within L_max (Eq. 4): path length so far + step +
    octile distance to the goal (a lower bound, so no feasible completion is ever cut).
    ``prev``: the move that entered the current cell, when the caller has read it already.
    """
    prev = ant.moves[ant.depth] if prev is None else prev
    # the map's legal moves of the cell and the turn and pitch limits, as one word of bits
    bits = tab.legal[ant.pos] & tab.limit_bits[prev]
    allowed = ((bits >> jnp.arange(26, dtype=jnp.uint32)) & 1).astype(bool)
    tgt = jnp.where(allowed, ant.pos + tab.flat_off, 0)
    word = ant.visited[tgt >> 5]
    free = ((word >> (tgt & 31).astype(jnp.uint32)) & 1) == 0

    def within_l_max():
        dist = path_distance(ant.counts)
        octile = _octile_after_moves(tab.goal_xyz - ant.xyz)
        return dist + jnp.asarray(MOVE_LENGTHS, jnp.float32) + octile <= tab.l_max + LENGTH_TOL

    # no L_max (the default) cuts nothing: skip the 26 octile distances (a third of a step)
    length_ok = jax.lax.cond(jnp.isfinite(tab.l_max), within_l_max, lambda: jnp.ones((26,), bool))
    mask = allowed & free & length_ok
    return mask, tgt


def choice_logits(
    ant: AntState,
    tab: WalkTables,
    ch: Choice,
    tau: TauState,
    mask,
    tgt,
    plugins: Plugins,
    prev=None,
):
    """Eq. (6) in log space: ``α·log τ_j + β·log η_j`` (+ TGACO-plus terms), −inf off the mask."""
    raw, cells = plugins.pheromone.read(tau, ant.pos, tgt)
    log_tau = read_log_tau(tau, cells, raw, ch.log_keep, ch.tau_min)
    log_eta = plugins.heuristic.log_eta(ch.log_eta, ant.xyz, tab.goal_xyz)
    logits = ch.alpha * log_tau + ch.beta * log_eta
    prev = ant.moves[ant.depth] if prev is None else prev
    logits = logits + ch.turn_logits[prev]  # TGACO-plus: straightness and turn penalty
    if tab.geo is not None:
        # TGACO-plus: pull along the geodesic field, exp(-w·(D_j − D_i)) with D the
        # obstacle-aware distance to the goal.
        logits = logits - ch.geodesic * (tab.geo[tgt] - tab.geo[ant.pos])
    return jnp.where(mask, logits, -jnp.inf)


def move_weights(ant: AntState, tab: WalkTables, ch: Choice, tau, plugins: Plugins, prev=None):
    """Unnormalised Eq. (6) weights ``float32[26]`` (the best candidate's is 1), whether the
    ant has a candidate at all, and the candidate mask."""
    mask, tgt = candidate_mask(ant, tab, prev)
    logits = choice_logits(ant, tab, ch, tau, mask, tgt, plugins, prev)
    m = jnp.max(logits)
    has = jnp.isfinite(m)
    w = jnp.where(mask, jnp.exp(logits - jnp.where(has, m, 0.0)), 0.0)
    return w, has, mask


def move_probabilities(ant: AntState, tab: WalkTables, ch: Choice, tau, plugins: Plugins):
    """The probability of every move of Eq. (6) for one ant, ``float32[26]`` (zeros if stuck)."""
    w, _, _ = move_weights(ant, tab, ch, tau, plugins)
    return w / jnp.maximum(w.sum(), 1e-30)


def _roulette(w, mask, u):
    """The move drawn by the roulette wheel from weights ``w`` with one uniform ``u``: the
    first move whose cumulative weight exceeds ``u·Σw``, and always a candidate. The matmul's
    columns are not all summed in one order (its kernels block them), so the cumulative sums
    can step down by an ulp where the weights are zero, and a draw near the top can count past
    the last candidate or stop on a zero weight: such a move becomes the last candidate, as
    when ``u·Σw`` rounds up to ``Σw``. With no candidate the move is 25, and unused."""
    c = w @ _TRIU  # the cumulative sum as one small matmul (XLA CPU lowers cumsum slowly)
    pick = jnp.sum(c <= u * c[-1])
    # the last candidate as a plain max over the move numbers (XLA vectorises it; the argmax
    # of the reversed mask is a two-output reduction, a tenth of a step at 1,000 ants)
    last = jnp.max(jnp.where(mask, jnp.arange(26, dtype=jnp.int32), -1))
    last = jnp.where(last < 0, 25, last)
    move = jnp.minimum(pick, last).astype(jnp.int32)
    return jnp.where(mask[move], move, last).astype(jnp.int32)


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
    move = _roulette(w, mask, u)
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
    visited = ant.visited
    release = plugins.dead_marks == "release"
    if release:  # a forward move releases the marks of the dead end it leaves (paper §3.3)
        visited = _release(visited, ant.dead, ant.n_dead, fwd)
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
    typ_f = jnp.asarray(MOVE_TYPE)[move]
    typ_b = jnp.asarray(MOVE_TYPE)[last_move]
    counts = ant.counts + jnp.where(fwd, jax.nn.one_hot(typ_f, 3, dtype=jnp.int32), 0)
    counts = counts - jnp.where(can_back, jax.nn.one_hot(typ_b, 3, dtype=jnp.int32), 0)
    # the turn into the new cell (from the move that entered the current one), or the turn
    # into the popped cell: Σ θ kept as exact integer counts per angle class, like Σ l
    cls = jnp.asarray(TURN_CLASS)
    k = len(TURN_CLASS_DEG)
    cls_f = cls[prev_move, move]
    cls_b = cls[prev2_move, prev_move]
    turns = ant.turns + jnp.where(fwd, jax.nn.one_hot(cls_f, k, dtype=jnp.int32), 0)
    turns = turns - jnp.where(can_back, jax.nn.one_hot(cls_b, k, dtype=jnp.int32), 0)
    mv = jnp.asarray(MOVES)
    xyz = jnp.where(fwd, ant.xyz + mv[move], jnp.where(can_back, ant.xyz - mv[last_move], ant.xyz))
    pos = jnp.where(fwd, new_pos, jnp.where(can_back, prev_pos, ant.pos))
    depth = jnp.where(fwd, d_f, jnp.where(can_back, ant.depth - 1, ant.depth))
    steps = ant.steps + walking.astype(jnp.int32)

    reached = fwd & (new_pos == tab.goal_flat)
    stuck = back & ~can_back
    exhausted = walking & ~reached & ~stuck & (steps >= n_steps)
    status = jnp.where(
        reached, REACHED, jnp.where(stuck, FAILED, jnp.where(exhausted, EXHAUSTED, ant.status))
    )
    status = status.astype(jnp.int32)
    extra = {}
    if release:  # the popped cell dies: a first death joins the dead list, a second is final
        pw = ant.pos >> 5
        pbit = jnp.left_shift(jnp.uint32(1), (ant.pos & 31).astype(jnp.uint32))
        first = can_back & ((ant.killed[pw] & pbit) == 0)
        killed = ant.killed.at[jnp.where(first, pw, ant.killed.shape[0])].set(
            ant.killed[pw] | pbit, mode="drop"
        )
        push = first & (ant.n_dead < ant.dead.shape[0])
        dead = ant.dead.at[jnp.where(push, ant.n_dead, ant.dead.shape[0])].set(ant.pos, mode="drop")
        n_dead = jnp.where(fwd, 0, ant.n_dead + push.astype(jnp.int32))
        extra = {"killed": killed, "dead": dead, "n_dead": n_dead}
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
        **extra,
    )


def reset_ants(ants: AntState, ant0: AntState) -> AntState:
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
    if ants.killed is not None:  # a cell that died was entered: the same words hold its bit
        fresh = fresh._replace(killed=over_columns(jnp.max(ants.n_entered) - 1, clear, ants.killed))
    return fresh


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
    n_ants = ants.pos.shape[0]
    chunk = min(chunk, n_steps)  # a chunk longer than the budget would only walk finished ants
    n_chunks = -(-n_steps // chunk)

    def cond(carry):
        i, a = carry
        # a finished ant's step is a no-op, so under a vmap over runs the loop may run as
        # long as the longest run (no per-run select of the whole colony state)
        return (i < n_chunks) & any_in_batch(a.status == WALKING)

    def body(carry):
        i, a = carry
        us = walk_uniforms(key, n_ants, i * chunk + jnp.arange(chunk, dtype=jnp.int32))
        return i + 1, walk_chunk(a, us, tab, ch, tau, plugins, n_steps)

    return jax.lax.while_loop(cond, body, (jnp.int32(0), ants))[1]


def fixed_dot(counts, weights):
    """``Σ_k counts[..., k]·weights[k]`` with integer ``counts``, bit for bit the same in every
    compiled layout: the products are kept apart (no fused multiply-add) and summed in a
    fixed order, never by a reduction whose order XLA may choose."""
    prods = jax.lax.optimization_barrier(counts.astype(jnp.float32) * jnp.asarray(weights))
    total = prods[..., 0]
    for k in range(1, prods.shape[-1]):
        total = total + prods[..., k]
    return total


def path_distance(counts):
    """``Σ l_i`` from the move counts (``int32[..., 3]``), ``float32[...]``, layout-exact."""
    return fixed_dot(counts, TYPE_LENGTHS)


def path_turns(moves, depth):
    """The turn counts per angle class (``int32[..., K]``) of the path ``moves[:depth+1]``,
    what a walk's ``AntState.turns`` holds, computed from the stack (O(budget))."""
    cls = jnp.asarray(TURN_CLASS)[moves[..., :-1], moves[..., 1:]]  # (..., S)
    on = jnp.arange(1, moves.shape[-1]) <= depth[..., None]
    k = len(TURN_CLASS_DEG)
    cls = jnp.where(on, cls, k)  # past the path: dropped

    def count(c):  # int32[K], exact integers (a scatter-add, not an S x K one-hot)
        return jnp.zeros((k,), jnp.int32).at[c].add(1, mode="drop")

    flat = cls.reshape(-1, cls.shape[-1])
    return jax.vmap(count)(flat).reshape(cls.shape[:-1] + (k,))


def path_angle(moves, depth):
    """``Σ θ_j`` in degrees of the path ``moves[:depth+1]`` (``moves[0]`` = NO_MOVE):
    integer counts of each turn angle (:data:`~tgaco_jax.grid.TURN_CLASS`) times the angle,
    so the sum is the same in every order and layout."""
    return turns_angle(path_turns(moves, depth))


def turns_angle(turns):
    """``Σ θ_j`` in degrees from turn counts per angle class (``AntState.turns``)."""
    return fixed_dot(turns, TURN_CLASS_DEG)
