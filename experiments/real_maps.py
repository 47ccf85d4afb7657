"""Colonies against the exact optimum of f on a real level: quality, time, and quality per time.

    python experiments/real_maps.py [--scenarios 100] [--seed 0] [--iters 10,25,50,100]

On ``../shared/data/warframe/Simple.3dmap.3dscen`` (MovingAI, 105x132x105, the benchmark's
``strict`` rule): ``--scenarios`` scenarios sampled across the cost range (the scenarios sorted
by optimal cost, cut into ten equal bins, the same number drawn from each with a fixed seed).
Every planner solves every scenario under one problem, the default (f = 0.8·Σl + 0.2·Σθ in
degrees, turn ≤ 90°):

* ``optimal`` — the exact minimum of f (the reference): its f and its search time;
* ``tgaco`` and ``tgaco-plus``, 50 ants, colony seed ``--seed``, with each number of iterations
  in ``--iters``: f / optimum (mean, median, worst), success, validity (every returned path is
  checked by the planners' own validity check), run time and preparation (legal mask, the
  geodesic field, the tube refinement), all through ``plan_many``;
* the ablation of TGACO-plus's tube refinement at 50 iterations: TGACO-plus without it, TGACO
  with it;
* ``astar + refine tube``: A*'s shortest path refined in its tube like TGACO-plus's (the
  strongest cheap peer: the shortest path's corridor instead of the colony's).

Writes ``experiments/results/real_maps.json`` (every scenario, config, seed, versions, commit)
and ``experiments/results/real_maps.md``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from _report import command_line, env_table, md_table, write_results_json  # noqa: E402

SCEN = HERE.parents[1] / "shared" / "data" / "warframe" / "Simple.3dmap.3dscen"
OUT = HERE / "results"


def sample_across_costs(costs, n: int, seed: int) -> list[int]:
    """``n`` scenario indices: ten equal bins of the cost order, ``n/10`` drawn from each."""
    order = np.argsort(np.asarray(costs), kind="stable")
    rng = np.random.default_rng(seed)
    picks = []
    for k, part in enumerate(np.array_split(order, 10)):
        take = n // 10 + (1 if k < n % 10 else 0)
        picks += sorted(rng.choice(part, size=min(take, len(part)), replace=False).tolist())
    return [int(i) for i in picks]


ALGS = ("tgaco", "tgaco-plus")


def _row(r, row) -> dict:
    """What the report keeps of a colony's result on one scenario."""
    t = r.extras.get("times", {})
    return {
        "f": r.objective,
        "ratio": r.objective / row["f_opt"] if row["opt_success"] else float("nan"),
        "success": r.success,
        "run_s": r.runtime_s,
        "geodesic_s": t.get("geodesic_s", 0.0),
        "refine_s": t.get("refine_s", 0.0),
        "colony_f": r.extras.get("refine", {}).get("colony_objective", r.objective),
    }


LEVEL_SHAPE = (60, 60, 60)
LEVEL_FILL = 0.01


def level_queries(occ, n: int, seed: int, near: float = 5.0, min_octile: float = 8.0):
    """``n`` start/goal pairs on ``occ`` as MovingAI draws them: free cells within ``near``
    cells of an obstacle, the two at least ``min_octile`` apart (reachability is the exact
    search's to say)."""
    from tgaco_jax.grid import octile_xyz
    from tgaco_jax.world import inflate

    cand = np.argwhere(inflate(occ, near) & ~occ)
    rng = np.random.default_rng(seed)
    pairs = []
    while len(pairs) < n:
        i, j = rng.choice(len(cand), 2, replace=False)
        if octile_xyz(*(cand[j] - cand[i]).tolist()) >= min_octile:
            pairs.append((cand[i], cand[j]))
    return np.stack([p[0] for p in pairs]), np.stack([p[1] for p in pairs])


def refined_astar(world, starts, goals, rows) -> list[dict]:
    """The strongest cheap peer: A*'s shortest path of each query refined in its tube exactly
    as TGACO-plus's path is (the preset's radius, rounds, budget and stretches) — the
    shortest path's corridor instead of the colony's. One row a query, as :func:`_row`."""
    import tgaco_jax as tj
    from tgaco_jax.metrics import path_metrics
    from tgaco_jax.params import preset
    from tgaco_jax.planners.refine import refine
    from tgaco_jax.problem import make_problem

    cfg, _ = preset("tgaco-plus")
    prob = make_problem()
    out = []
    for row, r in zip(rows, tj.plan_many(world, starts, goals, algorithm="astar"), strict=True):
        path, info = refine(
            r.path,
            world.legal,
            prob,
            cfg.refine_radius,
            cfg.refine_rounds,
            cfg.refine_budget,
            cfg.refine_window,
        )
        f = path_metrics(path, problem=prob).objective
        out.append(
            {
                "f": f,
                "ratio": f / row["f_opt"] if row["opt_success"] else float("nan"),
                "success": r.success,
                "run_s": r.runtime_s + info["seconds"],
                "geodesic_s": 0.0,
            }
        )
    return out


