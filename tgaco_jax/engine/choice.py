"""The choice of a move, Eq. (6): the candidates of DESIGN §3 (legal, not blocked, within the
turn, pitch and length limits), their log-space weights ``α·log τ + β·log η`` (plus TGACO-plus's
straightness, turn penalty and geodesic pull), and the roulette wheel that draws one.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from ..grid import (
    MOVE_LENGTHS,
    MOVES,
    TURN_EXT,
    octile_xyz,
)
from ..problem import LENGTH_TOL
from .ant import AntState, WalkTables
from .paths import path_distance
from .pheromone import TauState, read_log_tau
from .plugins import Plugins
from .rules import roulette

__all__ = [
    "Choice",
    "make_choice",
    "turn_logits",
    "candidate_mask",
    "choice_logits",
    "move_weights",
    "move_probabilities",
    "roulette",
]


_TURN_90 = (TURN_EXT[:, :26] / 90.0).astype(np.float32)  # (27, 26) θ(prev, m) / 90°, 0 at the start
_MX, _MY, _MZ = (np.ascontiguousarray(MOVES[:, a]) for a in range(3))  # (26,) each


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
    q0: jax.Array  # float32[], ACS: the share of greedy moves (the pseudo-random rule)
    tau0: jax.Array  # float32[], τ0: what ACS's local update pulls a used entry towards
    xi: jax.Array  # float32[], ξ, ACS's local evaporation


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
        q0=jnp.asarray(params.q0, jnp.float32),
        tau0=jnp.asarray(params.tau0, jnp.float32),
        xi=jnp.asarray(params.xi, jnp.float32),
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
    """Eq. (6) in log space: ``α·log τ_j + β·log η_j`` plus the bias plug-in's terms
    (:mod:`~tgaco_jax.engine.bias`), −inf off the mask."""
    raw, cells = plugins.pheromone.read(tau, ant.pos, tgt)
    log_tau = read_log_tau(tau, cells, raw, ch.log_keep, ch.tau_min)
    log_eta = plugins.heuristic.log_eta(ch.log_eta, ant.xyz, tab.goal_xyz)
    logits = ch.alpha * log_tau + ch.beta * log_eta
    prev = ant.moves[ant.depth] if prev is None else prev
    logits = plugins.bias.apply(logits, ant, tab, ch, tgt, prev)  # TGACO-plus's terms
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
