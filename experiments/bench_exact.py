"""The exact planners, compiled, against their pure-Python searches and an independent Dijkstra.

Usage (from the repository root)::

    python experiments/bench_exact.py        # writes experiments/results/exact.json

For each built-in map (``paper-20/30/100``, ``walls-20/30``; ``optimal`` on maps of at most
30³ cells), four random 30³ box maps and a sample of the MovingAI Warframe ``Simple``
scenarios (``../shared/data``; left out, saying so, when absent):

* **A\\*** and **optimal** (λ1 = 0.8, λ2 = 0.2, max_turn_deg = 90), compiled: the time of
  their searches (``search_cells``, ``state_search``: best of 3 after a warm-up, the
  legal-move mask given), states expanded and expanded states a second;
* the same searches in pure Python (``experiments/python_search.py``, the heapq A* the
  package ran before: one run each), their states a second, and whether they return the
  same path and the same number of expanded states;
* an independent exact search, scipy's ``sparse.csgraph.dijkstra`` on the whole graph (cells
  for A*; every (cell, incoming move) state for ``optimal``, the graph built with NumPy):
  its optimum against ours (equal to 1e-9), and its time with the graph's construction;
* MovingAI: A*'s cost against the published optimal cost of every sampled scenario.
"""

from __future__ import annotations

import argparse
import importlib.util
import statistics
import sys
import time
from pathlib import Path

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from tgaco_jax.grid import MOVE_LENGTHS, flat_offsets
from tgaco_jax.maps import load_3dmap, load_3dscen, load_map, random_boxes
from tgaco_jax.planners.astar import astar, search_cells
from tgaco_jax.planners.optimal import allowed_masks, move_costs, optimal, state_search
from tgaco_jax.provenance import environment
from tgaco_jax.world import legal_move_mask

HERE = Path(__file__).resolve().parent
OUT = HERE / "results" / "exact.json"
FIGURES: dict = {}
SCEN = HERE.parents[1] / "shared" / "data" / "warframe" / "Simple.3dmap.3dscen"
BUILTIN = ("paper-20", "paper-30", "paper-100", "walls-20", "walls-30")
OPTIMAL_MAX_CELLS = 30**3
LAMBDAS = (0.8, 0.2)

_spec = importlib.util.spec_from_file_location("python_search", HERE / "python_search.py")
python_search = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(python_search)


def _flat(cell, shape) -> int:
    return int(np.ravel_multi_index(tuple(int(v) for v in cell), shape))


def _edges(lg: np.ndarray, moves):
    """``(source cells, move)`` pairs of every legal move ``m`` in ``moves``."""
    flat = lg.reshape(-1)
    for m in moves:
        src = np.flatnonzero((flat >> np.uint32(m)) & 1)
        yield m, src


def csgraph_cells(lg: np.ndarray, s, g) -> tuple[float, float]:
    """``(shortest length, seconds)`` by csgraph's Dijkstra on the cell graph."""
    t0 = time.perf_counter()
    off = flat_offsets(lg.shape)
    rows, cols, w = [], [], []
    for m, src in _edges(lg, range(26)):
        rows.append(src)
        cols.append(src + off[m])
        w.append(np.full(len(src), MOVE_LENGTHS[m]))
    n = lg.size
    graph = csr_matrix((np.concatenate(w), (np.concatenate(rows), np.concatenate(cols))), (n, n))
    d = dijkstra(graph, indices=_flat(s, lg.shape), min_only=True)
    return float(d[_flat(g, lg.shape)]), time.perf_counter() - t0


def csgraph_states(lg: np.ndarray, s, g) -> tuple[float, float]:
    """``(optimal f, seconds)`` by csgraph's Dijkstra on every (cell, incoming move) state:
    state ``c·27 + d``, the start ``s·27 + 26``, the goal any of its 27."""
    t0 = time.perf_counter()
    off = flat_offsets(lg.shape)
    allowed = allowed_masks(90.0, 90.0)
    costs = np.asarray(move_costs(*LAMBDAS))
    rows, cols, w = [], [], []
    for m, src in _edges(lg, range(26)):
        for d in range(27):
            if allowed[d] >> m & 1:
                rows.append(src * 27 + d)
                cols.append((src + off[m]) * 27 + m)
                w.append(np.full(len(src), costs[d, m]))
    n = lg.size * 27
    graph = csr_matrix((np.concatenate(w), (np.concatenate(rows), np.concatenate(cols))), (n, n))
    d = dijkstra(graph, indices=_flat(s, lg.shape) * 27 + 26, min_only=True)
    goal = _flat(g, lg.shape) * 27
    return float(d[goal : goal + 27].min()), time.perf_counter() - t0