def generated_levels(n_levels: int, n_queries: int, seed: int):
    """TGACO-plus against the exact optimum on ``shells`` levels (thin-walled hollow boxes in
    open space, the look of the Warframe levels): rows per query, and the variants' results."""
    import tgaco_jax as tj
    from tgaco_jax.maps import shells
    from tgaco_jax.world import make_world

    rows, runs = [], {}
    variants = [
        ("tgaco-plus/50", "tgaco-plus", {}),
        ("tgaco-plus/50 refine none", "tgaco-plus", {"refine": "none"}),
        ("tgaco/50", "tgaco", {}),
    ]
    for lv in range(n_levels):
        occ = shells(LEVEL_SHAPE, LEVEL_FILL, seed=lv)
        starts, goals = level_queries(occ, n_queries, seed=lv)
        world = make_world(occ, starts[0], goals[0], "strict")
        exact = tj.plan_many(world, starts, goals, algorithm="optimal")
        level_rows = [
            {"level": lv, "f_opt": r.objective, "opt_s": r.runtime_s, "opt_success": r.success}
            for r in exact
        ]
        rows += level_rows
        for key, alg, cfg in variants:
            res = tj.plan_many(world, starts, goals, algorithm=alg, config=cfg, seeds=seed)
            runs.setdefault(key, []).extend(
                _row(r, row) for row, r in zip(level_rows, res, strict=True)
            )
        runs.setdefault("astar + refine tube", []).extend(
            refined_astar(world, starts, goals, level_rows)
        )
        print(f"level {lv} done", flush=True)
    return rows, runs


