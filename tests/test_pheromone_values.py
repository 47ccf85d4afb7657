"""Pheromone building blocks by hand: the deposit floor, unit amounts, sentinels, store shapes.

Each test pins a value that a plausible slip would change (found by mutation testing of
``engine/pheromone.py``, TESTING.md): the floor of Q/f, deposits of exactly 1, the
out-of-range index of masked entries on maps wider than 26 cells, the slotted store's spare row.
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as hst

from tgaco_jax.engine import pheromone as ph


def test_deposit_amount_floors_f_at_f_floor_only():
    ok = jnp.asarray([True, True, True, False])
    f = jnp.asarray([0.0, 0.5, 4.0, 2.0], jnp.float32)
    got = np.asarray(ph.deposit_amount(jnp.float32(10.0), f, ok))
    np.testing.assert_allclose(got, [10.0 / ph.F_FLOOR, 20.0, 2.5, 0.0], rtol=1e-6)
    assert ph.F_FLOOR == pytest.approx(1e-3)


def test_an_amount_of_exactly_one_is_deposited():
    cells = jnp.asarray([[0, 1, 2]], jnp.int32)
    moves = jnp.asarray([[26, 3, 4]], jnp.int32)
    depth = jnp.asarray([2], jnp.int32)
    one = jnp.asarray([1.0], jnp.float32)
    node = np.asarray(ph.node_deposit(jnp.zeros(5, jnp.float32), cells, None, depth, one))
    np.testing.assert_array_equal(node, [1, 1, 1, 0, 0])
    edge = np.asarray(ph.edge_deposit(jnp.zeros((5, 26), jnp.float32), cells, moves, depth, one))
    assert edge[0, 3] == 1 and edge[1, 4] == 1 and edge.sum() == 2
    cols = jnp.arange(3, dtype=jnp.int32)
    idx, val = ph.node_entries(cells, None, cols, depth, one)
    np.testing.assert_array_equal(np.asarray(idx), [0, 1, 2])
    np.testing.assert_array_equal(np.asarray(val), [1, 1, 1])
    moves_next = jnp.asarray([[3, 4, 0]], jnp.int32)  # the columns cols + 1 of the moves
    idx, val = ph.edge_entries(cells, moves_next, cols, depth, one)
    np.testing.assert_array_equal(np.asarray(idx), [0 * 26 + 3, 1 * 26 + 4, -1])
    np.testing.assert_array_equal(np.asarray(val), [1, 1, 1])


def test_edge_deposit_past_a_path_end_touches_nothing_on_a_wide_map():
    """Entries past a path's end go out of range — also where the map has more than 26 cells
    (an index of 26·26 would land inside a 40-cell store)."""
    n = 40
    tau = jnp.ones((n, 26), jnp.float32)
    cells = jnp.asarray([[0, 1, 2, 3]], jnp.int32)
    moves = jnp.asarray([[26, 5, 5, 5]], jnp.int32)
    got = np.asarray(ph.edge_deposit(tau, cells, moves, jnp.asarray([1], jnp.int32), jnp.ones(1)))
    want = np.ones((n, 26), np.float32)
    want[0, 5] += 1.0  # the one step of a depth-1 path
    np.testing.assert_array_equal(got, want)


@pytest.mark.parametrize("layout, width", [(ph.NODE, None), (ph.EDGE, 26)])
def test_store_shapes_dense_by_default_slotted_with_a_spare_row(layout, width):
    dense = ph.init_tau(layout, 10, jnp.float32(2.0))
    assert dense.slot is None and dense.store.shape[0] == 10
    slotted = ph.init_tau(layout, 10, jnp.float32(2.0), capacity=4)
    rows = (5,) if width is None else (5, width)
    assert slotted.store.shape == rows and slotted.last.shape == (5,)
    np.testing.assert_array_equal(np.asarray(slotted.store), np.full(rows, 2.0))
    np.testing.assert_array_equal(np.asarray(slotted.slot), np.full(10, -1))
    assert int(slotted.count) == 0


def test_store_capacity_by_hand_on_both_sides_of_the_slotted_share():
    """``store_capacity``: 0 for the node layout; for the edge layout the rows
    n_iters·(n_ants + 1)·(n_steps + 1) when the slotted store takes at most
    SLOTTED_SHARE = 0.5 of the dense one (n·27 values), else 0. On 10,000 cells: 4,529 rows
    take 0.490 of the dense store (slotted), 4,729 rows 0.510 (dense)."""
    assert ph.SLOTTED_SHARE == 0.5
    assert ph.store_capacity(ph.NODE, 10_000, 1, 0, 10) == 0
    assert ph.store_capacity(ph.EDGE, 10_000, 1, 0, 4528) == 4529
    assert ph.store_capacity(ph.EDGE, 10_000, 1, 0, 4728) == 0
    # the 62 M-cell map of BENCHMARKS.md: 50 iterations x 51 paths x 4,853 stack cells
    assert ph.store_capacity(ph.EDGE, 389 * 313 * 511, 50, 50, 4852) == 50 * 51 * 4853
    assert ph.tau_bytes(ph.EDGE, 100, 0) == 4 * 100 * 27
    assert ph.tau_bytes(ph.EDGE, 100, 9) == 4 * (100 + 10 * 27)


def test_read_log_tau_decays_by_age_and_floors_by_hand():
    """log τ read at iteration t: log(max(raw, 1e-30)) + (t − last)·log(1 − ρ), at least
    log τ_min — here t = 5, ρ = 0.5, raw 2 aged 0, 1, 2 and 5 iterations, and a tiny raw."""
    st = ph.init_tau(ph.NODE, 5, jnp.float32(2.0))
    st = st._replace(
        store=jnp.asarray([2.0, 2.0, 2.0, 2.0, 1e-40], jnp.float32),
        last=jnp.asarray([5, 4, 3, 0, 5], jnp.int32),
        t=jnp.int32(5),
    )
    cells = jnp.arange(5, dtype=jnp.int32)
    log_keep = jnp.log(jnp.float32(0.5))
    got = np.asarray(ph.read_log_tau(st, cells, st.store, log_keep, jnp.float32(0.0)))
    np.testing.assert_allclose(got, np.log([2.0, 1.0, 0.5, 2.0 / 32, 1e-30]), rtol=1e-5, atol=1e-6)
    bounded = np.asarray(ph.read_log_tau(st, cells, st.store, log_keep, jnp.float32(0.1)))
    np.testing.assert_allclose(bounded, np.log([2.0, 1.0, 0.5, 0.1, 0.1]), rtol=1e-5, atol=1e-6)


def test_store_capacity_at_the_exact_share():
    """54 cells, dense 54·27 = 1458 values: 24 rows make the slotted store exactly half
    (54 + 25·27 = 729) — slotted; 25 rows (756) — dense."""
    assert ph.store_capacity(ph.EDGE, 54, 1, 0, 23) == 24
    assert ph.store_capacity(ph.EDGE, 54, 1, 0, 24) == 0


def test_slotted_rows_when_the_smallest_new_cell_is_one():
    st = ph.init_tau(ph.EDGE, 10, jnp.float32(1.0), capacity=4)
    st, rows = ph._assign_rows(st, jnp.array([5, 1, 1], jnp.int32))
    np.testing.assert_array_equal(rows, [1, 0, 0])
    assert int(st.count) == 2


def _slotted_deposit(amount: float, second: float = 0.0):
    """One slotted edge update with two paths of depth 2 in stacks 4 wide (the columns past a
    path's end hold junk) and the true τ afterwards (ρ = 0.5, τ0 = 1)."""
    st = ph.init_tau(ph.EDGE, 12, jnp.float32(1.0), capacity=8)
    cells = jnp.asarray([[3, 4, 5, 11], [7, 8, 9, 10]], jnp.int32)
    moves = jnp.asarray([[26, 2, 6, 9], [26, 1, 3, 4]], jnp.int32)
    depth = jnp.asarray([2, 2], jnp.int32)
    amt = jnp.asarray([amount, second], jnp.float32)  # by default the second pays nothing
    st = ph.deposit_paths(
        st,
        ph.EDGE.entries,
        cells,
        moves,
        depth,
        amt,
        jnp.float32(0.5),
        jnp.float32(0.0),
        jnp.float32(np.inf),
        block=2,
    )
    return st, np.asarray(ph.true_tau(st, jnp.float32(0.5), jnp.float32(0.0)))


def test_a_slotted_deposit_touches_only_the_paying_paths_edges():
    st, tau = _slotted_deposit(3.0)
    slot = np.asarray(st.slot)
    assert int(st.count) == 2 and list(np.flatnonzero(slot >= 0)) == [3, 4]
    want = np.full((9, 26), 0.5)  # every row evaporated once (the spare row too)
    want[slot[3], 2] += 3.0  # step 0: cell 3 left by move 2
    want[slot[4], 6] += 3.0  # step 1: cell 4 left by move 6
    np.testing.assert_allclose(tau, want, rtol=1e-6)


def test_a_slotted_deposit_of_exactly_one_is_made():
    st, tau = _slotted_deposit(1.0)
    assert int(st.count) == 2
    assert tau[np.asarray(st.slot)[3], 2] == pytest.approx(1.5)
    st, tau = _slotted_deposit(1.0, 1.0)  # every path pays exactly 1
    slot = np.asarray(st.slot)
    assert int(st.count) == 4
    assert tau[slot[3], 2] == pytest.approx(1.5) and tau[slot[8], 3] == pytest.approx(1.5)


def test_log_tau_table_holds_what_a_walk_reads_by_hand():
    """The table of the hand-checked case above: every row's read, and the table itself read
    through :func:`read_log_tau` is returned as it is (no second decay)."""
    st = ph.init_tau(ph.NODE, 5, jnp.float32(2.0))._replace(
        store=jnp.asarray([2.0, 2.0, 2.0, 2.0, 1e-40], jnp.float32),
        last=jnp.asarray([5, 4, 3, 0, 5], jnp.int32),
        t=jnp.int32(5),
    )
    log_keep = jnp.log(jnp.float32(0.5))
    table = ph.log_tau_table(st, log_keep, jnp.float32(0.1))
    assert isinstance(table, ph.LogTau) and table.slot is None
    np.testing.assert_allclose(table.store, np.log([2.0, 1.0, 0.5, 0.1, 0.1]), rtol=1e-5, atol=1e-6)
    raw, cells = ph.NODE.read(table, jnp.int32(0), jnp.asarray([3, 1], jnp.int32))
    got = ph.read_log_tau(table, cells, raw, log_keep, jnp.float32(0.1))
    np.testing.assert_allclose(got, np.log([0.1, 1.0]), rtol=1e-5, atol=1e-6)


@settings(max_examples=25, deadline=None)
@given(
    kind=hst.sampled_from(["node", "edge", "slotted"]),
    rho=hst.floats(0.0, 1.0),
    tau_min=hst.sampled_from([0.0, 1e-3, 0.5]),
    seed=hst.integers(0, 2**16),
)
def test_log_tau_table_equals_every_read_bit_for_bit(kind, rho, tau_min, seed):
    """The table a colony computes once an iteration holds, for every row, exactly the bits a
    walk's read of the store gives (node, edge and slotted edge stores; any age, ρ, τ_min)."""
    rng = np.random.default_rng(seed)
    layout = ph.NODE if kind == "node" else ph.EDGE
    state = ph.init_tau(layout, 12, jnp.float32(1.0), capacity=5 if kind == "slotted" else 0)
    rows = state.store.shape[0]
    state = state._replace(
        store=jnp.asarray(rng.uniform(0.0, 3.0, state.store.shape), jnp.float32),
        last=jnp.asarray(rng.integers(0, 9, rows), jnp.int32),
        t=jnp.int32(8),
    )
    if kind == "slotted":
        state = state._replace(slot=jnp.asarray(rng.integers(-1, 5, 12), jnp.int32))
    log_keep = jnp.log(1.0 - jnp.float32(rho))
    table = ph.log_tau_table(state, log_keep, jnp.float32(tau_min))
    tgt = jnp.arange(12, dtype=jnp.int32)[:, None] + jnp.zeros((1, 26), jnp.int32)
    for pos in range(12):
        want_raw, want_cells = layout.read(state, jnp.int32(pos), tgt[pos] % 12)
        want = ph.read_log_tau(state, want_cells, want_raw, log_keep, jnp.float32(tau_min))
        got_raw, got_cells = layout.read(table, jnp.int32(pos), tgt[pos] % 12)
        got = ph.read_log_tau(table, got_cells, got_raw, log_keep, jnp.float32(tau_min))
        np.testing.assert_array_equal(np.asarray(got), np.asarray(want))


def test_the_log_table_is_used_on_small_maps_only():
    """At most LOG_TABLE_READS · ants · 26 · the longest side entries: paper-20 and paper-30
    with 50 ants (8,000 ≤ 26,000 and 27,000 ≤ 39,000), not paper-100 (10⁶ > 130,000) nor the
    edge store of paper-20 (26 values a cell: 208,000 > 26,000); the bound itself is in."""
    assert ph.LOG_TABLE_READS == 1
    assert ph.use_log_table(ph.NODE, 20**3, 50, (20, 20, 20))
    assert ph.use_log_table(ph.NODE, 30**3, 50, (30, 30, 30))
    assert not ph.use_log_table(ph.NODE, 100**3, 50, (100, 100, 100))
    assert not ph.use_log_table(ph.EDGE, 20**3, 50, (20, 20, 20))
    assert ph.use_log_table(ph.NODE, 26 * 40, 1, (40, 2, 13))
    assert not ph.use_log_table(ph.NODE, 26 * 40 + 1, 1, (40, 2, 13))
    assert ph.use_log_table(ph.EDGE, 40, 1, (40, 1, 1))
    assert not ph.use_log_table(ph.EDGE, 41, 1, (40, 1, 1))