def best_of(fn, *args, repeats: int = 3, **kwargs):
    """``(least seconds, result)`` of ``repeats`` calls after one warm-up."""
    fn(*args, **kwargs)
    best, res = np.inf, None
    for _ in range(repeats):
        t, res = timed(fn, *args, **kwargs)
        best = min(best, t)
    return best, res


def timed(fn, *args, **kwargs):
    t0 = time.perf_counter()
    out = fn(*args, **kwargs)
    return time.perf_counter() - t0, out


def measure(name: str, occ: np.ndarray, s, g) -> dict:
    """Every figure of one query: compiled, pure Python, csgraph."""
    lg = legal_move_mask(occ, "strict")
    a = astar(occ, s, g, legal=lg)
    t_a, _ = best_of(search_cells, lg, np.asarray(s), np.asarray(g))
    t_pa, (flat, exp_pa) = timed(python_search.search_cells, lg, s, g)
    row = {
        "map": name,
        "cells": int(occ.size),
        "astar_s": t_a,
        "astar_expanded": a.extras["expanded"],
        "astar_python_s": t_pa,
        "astar_same": bool(
            flat is not None
            and np.ravel_multi_index(a.path.T, occ.shape).tolist() == flat
            and exp_pa == a.extras["expanded"]
        ),
        "astar_length": a.distance,
    }
    ref, row["csgraph_cells_s"] = csgraph_cells(lg, s, g)
    row["astar_exact"] = bool(abs(ref - a.distance) < 1e-9)
    if occ.size <= OPTIMAL_MAX_CELLS:
        o = optimal(occ, s, g, legal=lg)
        allowed = allowed_masks(90.0, 90.0)
        t_o, _ = best_of(state_search, lg, np.asarray(s), np.asarray(g), *LAMBDAS, allowed)
        t_po, (found, parent, exp_po) = timed(
            python_search.state_search, lg, s, g, *LAMBDAS, allowed
        )
        states = [found]
        while states[-1] in parent:
            states.append(parent[states[-1]])
        cells = [st // 27 for st in states[::-1]]
        f_ref, row["csgraph_states_s"] = csgraph_states(lg, s, g)
        row.update(
            optimal_s=t_o,
            optimal_expanded=o.extras["expanded"],
            optimal_python_s=t_po,
            optimal_same=bool(
                np.ravel_multi_index(o.path.T, occ.shape).tolist() == cells
                and exp_po == o.extras["expanded"]
            ),
            optimal_f=o.objective,
            optimal_exact=bool(abs(f_ref - o.objective) < 1e-9),
        )
    return row


def movingai(n: int) -> dict | None:
    """A* on ``n`` scenarios spread over the Simple set: published cost, compiled and pure
    Python times."""
    if not SCEN.exists():
        return None
    occ = load_3dmap(SCEN.with_name("Simple.3dmap"))
    scen = load_3dscen(SCEN, shape=occ.shape)
    chosen = scen[:: max(1, len(scen) // n)][:n]
    lg = legal_move_mask(occ, "strict")
    at_cost, fast, slow, expanded = 0, [], [], []
    for sc in chosen:
        a = astar(occ, sc.start, sc.goal, legal=lg)
        at_cost += bool(a.success and abs(a.distance - sc.optimal_cost) < 1e-3)
        t_c, _ = best_of(search_cells, lg, sc.start, sc.goal)
        t_p, _ = timed(python_search.search_cells, lg, sc.start, sc.goal)
        fast.append(t_c)
        slow.append(t_p)
        expanded.append(a.extras["expanded"])
    return {
        "scenarios": len(chosen),
        "at_published_cost": at_cost,
        "astar_s_median": statistics.median(fast),
        "astar_python_s_median": statistics.median(slow),
        "speedup_median": statistics.median(p / c for p, c in zip(slow, fast, strict=True)),
        "expanded_median": statistics.median(expanded),
    }


def _rate(states: int, seconds: float) -> str:
    return f"{states / seconds / 1e6:.2f} M" if seconds > 0 else "—"


def render(rows: list[dict], mai: dict | None, env: dict, cmd: str) -> str:
    lines = [
        f"Command: `{cmd}`. Machine: {env['processor']}, {env['cpu_count']} cores; numpy "
        f"{env['numpy']}. Compiled: the search (`search_cells`, `state_search`), best of 3 after a "
        "warm-up, the legal-move mask given; Python: the heapq searches the package ran before "
        "(`experiments/python_search.py`), one run; csgraph: scipy's Dijkstra on the whole graph, "
        "its construction included. optimal: λ1 = 0.8, λ2 = 0.2, max_turn_deg = 90.",
        "",
        "| map | A* s | A* Python s | A* states/s (Python) | same | = csgraph (s) "
        "| optimal s | optimal Python s | optimal states/s (Python) | same | = csgraph (s) |",
        "|---|---:|---:|---:|---|---|---:|---:|---:|---|---|",
    ]
    for r in rows:
        cells = [
            r["map"],
            f"{r['astar_s']:.4f}",
            f"{r['astar_python_s']:.3f}",
            f"{_rate(r['astar_expanded'], r['astar_s'])} ({_rate(r['astar_expanded'], r['astar_python_s'])})",
            "yes" if r["astar_same"] else "**no**",
            f"{'yes' if r['astar_exact'] else '**no**'} ({r['csgraph_cells_s']:.2f})",
        ]
        if "optimal_s" in r:
            cells += [
                f"{r['optimal_s']:.3f}",
                f"{r['optimal_python_s']:.3f}",
                f"{_rate(r['optimal_expanded'], r['optimal_s'])} "
                f"({_rate(r['optimal_expanded'], r['optimal_python_s'])})",
                "yes" if r["optimal_same"] else "**no**",
                f"{'yes' if r['optimal_exact'] else '**no**'} ({r['csgraph_states_s']:.2f})",
            ]
        else:
            cells += ["—"] * 5
        lines.append("| " + " | ".join(cells) + " |")
    if mai is None:
        lines += ["", f"MovingAI: `{SCEN}` is not there; left out."]
    else:
        lines += [
            "",
            f"MovingAI Warframe `Simple`, {mai['scenarios']} scenarios spread over the set: A* at "
            f"the published cost in **{mai['at_published_cost']} of {mai['scenarios']}**; median "
            f"search {mai['astar_s_median'] * 1e3:.2f} ms compiled against "
            f"{mai['astar_python_s_median'] * 1e3:.1f} ms in Python (median ratio "
            f"**{mai['speedup_median']:.0f}x**), {mai['expanded_median']:.0f} cells expanded.",
        ]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenarios", type=int, default=50, help="MovingAI scenarios (A*)")
    ap.add_argument("--random", type=int, default=4, help="random 30³ box maps")
    args = ap.parse_args(argv)
    queries = []
    for name in BUILTIN:
        md = load_map(name)
        queries.append((name, md.occupancy, tuple(md.start), tuple(md.goal)))
    for seed in range(args.random):
        occ = random_boxes((30, 30, 30), 0.25, seed, (0, 0, 0), (29, 29, 29)).astype(bool)
        queries.append((f"boxes-30 seed {seed}", occ, (0, 0, 0), (29, 29, 29)))
    rows = []
    for name, occ, s, g in queries:
        rows.append(measure(name, occ, s, g))
        print(name, rows[-1], file=sys.stderr, flush=True)
    mai = movingai(args.scenarios)
    cmd = " ".join(["python experiments/bench_exact.py", *(sys.argv[1:] if argv is None else argv)])
    text = render(rows, mai, environment(), cmd)
    print(text)
    by = {r["map"]: r for r in rows}
    w30 = by["walls-30"]
    FIGURES.update(
        rows=rows,
        movingai=mai,
        walls30_optimal_s=w30["optimal_s"],
        walls30_optimal_speedup=w30["optimal_python_s"] / w30["optimal_s"],
        walls30_optimal_rate=w30["optimal_expanded"] / w30["optimal_s"],
        walls30_optimal_python_rate=w30["optimal_expanded"] / w30["optimal_python_s"],
        all_same=all(r["astar_same"] and r.get("optimal_same", True) for r in rows),
        all_exact=all(r["astar_exact"] and r.get("optimal_exact", True) for r in rows),
    )
    return 0


if __name__ == "__main__":
    from tgaco_jax.experiment.freshness import record_main

    sys.exit(record_main(main, OUT, "experiments/bench_exact.py", FIGURES))