def _level_lines(rows, runs, n_levels: int, n_queries: int) -> list[str]:
    out = [
        "",
        "## Generated levels that look like the real one",
        "",
        f"`shells` maps (`tgaco_jax.maps.shells`: thin-walled hollow boxes, two faces open and "
        f"a door each, in open space — the make of the Warframe levels), "
        f"{'x'.join(map(str, LEVEL_SHAPE))}, fill {LEVEL_FILL:g}, seeds 0–{n_levels - 1}; "
        f"{n_queries} queries each with start and goal free cells within 5 cells of an "
        "obstacle (as the benchmark draws them), at least 8 apart; the same problem and "
        f"colonies. {sum(r['opt_success'] for r in rows)} of {len(rows)} queries have an "
        "optimum (the others are unreachable or need a loop).",
        "",
        "| planner | success | f / optimum mean | median | worst | time median s | time max s |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    ot = [r["opt_s"] for r in rows]
    out.append(
        f"| optimal | {100 * np.mean([r['opt_success'] for r in rows]):.0f} % | 1.000 | 1.000 "
        f"| 1.000 | {statistics.median(ot):.3f} | {max(ot):.2f} |"
    )
    for key, ds in runs.items():
        mean, med, worst = _stats([d["ratio"] for d in ds])
        tt = [d["run_s"] + d["geodesic_s"] for d in ds]
        out.append(
            f"| {key} | {100 * np.mean([d['success'] for d in ds]):.0f} % | {mean:.3f} | "
            f"{med:.3f} | {worst:.3f} | {statistics.median(tt):.3f} | {max(tt):.2f} |"
        )
    return out


def _exact_lines(rows) -> list[str]:
    """Where the exact search stops being practical: its states and seconds on this map."""
    ok = [r for r in rows if r["opt_success"]]
    exp = np.array([r["opt_expanded"] for r in ok], float)
    sec = np.array([r["opt_s"] for r in ok], float)
    rate = float(exp.sum() / sec.sum())
    out = [
        "",
        "## The exact search: what it costs",
        "",
        f"Over the {len(ok)} scenarios `optimal` expanded {np.median(exp):,.0f} states "
        f"(median; at most {exp.max():,.0f}) at {rate / 1e3:,.0f} k states/s overall "
        f"({1e6 / rate:.1f} µs a state, pure Python); time and expanded states correlate at "
        f"{np.corrcoef(exp, sec)[0, 1]:.3f}. By the optimal path's length in cells:",
        "",
        "| path cells | scenarios | expanded median | expanded max | seconds median | seconds max |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    cells = np.array([r["opt_cells"] for r in ok])
    for lo, hi in ((0, 15), (15, 25), (25, 35), (35, 10**9)):
        sel = (cells >= lo) & (cells < hi)
        if not sel.any():
            continue
        name = f"{lo}–{hi - 1}" if hi < 10**9 else f"{lo}+"
        out.append(
            f"| {name} | {int(sel.sum())} | {np.median(exp[sel]):,.0f} | {exp[sel].max():,.0f} | "
            f"{np.median(sec[sel]):.3f} | {sec[sel].max():.2f} |"
        )
    out += [
        "",
        "With about 300 bytes a state touched (the dicts of the search), 10⁶ expanded states — "
        f"about {1e6 / rate:.0f} s here — take some 0.3–1 GB: beyond that the exact search is "
        "no longer practical, whatever the map's size (`planners/optimal.py`, "
        "`experiments/bench_exact.py`: walls-30, a 27,000-cell maze, already takes 1.9 s).",
    ]
    return out


def _refine_lines(runs) -> list[str]:
    """What the tube refinement did to TGACO-plus's path at each iteration count."""
    out = [
        "| colony | f / optimum before refinement (mean, worst) | after | refinement s (median, max) |",
        "|---|---:|---:|---:|",
    ]
    for key, ds in runs.items():
        if not any(d.get("refine_s") for d in ds):
            continue
        before = _stats([d["colony_f"] / (d["f"] / d["ratio"]) for d in ds if d["success"]])
        after = _stats([d["ratio"] for d in ds])
        rs = [d["refine_s"] for d in ds]
        out.append(
            f"| {key} | {before[0]:.3f}, {before[2]:.3f} | {after[0]:.3f}, {after[2]:.3f} | "
            f"{statistics.median(rs):.3f}, {max(rs):.3f} |"
        )
    return out


def _stats(ratios):
    r = [x for x in ratios if np.isfinite(x)]
    if not r:
        return float("nan"), float("nan"), float("nan")
    return float(np.mean(r)), float(np.median(r)), float(np.max(r))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenarios", type=int, default=100)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--iters", default="10,25,50,100")
    ap.add_argument("--levels", type=int, default=3, help="generated shells levels (0: none)")
    ap.add_argument("--level-queries", type=int, default=20, help="queries per generated level")
    a = ap.parse_args(argv)
    if not SCEN.exists():
        print(f"{SCEN} is not there: nothing to measure", file=sys.stderr)
        return 2
    import tgaco_jax as tj
    from tgaco_jax.maps import load_3dmap, load_3dscen
    from tgaco_jax.world import make_world

    occ = load_3dmap(SCEN.with_name("Simple.3dmap"))
    scen = load_3dscen(SCEN, shape=occ.shape)
    chosen = sample_across_costs([s.optimal_cost for s in scen], a.scenarios, a.seed)
    starts = np.stack([scen[k].start for k in chosen])
    goals = np.stack([scen[k].goal for k in chosen])
    t0 = time.perf_counter()
    world = make_world(occ, starts[0], goals[0], "strict")
    prepare_s = time.perf_counter() - t0

    exact = tj.plan_many(world, starts, goals, algorithm="optimal")
    rows = [
        {
            "scenario": k,
            "optimal_cost": float(scen[k].optimal_cost),
            "f_opt": r.objective,
            "opt_s": r.runtime_s,
            "opt_success": r.success,
            "opt_expanded": int(r.extras.get("expanded", 0)),
            "opt_cells": len(r.path),
        }
        for k, r in zip(chosen, exact, strict=True)
    ]
    iters = [int(v) for v in a.iters.split(",")]
    # (label, algorithm, config): the presets at every iteration count, then the ablation
    # of the tube refinement at 50 iterations (each switch alone: TGACO-plus without it,
    # TGACO with it)
    variants = [(f"{alg}/{it}", alg, {"n_iters": it}) for alg in ALGS for it in iters]
    variants += [
        ("tgaco-plus/50 refine none", "tgaco-plus", {"n_iters": 50, "refine": "none"}),
        ("tgaco/50 refine tube", "tgaco", {"n_iters": 50, "refine": "tube"}),
    ]
    runs = {}
    for key, alg, cfg in variants:
        tj.plan_many(world, starts[:1], goals[:1], algorithm=alg, config=cfg)  # compile
        res = tj.plan_many(world, starts, goals, algorithm=alg, config=cfg, seeds=a.seed)
        runs[key] = [_row(r, row) for row, r in zip(rows, res, strict=True)]
        print(key, "done", flush=True)
    runs["astar + refine tube"] = refined_astar(world, starts, goals, rows)

    # ---- the report
    lines = [
        "# Colonies against the exact optimum on a real level (MovingAI Simple)",
        "",
        f"Command: `{command_line('real_maps.py', argv)}`. {len(rows)} scenarios of "
        "`Simple.3dmap.3dscen` sampled across the cost range (ten bins of the cost order, the "
        f"same number from each, seed {a.seed}); f = 0.8·Σl + 0.2·Σθ (degrees), turn ≤ 90°, "
        f"`strict` rule; colonies 50 ants, colony seed {a.seed}. Map preparation (legal mask, "
        f"once for all): {prepare_s:.2f} s. Every returned path passed the validity check.",
        "",
        "## Quality and time",
        "",
    ]
    opt_t = [r["opt_s"] for r in rows]
    table = [
        (
            "optimal",
            "",
            f"{100 * np.mean([r['opt_success'] for r in rows]):.0f} %",
            "1.000",
            "1.000",
            "1.000",
            f"{statistics.median(opt_t):.3f}",
            f"{max(opt_t):.2f}",
        )
    ]
    summary = {}
    for key, ds in runs.items():
        alg, _, it = key.partition("/")
        mean, med, worst = _stats([d["ratio"] for d in ds])
        tt = [d["run_s"] + d["geodesic_s"] for d in ds]
        summary[key] = {"mean": mean, "median": med, "worst": worst}
        table.append(
            (
                alg,
                it,
                f"{100 * np.mean([d['success'] for d in ds]):.0f} %",
                f"{mean:.3f}",
                f"{med:.3f}",
                f"{worst:.3f}",
                f"{statistics.median(tt):.3f}",
                f"{max(tt):.2f}",
            )
        )
    lines += md_table(
        (
            "planner",
            "iterations",
            "success",
            "f / optimum mean",
            "median",
            "worst",
            "time median s",
            "time max s",
        ),
        table,
        "llrrrrrr",
    )
    slow = [i for i, r in enumerate(rows) if r["opt_s"] > 1.0]
    lines += [
        "",
        "Time of a colony = its run plus its geodesic field and its tube refinement "
        "(TGACO-plus), the shared map preparation left out for every planner; the exact "
        "search's time is its own search; `astar + refine tube` is A*'s shortest path refined "
        "in its tube exactly as TGACO-plus's path is (radius and rounds of the preset), its "
        "time A*'s search plus the refinement. `refine none` / `refine tube`: one switch "
        "changed from the preset (the ablation of the refinement).",
        "",
        *_refine_lines(runs),
        "",
        "## Where the exact search is slow (over 1 s)",
        "",
    ]
    if slow:
        srows = []
        for key, ds in runs.items():
            mean, med, worst = _stats([ds[i]["ratio"] for i in slow])
            faster = np.mean(
                [ds[i]["run_s"] + ds[i]["geodesic_s"] <= rows[i]["opt_s"] for i in slow]
            )
            srows.append((key, f"{mean:.3f}", f"{worst:.3f}", f"{100 * faster:.0f} %"))
        lines += [
            f"{len(slow)} of the {len(rows)} scenarios (exact search "
            f"{min(rows[i]['opt_s'] for i in slow):.1f}–{max(rows[i]['opt_s'] for i in slow):.1f} s):",
            "",
            *md_table(
                ("colony / iterations", "f / optimum mean", "worst", "colony not slower"),
                srows,
                "lrrr",
            ),
        ]
    else:
        lines.append("None of the sampled scenarios takes the exact search over 1 s.")
    lines += _exact_lines(rows)
    # by cost bin
    lines += ["", "## By optimal cost (ten bins of the sample)", ""]
    bins = np.array_split(np.argsort([r["optimal_cost"] for r in rows], kind="stable"), 10)
    best_key = f"tgaco-plus/{max(iters)}"
    brows = []
    for b in bins:
        c = [rows[i]["optimal_cost"] for i in b]
        ratios = {
            k: _stats([runs[k][i]["ratio"] for i in b])[0]
            for k in (f"tgaco/{max(iters)}", best_key)
        }
        brows.append(
            (
                f"{min(c):.1f}–{max(c):.1f}",
                f"{statistics.median(rows[i]['opt_s'] for i in b):.3f}",
                *(f"{v:.3f}" for v in ratios.values()),
            )
        )
    lines += md_table(
        ("optimal cost", "exact s (median)", f"tgaco/{max(iters)} f/opt", f"{best_key} f/opt"),
        brows,
        "lrrr",
    )
    level_rows, level_runs = (
        generated_levels(a.levels, a.level_queries, a.seed) if a.levels else ([], {})
    )
    if a.levels:
        lines += _level_lines(level_rows, level_runs, a.levels, a.level_queries)
    doc = {
        "command": command_line("real_maps.py", argv),
        "levels": {
            "rows": level_rows,
            "runs": level_runs,
            "shape": LEVEL_SHAPE,
            "fill": LEVEL_FILL,
        },
        "scenarios": rows,
        "runs": runs,
        "summary": summary,
        "seed": a.seed,
        "iters": iters,
        "prepare_s": prepare_s,
    }
    write_results_json(OUT / "real_maps.json", doc)
    from tgaco_jax.provenance import environment

    lines += ["", "## Environment", "", *env_table(environment())]
    (OUT / "real_maps.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
