"""Pheromone models and deposit rules: node pheromone (Eqs. 10–11), edge pheromone (Eq. 7).

Two kinds of plug-in, each a small NamedTuple of functions (like optax's
``GradientTransformation``), chosen once from the static config:

* a :class:`Pheromone` layout says where τ lives and how an ant reads and deposits it:
  :data:`NODE` (one τ per cell, Eq. 10) or :data:`EDGE` (one τ per cell × move, Eq. 7);
* a :class:`DepositRule` says what an ant is ranked and paid by and who deposits how much:
  :data:`TGACO_RULE` (Eq. 11: f of Eq. 1, the best-so-far path early, every ant later) or
  :data:`ANT_SYSTEM` (Eq. 7: the path length L_k, every successful ant).

A new pheromone model is one new :class:`Pheromone` here, registered in :data:`PHEROMONES`.

The colony runs the update lazily (:func:`lazy_update`): evaporation is implied by a clock and
each cell's last-update iteration, and only the deposited cells are touched, so an iteration
costs what the ants walked, not the map.

Paths arrive as padded stacks: ``cells int32[A, S+1]`` (flat cell indices), ``moves
int32[A, S+1]`` (``moves[a, d]`` = the move that entered ``cells[a, d]``), and ``depth
int32[A]`` (the path is ``cells[a, :depth+1]``). Each path visits a cell at most once, so
a scatter-add deposits on each of its cells (or edges) exactly once.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp

from .loops import BLOCK, over_columns

__all__ = [
    "F_FLOOR",
    "evaporate",
    "clip_tau",
    "node_deposit",
    "edge_deposit",
    "deposit_amount",
    "tgaco_amounts",
    "ant_system_amounts",
    "node_entries",
    "edge_entries",
    "TauState",
    "init_state",
    "init_tau",
    "store_capacity",
    "tau_bytes",
    "SLOTTED_SHARE",
    "read_log_tau",
    "LogTau",
    "log_tau_table",
    "use_log_table",
    "LOG_TABLE_READS",
    "true_tau",
    "lazy_update",
    "deposit_paths",
    "Pheromone",
    "NODE",
    "EDGE",
    "PHEROMONES",
    "DepositRule",
    "DepositMeasure",
    "MEASURES",
    "TGACO_RULE",
    "ANT_SYSTEM",
    "DEPOSITS",
]

#: The smallest objective a deposit divides by.
F_FLOOR = 1e-3


def evaporate(tau, rho):
    """The first term of Eqs. (7) and (10): ``τ ← (1 − ρ)·τ``."""
    return tau * (1.0 - rho)


def clip_tau(tau, tau_min, tau_max):
    """Optional bounds ``[τ_min, τ_max]`` (0 and ∞ leave τ unbounded), and never above the
    largest float32: an overflow to ∞ would make every log-weight infinite."""
    return jnp.clip(tau, tau_min, jnp.minimum(tau_max, jnp.finfo(jnp.float32).max))


def _path_mask(depth, width):
    return jnp.arange(width)[None, :] <= depth[:, None]  # (A, S+1)


def node_deposit(tau, cells, moves, depth, amount):
    """Eqs. (10)–(11): ``Δτ_j = Σ_k amount_k`` over the paths k passing node j.

    ``amount float32[A]``; a zero amount deposits nothing (failed ants). ``moves`` is unused
    (a node model does not care how a cell was entered).
    """
    n = tau.shape[0]
    on = _path_mask(depth, cells.shape[1]) & (amount[:, None] != 0)
    idx = jnp.where(on, cells, n)  # out of range -> dropped
    val = jnp.broadcast_to(amount[:, None], cells.shape)
    return tau.at[idx.ravel()].add(val.ravel(), mode="drop")


def edge_deposit(tau, cells, moves, depth, amount):
    """Eq. (7): ``Δτ_ij = Σ_k amount_k`` over the paths k using edge (i, move).

    The edge of step d is ``(cells[d], moves[d+1])``.
    """
    n = tau.shape[0]
    width = cells.shape[1]
    on = (jnp.arange(width - 1)[None, :] < depth[:, None]) & (amount[:, None] != 0)
    idx = jnp.where(on, cells[:, :-1] * 26 + moves[:, 1:], n * 26)
    val = jnp.broadcast_to(amount[:, None], idx.shape)
    flat = tau.reshape(-1).at[idx.ravel()].add(val.ravel(), mode="drop")
    return flat.reshape(tau.shape)


def node_entries(cells, moves_next, cols, depth, amount):
    """The deposits of Eqs. (10)–(11) in columns ``cols`` of the paths, as flat entries of the
    store: ``(index int32[E], amount float32[E])``, one entry per path cell (``-1`` past a
    path's end or for a zero amount: dropped). ``cells int32[P, C]`` are the stacks' columns
    ``cols int32[C]``; ``moves_next`` (the columns ``cols + 1`` of the moves) is unused: a
    node model does not care how a cell was left."""
    on = (cols[None, :] <= depth[:, None]) & (amount[:, None] != 0)
    idx = jnp.where(on, cells, -1)
    return idx.ravel(), jnp.broadcast_to(amount[:, None], cells.shape).ravel()


def edge_entries(cells, moves_next, cols, depth, amount):
    """The deposits of Eq. (7) in columns ``cols`` as flat entries into the ``[N, 26]`` store:
    step d of a path is the edge ``(cells[d], moves[d+1])``, index ``cells[d]·26 + moves[d+1]``."""
    on = (cols[None, :] < depth[:, None]) & (amount[:, None] != 0)
    idx = jnp.where(on, cells * 26 + moves_next, -1)
    return idx.ravel(), jnp.broadcast_to(amount[:, None], idx.shape).ravel()


class TauState(NamedTuple):
    """The pheromone with lazy evaporation: each row remembers the iteration it was last
    brought up to date (``last``); its true τ at iteration ``t`` is
    ``max(store·(1 − ρ)^(t − last), τ_min)`` (the upper bound is applied on deposit).

    A *slotted* store (``slot`` not ``None``, :func:`init_tau` with a capacity) keeps rows only
    for the cells that ever received a deposit: ``slot int32[N]`` gives a cell's row (−1:
    none yet, read as the spare last row, which stays τ0), and rows are handed out in order
    (``count``). It holds the same values as the dense store, in far less memory when a run
    can touch only a small part of a big map (the edge pheromone of ACO: 26 values a cell).
    """

    store: jax.Array  # float32[R] (node) or float32[R, 26] (edge): τ as of ``last``
    last: jax.Array  # int32[R], the iteration each row's values are up to date for
    t: jax.Array  # int32[], the iteration the colony is in
    slot: Any = None  # int32[N], the row of each cell (−1 = none yet), or None: row = cell
    count: Any = None  # int32[], rows handed out (slotted store only)

    def log_at(self, cells, raw, log_keep, tau_min):
        """``log τ`` of the stored values ``raw`` of ``cells`` now (:func:`read_log_tau`)."""
        return _decayed_log(raw, self.t - self.last[cells], log_keep, tau_min)


def init_state(store) -> TauState:
    """τ0 everywhere (``store`` from the layout's ``init``), up to date at iteration 0."""
    n = store.shape[0]
    return TauState(store, jnp.zeros((n,), jnp.int32), jnp.int32(0))


def init_tau(layout: Pheromone, n_cells: int, tau0, capacity: int = 0) -> TauState:
    """The colony's first pheromone: dense (``capacity`` 0: one row a cell) or slotted with
    ``capacity`` rows (plus the spare τ0 row); see :func:`store_capacity`."""
    if not capacity:
        return init_state(layout.init(n_cells, tau0))
    return TauState(
        layout.init(capacity + 1, tau0),
        jnp.zeros((capacity + 1,), jnp.int32),
        jnp.int32(0),
        jnp.full((n_cells,), -1, jnp.int32),
        jnp.int32(0),
    )


#: How many entries of a :class:`LogTau` table a colony computes per value its ants read
#: at the least (:func:`use_log_table`).
LOG_TABLE_READS = 1

#: A slotted store is used where it needs at most this share of the dense store's memory.
SLOTTED_SHARE = 0.5


def store_capacity(layout: Pheromone, n_cells: int, n_iters: int, n_ants: int, n_steps: int):
    """Rows a slotted store needs so that it can never run out, or 0 (dense is smaller).

    Every iteration at most ``n_ants + 1`` paths deposit (the ants and the best-so-far path),
    each on at most ``n_steps + 1`` cells, so ``n_iters·(n_ants + 1)·(n_steps + 1)`` rows
    always suffice. Only the edge layout (26 values a cell) is worth slotting: a node row is
    one value, as small as its slot."""
    if layout.values_per_cell == 1:
        return 0
    rows = n_iters * (n_ants + 1) * (n_steps + 1)
    dense = n_cells * (layout.values_per_cell + 1)
    slotted = n_cells + (rows + 1) * (layout.values_per_cell + 1)
    return rows if slotted <= SLOTTED_SHARE * dense else 0


def tau_bytes(layout: Pheromone, n_cells: int, capacity: int) -> int:
    """Bytes of a :class:`TauState` (values and clocks; the slots of a slotted one)."""
    w = layout.values_per_cell
    if not capacity:
        return 4 * n_cells * (w + 1)
    return 4 * (n_cells + (capacity + 1) * (w + 1))


def _assign_rows(state: TauState, cell):
    """Rows for the cells ``cell int32[E]`` (−1 = none) of a slotted store: cells without
    one get the next free rows, one each however often a cell repeats. Returns the new
    state and each entry's row (−1 for none)."""
    n = state.slot.shape[0]
    safe = jnp.where(cell < 0, n, cell)
    have = state.slot.at[safe].get(mode="fill", fill_value=0)
    key = jnp.where((cell >= 0) & (have < 0), cell, n)  # cells still without a row
    sk = jnp.sort(key)
    first = (sk < n) & (sk != jnp.concatenate([jnp.full((1,), -1, sk.dtype), sk[:-1]]))
    new_row = state.count + jnp.cumsum(first) - 1
    slot = state.slot.at[jnp.where(first, sk, n)].set(new_row, mode="drop")
    count = state.count + jnp.sum(first).astype(jnp.int32)
    row = slot.at[safe].get(mode="fill", fill_value=-1)
    return state._replace(slot=slot, count=count), row


def _decay(keep, age):
    """``keep ** age`` with ``0 ** 0 = 1`` (ρ = 1 evaporates everything but this iteration's)."""
    return jnp.where(age == 0, 1.0, jnp.power(keep, age.astype(jnp.float32)))


def _decayed_log(raw, age, log_keep, tau_min):
    """``max(log raw + age·log(1 − ρ), log τ_min)``, floored at ``log 1e-30``."""
    decayed = jnp.log(jnp.maximum(raw, 1e-30)) + jnp.where(age == 0, 0.0, age * log_keep)
    return jnp.maximum(decayed, jnp.log(jnp.maximum(tau_min, 1e-30)))


def read_log_tau(state: TauState, cells, raw, log_keep, tau_min):
    """``log τ`` of stored values ``raw`` of ``cells`` at the current iteration:
    ``max(log raw + (t − last)·log(1 − ρ), log τ_min)``, floored at ``log 1e-30`` (no
    transcendental beyond the log Eq. (6) needs anyway). A :class:`LogTau` table holds
    these values already: ``raw`` is returned as it is."""
    return state.log_at(cells, raw, log_keep, tau_min)


class LogTau(NamedTuple):
    """``log τ`` of every row at one iteration (:func:`log_tau_table`): what
    :func:`read_log_tau` computes, once a row instead of once a read. A walk reads it with
    the layout's ``read`` as it reads a :class:`TauState` (same ``store`` and ``slot``)."""

    store: jax.Array  # float32[R] (node) or float32[R, 26] (edge): log τ at the iteration
    slot: Any = None  # the :class:`TauState`'s slots (a slotted store), or None

    def log_at(self, cells, raw, log_keep, tau_min):
        """The table holds ``log τ`` already: ``raw`` as it is."""
        return raw


def log_tau_table(state: TauState, log_keep, tau_min) -> LogTau:
    """:func:`read_log_tau` of every row, elementwise (O(rows)): the same value bit for bit
    that a walk would read from ``state`` at its iteration, computed once an iteration."""
    age = state.t - state.last
    age = age if state.store.ndim == 1 else age[:, None]
    return LogTau(_decayed_log(state.store, age, log_keep, tau_min), state.slot)


def use_log_table(layout: Pheromone, rows: int, n_ants: int, shape) -> bool:
    """Whether a colony's walks read τ from a :class:`LogTau` table (one log a row an
    iteration) rather than from the store (a clock gather and a log every read). An
    iteration reads at least ``n_ants·26·d`` values, ``d`` the ants' walk length, so the
    table pays where it has at most :data:`LOG_TABLE_READS` × ``n_ants·26·max(shape)``
    entries (a vectorised log costs a fraction of a gathered one): the small maps. The colony
    passes its size class's walk length as ``shape`` (``make_colony``)."""
    entries = rows * layout.values_per_cell
    return entries <= LOG_TABLE_READS * n_ants * 26 * max(shape)


def true_tau(state: TauState, rho, tau_min):
    """The true τ of every entry (O(cells): for tests and pictures, not for the colony)."""
    age = state.t - state.last
    d = _decay(1.0 - rho, age)
    d = d if state.store.ndim == 1 else d[:, None]
    return jnp.maximum(state.store * d, tau_min)


def _lazy_add(state: TauState, idx, amount, keep, tau_min, tau_max) -> TauState:
    """Add the deposits ``idx, amount`` of iteration ``state.t`` (the clock does not move).

    A row not yet touched this iteration (``last <= t``) is first brought up to date: its
    current τ (decayed, at least ``τ_min``) evaporated once more; a row already touched this
    iteration (``last = t + 1``) only receives the deposit. Then ``τ_max`` is applied (the
    amounts are never negative, so capping after every batch of entries is capping once)."""
    store = state.store
    w = 1 if store.ndim == 1 else store.shape[1]
    if state.slot is not None:  # cell entries to row entries, new cells get rows
        state, r = _assign_rows(state, jnp.where(idx < 0, -1, idx // w))
        idx = jnp.where(idx < 0, -1, r * w + idx % w)
    rows2 = store.reshape(-1, w)  # (R, W)
    n = rows2.shape[0]
    entry = jnp.where(idx < 0, n * w, idx)
    row = jnp.where(idx < 0, n, idx // w)
    was = state.last.at[row].get(mode="clip")  # the same indices as the scatter
    # mark the rows up to date right after reading them, with a value computed from what was
    # read (max(was, t + 1) = t + 1): XLA then updates `last` in place; a constant, or a
    # write after the store's updates, made it copy all N entries every iteration
    last = state.last.at[row].set(jnp.maximum(was, state.t + 1), mode="drop")
    done = was > state.t  # already brought up to date this iteration
    raw = rows2.at[row].get(mode="clip")
    age = jnp.where(done, 0, state.t - was)
    cur = jnp.maximum(raw * _decay(keep, age)[:, None], tau_min) * keep
    rows2 = rows2.at[row].set(jnp.where(done[:, None], raw, cur), mode="drop")
    flat = rows2.reshape(-1).at[entry].add(amount, mode="drop")
    cap = jnp.minimum(tau_max, jnp.finfo(jnp.float32).max)
    flat = flat.at[entry].set(jnp.minimum(flat.at[entry].get(mode="clip"), cap), mode="drop")
    return state._replace(store=flat.reshape(store.shape), last=last)


def lazy_update(state: TauState, idx, amount, rho, tau_min, tau_max) -> TauState:
    """One iteration of Eqs. (7)/(10)–(11) with work proportional to the deposits, not the map.

    Evaporation ``τ ← (1 − ρ)·τ`` of every cell is implied by the clock: ``t`` advances and an
    entry's age grows. The cells that receive a deposit (``idx``: flat entries of the store,
    ``-1`` = none; for the edge layout the cell's whole row of 26) are brought up to date —
    their current τ (decayed, at least ``τ_min``) evaporated once more — then the deposit is
    added and ``τ_max`` applied, and they are marked up to date for the next iteration. This
    equals the eager update (evaporate every cell, add, clip) up to float rounding, for every
    ρ in [0, 1], with no renormalisation and no pass over the map.
    """
    state = _lazy_add(state, idx, amount, 1.0 - rho, tau_min, tau_max)
    return state._replace(t=state.t + 1)


def deposit_paths(
    state: TauState,
    entries,
    cells,
    moves,
    depth,
    amount,
    rho,
    tau_min,
    tau_max,
    block: int = BLOCK,
) -> TauState:
    """:func:`lazy_update` with the deposits of whole paths, a block of ``block`` stack columns
    at a time up to the deepest paying path: the cost follows the paths, not the step budget.

    ``cells, moves``: padded stacks ``int32[P, S+1]``, or sequences of them (the colony's ants
    and its best-so-far path: each block gathers from every one, so nothing is joined at the
    stacks' full width); ``depth int32[P]``, ``amount float32[P]`` (0 = no deposit), in the
    same order; ``entries`` is the layout's (:attr:`Pheromone.entries`). The same update as
    one :func:`lazy_update` of all the entries; only the order in which several deposits on
    one entry are summed differs (column block by column block).
    """
    cells = tuple(cells) if isinstance(cells, list | tuple) else (cells,)
    moves = tuple(moves) if isinstance(moves, list | tuple) else (moves,)
    width = cells[0].shape[1]
    keep = 1.0 - rho

    def add(cols, st):
        at, nxt = jnp.minimum(cols, width - 1), jnp.minimum(cols + 1, width - 1)
        cc = jnp.concatenate([c[:, at] for c in cells], 0)
        mn = jnp.concatenate([m[:, nxt] for m in moves], 0)
        idx, val = entries(cc, mn, cols, depth, amount)
        return _lazy_add(st, idx, val, keep, tau_min, tau_max)

    # blocks past a run's own deepest paying path are no-ops (its entries are masked)
    state = over_columns(jnp.max(jnp.where(amount != 0, depth, -1)), add, state, block)
    return state._replace(t=state.t + 1)


def deposit_amount(q, f, ok):
    """``Q / f`` for the ants with ``ok``, else 0. ``f`` is floored at :data:`F_FLOOR`, so that
    a path of objective 0 (λ1 = 0 on a straight path) deposits a large but finite amount."""
    return jnp.where(ok, q / jnp.maximum(jnp.where(ok, f, 1.0), F_FLOOR), 0.0).astype(jnp.float32)


def tgaco_amounts(early, q, f_ants, success, f_best):
    """Eq. (11): who deposits how much.

    Early iterations: only the best-so-far path, ``Q / f_best``. Middle and late: every
    successful ant k, ``Q / f_k``. Returns ``(ant_amounts float32[A], best_amount float32[])``.
    """
    ants = deposit_amount(q, f_ants, success & ~early)
    best = deposit_amount(q, f_best, early & jnp.isfinite(f_best))
    return ants, best


def ant_system_amounts(early, q, f_ants, success, f_best):
    """Eq. (7), the Ant System: every successful ant k deposits ``Q / L_k``; the best-so-far
    path deposits nothing of its own. Returns ``(ant_amounts float32[A], 0)``."""
    return deposit_amount(q, f_ants, success), jnp.float32(0.0)


class Pheromone(NamedTuple):
    """A pheromone layout plug-in: where τ lives and how ants read and deposit it."""

    name: str
    #: ``init(n_cells, tau0) -> tau`` filled with τ0
    init: Callable
    #: ``read(tau: TauState, pos int32[], tgt int32[26]) -> (float32[26], rows)``: the stored
    #: τ of the 26 candidate moves and the rows whose clock (last update) they follow
    read: Callable
    #: ``deposit(tau, cells, moves, depth, amount) -> tau``: add every path's amount (eager)
    deposit: Callable
    #: float32 values per map cell (for memory estimates)
    values_per_cell: int
    #: ``entries(cells, moves_next, cols, depth, amount) -> (index, amount)``: the deposits of
    #: stack columns ``cols`` as flat entries of the store, for :func:`lazy_update`
    entries: Callable


#: One τ per cell (Eq. 10): an ant reads τ of the cell a move leads to.
NODE = Pheromone(
    "node",
    lambda n, tau0: jnp.full((n,), tau0, dtype=jnp.float32),
    lambda tau, pos, tgt: (tau.store[tgt], tgt),
    node_deposit,
    1,
    node_entries,
)


def _edge_row(tau: TauState, pos):
    """The 26 stored τ of cell ``pos`` and their row (a slotted store: the cell's row, or the
    spare τ0 row when the cell never received a deposit)."""
    if tau.slot is None:
        return tau.store[pos], pos
    r = tau.slot[pos]
    r = jnp.where(r < 0, tau.store.shape[0] - 1, r)
    return tau.store[r], r


#: One τ per cell and move direction (Eq. 7): an ant reads the row of its current cell.
EDGE = Pheromone(
    "edge",
    lambda n, tau0: jnp.full((n, 26), tau0, dtype=jnp.float32),
    lambda tau, pos, tgt: _edge_row(tau, pos),
    edge_deposit,
    26,
    edge_entries,
)
#: Every layout by its ``Config.pheromone`` name.
PHEROMONES: dict[str, Pheromone] = {p.name: p for p in (NODE, EDGE)}


class DepositRule(NamedTuple):
    """A deposit-rule plug-in: who deposits how much (Eq. 11 or Eq. 7)."""

    name: str
    #: ``amounts(early, params, cost, success, best_cost) -> (float32[A], float32[])``
    amounts: Callable


class DepositMeasure(NamedTuple):
    """A deposit-measure plug-in: the value of a path that ranks the ants (the best-so-far
    path is the least of it) and that a deposit divides Q by — the paper's L (Eqs. 7, 11:
    the length) or f of Eq. (1)."""

    name: str
    #: ``cost(distance, angle, problem) -> float32[A]`` (lower is better)
    cost: Callable


def _objective_cost(distance, angle, problem):
    """Eq. (1): ``f = λ1·Σl + λ2·Σθ`` (the two products kept apart, so no layout fuses them
    into one multiply-add: the same bits in a plan, a sweep and on any device)."""
    a, b = jax.lax.optimization_barrier((problem.lambda1 * distance, problem.lambda2 * angle))
    return a + b


#: TGACO, Eq. (11): the best-so-far path early, every successful ant later.
TGACO_RULE = DepositRule("tgaco", lambda e, p, f, ok, fb: tgaco_amounts(e, p.q, f, ok, fb))
#: Classic ACO, Eq. (7): every successful ant.
ANT_SYSTEM = DepositRule(
    "ant_system", lambda e, p, f, ok, fb: ant_system_amounts(e, p.q, f, ok, fb)
)
#: These two rules by their ``Config.deposit`` names (the Ant System family's others:
#: :data:`tgaco_jax.engine.deposits.DEPOSIT_RULES`).
DEPOSITS: dict[str, DepositRule] = {r.name: r for r in (TGACO_RULE, ANT_SYSTEM)}


def _length_cost(distance, angle, problem):
    """The path length ``Σ l`` (Eqs. 7 and 11 as the paper writes them: ``Q / L``)."""
    return distance


#: f of Eq. (1): the ants are ranked and paid by the objective they are scored by.
OBJECTIVE_MEASURE = DepositMeasure("objective", _objective_cost)
#: L of Eqs. (7) and (11): ranked and paid by the length.
LENGTH_MEASURE = DepositMeasure("length", _length_cost)
#: Every measure by its ``Config.deposit_measure`` name.
MEASURES: dict[str, DepositMeasure] = {m.name: m for m in (OBJECTIVE_MEASURE, LENGTH_MEASURE)}
