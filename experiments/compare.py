"""Reproduce the paper's algorithm comparison (Tables 3–5, Figures 7–9) with the public API.

Usage (from the repository root)::

    python experiments/compare.py                        # all three maps -> experiments/results
    python experiments/compare.py --quick --out /tmp/c   # tiny settings (paper-20, 2 seeds, 8 x 5)
    python experiments/compare.py --render-only          # re-render md/figures from compare.json

Each map is described by one TOML file (``configs/compare_20.toml``, ``_30``, ``_100``): the
map, the seeds, the limits of Eqs. (2)–(4) shared by every planner, the weights of Eq. (1)
used to score every row, one ``[rows.NAME]`` table per planner (algorithm, [params] and
[config] overrides of its preset) and the paper's own numbers. Every planner runs through
:func:`tgaco_jax.plan`, like a user would.

Outputs, under ``--out``:

* ``compare.md``: per map a table laid out like the paper's (Algorithm | Total Distance |
  Total Angle | Attitude Change Times | Objective | Running Time | Success rate | Gap to
  optimum), mean ± std over the seeds for the colonies, the paper's rows beside ours, the
  improvements the paper quotes recomputed from our runs, and where we disagree with the
  paper and why;
* ``compare.json``: the environment, the command, the configs, and every run (figures and
  per-iteration histories; the path of each planner's best run);
* ``figures/compare_paths_<n>.png`` (the best path of every planner, like Figures 7–9),
  ``figures/compare_convergence_<n>.png`` (best-so-far objective over the optimum of that
  objective, per iteration, mean ± std over the seeds) and ``figures/compare_success_<n>.png``
  (share of ants that reached the goal, per iteration).

Running time is ``PlanResult.runtime_s``: planning only, after compilation. ``plan`` caches
the compiled program per (map shape, static config), so only the first seed of a row pays
the compilation; it is reported separately as ``compile_s``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import shlex
import subprocess
import sys
import time
import tomllib
from pathlib import Path
from typing import Any

import numpy as np

from tgaco_jax import ALGORITHMS, load_map, path_metrics, plan, plot_convergence, plot_paths
from tgaco_jax.params import PARAM_RANGES
from tgaco_jax.provenance import environment, write_text_atomic
from tgaco_jax.result import jsonable

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_CONFIGS = tuple(ROOT / "configs" / f"compare_{n}.toml" for n in (20, 30, 100))
COLONIES = ("tgaco", "aco", "tgaco-plus")
#: ``--quick``: the 20³ map only, 2 seeds, 8 ants x 5 iterations (runs in seconds).
QUICK = {"configs": (DEFAULT_CONFIGS[0],), "seeds": 2, "n_ants": 8, "n_iters": 5}
#: Columns compared as "TGACO improves on X by ...": (key, label).
IMPROVEMENT_KEYS = (
    ("distance", "Distance"),
    ("angle", "Angle"),
    ("turns", "Attitude changes"),
    ("time_s", "Running time"),
)


# --------------------------------------------------------------------------- configs


def load_experiment(path: str | os.PathLike) -> dict[str, Any]:
    """One ``configs/compare_*.toml``, checked: required keys, known algorithms."""
    p = Path(path)
    with p.open("rb") as f:
        exp = tomllib.load(f)
    for key in ("name", "map", "seeds", "rows", "score"):
        if key not in exp:
            raise ValueError(f"{p}: missing key {key!r}")
    for name, row in exp["rows"].items():
        if row.get("algorithm") not in ALGORITHMS:
            raise ValueError(
                f"{p}: rows.{name}.algorithm = {row.get('algorithm')!r}; allowed: {', '.join(ALGORITHMS)}"
            )
    for k in exp.get("limits", {}):
        if k not in PARAM_RANGES:
            raise ValueError(f"{p}: unknown limit {k!r}")
    exp["_file"] = str(p.relative_to(ROOT) if p.is_relative_to(ROOT) else p)
    return exp


def row_settings(exp: dict, row: dict, quick: bool) -> tuple[dict, dict, list[int]]:
    """The params, config and seeds one row passes to :func:`tgaco_jax.plan`."""
    params = dict(exp.get("limits", {}))
    params.update(row.get("params", {}))
    config = dict(row.get("config", {}))
    colony = row["algorithm"] in COLONIES
    n_seeds = int(row.get("seeds", exp["seeds"])) if colony else 1
    if quick and colony:
        config.update(n_ants=QUICK["n_ants"], n_iters=QUICK["n_iters"])
        n_seeds = min(n_seeds, QUICK["seeds"])
    return params, config, list(range(n_seeds))


# --------------------------------------------------------------------------- running


def run_row(exp: dict, name: str, row: dict, quick: bool, log) -> dict[str, Any]:
    """Run one row (every seed) and return its settings and per-run records."""
    params, config, seeds = row_settings(exp, row, quick)
    lam1, lam2 = float(exp["score"]["lambda1"]), float(exp["score"]["lambda2"])
    runs = []
    for seed in seeds:
        t0 = time.perf_counter()
        res = plan(
            exp["map"],
            algorithm=row["algorithm"],
            params=params,
            config=config or None,
            seed=seed,
            rule=exp.get("rule", "strict"),
        )
        wall = time.perf_counter() - t0
        rec: dict[str, Any] = {
            "seed": seed,
            "success": bool(res.success),
            "distance": _num(res.distance),
            "angle": _num(res.total_angle_deg),
            "turns": int(res.turns),
            "own_objective": _num(res.objective),
            "objective": _num(path_metrics(res.path, lam1, lam2).objective)
            if res.success
            else None,
            "time_s": float(res.runtime_s),
            "compile_s": float(res.compile_s),
            "wall_s": wall,
            "message": res.message,
            "path": np.asarray(res.path).tolist(),
        }
        if res.history is not None:
            rec["history"] = {k: [_num(x) for x in v] for k, v in res.history.items()}
        if "expanded" in res.extras:
            rec["expanded"] = int(res.extras["expanded"])
        runs.append(rec)
        f = "-" if rec["objective"] is None else f"{rec['objective']:.2f}"
        log(
            f"  {exp['map']:>9} {name:<9} seed {seed}: success {res.success}, f {f}, "
            f"runtime {res.runtime_s:.3f} s, compile {res.compile_s:.2f} s"
        )
    return {
        "algorithm": row["algorithm"],
        "label": row.get("label", name),
        "note": row.get("note", ""),
        "params": params,
        "config": config,
        "seeds": seeds,
        "runs": runs,
    }


def own_optimum(exp: dict, params: dict, cache: dict, log) -> float | None:
    """The exact optimum of the objective a colony optimises (its own λ1, λ2, same limits)."""
    lam = (float(params.get("lambda1", 0.8)), float(params.get("lambda2", 0.2)))
    key = (exp["map"], lam)
    if key not in cache:
        p = dict(exp.get("limits", {}))
        p.update(lambda1=lam[0], lambda2=lam[1])
        res = plan(exp["map"], algorithm="optimal", params=p, rule=exp.get("rule", "strict"))
        cache[key] = _num(res.objective)
        log(f"  {exp['map']:>9} optimum of f(λ1={lam[0]:g}, λ2={lam[1]:g}) = {res.objective:.3f}")
    return cache[key]


def run_experiment(exp: dict, quick: bool, log) -> dict[str, Any]:
    """Every row of one map, plus the optima each colony's convergence is scored against."""
    rows = {}
    for name, row in exp["rows"].items():
        rows[name] = run_row(exp, name, row, quick, log)
    cache: dict = {}
    for r in rows.values():
        if r["algorithm"] in COLONIES:
            preset_lam = (1.0, 0.0) if r["algorithm"] == "aco" else (0.8, 0.2)
            p = {"lambda1": preset_lam[0], "lambda2": preset_lam[1], **r["params"]}
            r["own_optimum"] = own_optimum(exp, p, cache, log)
            r["own_lambda"] = [float(p["lambda1"]), float(p["lambda2"])]
    return {"name": exp["name"], "map": exp["map"], "rows": rows}


# --------------------------------------------------------------------------- statistics


def _num(v) -> float | None:
    v = float(v)
    return v if math.isfinite(v) else None


def mean_std(values: list[float]) -> tuple[float, float] | None:
    """Mean and sample standard deviation (0 for a single value); None for no value."""
    a = np.asarray([v for v in values if v is not None], dtype=np.float64)
    if a.size == 0:
        return None
    return float(a.mean()), float(a.std(ddof=1)) if a.size > 1 else 0.0


def summarise(row: dict, f_opt: float | None) -> dict[str, Any]:
    """Mean ± std over the successful runs of one row, success counts and the gap to f*."""
    ok = [r for r in row["runs"] if r["success"]]
    s: dict[str, Any] = {
        k: mean_std([r[k] for r in ok])
        for k in ("distance", "angle", "turns", "objective", "own_objective")
    }
    s["time_s"] = mean_std([r["time_s"] for r in row["runs"]])
    s["compile_s"] = max((r["compile_s"] for r in row["runs"]), default=0.0)
    s["n_ok"], s["n_runs"] = len(ok), len(row["runs"])
    rates = [np.mean(r["history"]["success_rate"]) for r in row["runs"] if "history" in r]
    s["ant_success"] = float(np.mean(rates)) if rates else None
    s["gap"] = s["objective"][0] / f_opt - 1.0 if s["objective"] is not None and f_opt else None
    own = row.get("own_optimum")
    s["own_gap"] = (
        s["own_objective"][0] / own - 1.0 if s["own_objective"] is not None and own else None
    )
    if ok:
        s["best_seed"] = min(ok, key=lambda r: (r["own_objective"], r["seed"]))["seed"]
    return s


def optimum_of(result: dict) -> float | None:
    """f* of the map: the objective of the ``optimal`` row, if there is one that succeeded."""
    for r in result["rows"].values():
        if r["algorithm"] == "optimal" and r["runs"] and r["runs"][0]["success"]:
            return r["runs"][0]["objective"]
    return None


def improvement(base: float | None, ours: float | None) -> float | None:
    """The paper's "TGACO improves on X by p %": ``(X − TGACO) / X · 100``."""
    if base is None or ours is None or base == 0:
        return None
    return (base - ours) / base * 100.0


def improvements(summary: dict[str, dict], ref: str = "tgaco") -> dict[str, dict[str, Any]]:
    """Our recomputed improvements of ``ref`` over every other heuristic row."""
    out = {}
    if ref not in summary:
        return out
    ours = summary[ref]
    for name, s in summary.items():
        if name in (ref, "optimal"):
            continue
        out[name] = {
            k: improvement(s[k][0] if s[k] else None, ours[k][0] if ours[k] else None)
            for k, _ in IMPROVEMENT_KEYS
        }
    return out


def paper_improvements(paper_rows: dict) -> dict[str, dict[str, float]]:
    """The improvements recomputed from the paper's own table (checks its quoted figures)."""
    out = {}
    t = paper_rows.get("tgaco")
    for name, row in paper_rows.items():
        if name == "tgaco" or t is None:
            continue
        out[name] = {k: improvement(row.get(k), t.get(k)) for k, _ in IMPROVEMENT_KEYS}
    return out


# --------------------------------------------------------------------------- figures


def make_figures(exp: dict, result: dict, fig_dir: Path) -> list[Path]:
    """The best path of every planner in 3D, and the convergence and success curves."""
    fig_dir.mkdir(parents=True, exist_ok=True)
    md = load_map(exp["map"])
    n = md.occupancy.shape[0]
    lam1, lam2 = float(exp["score"]["lambda1"]), float(exp["score"]["lambda2"])
    paths, curves, success = {}, {}, {}
    for row in result["rows"].values():
        s = row["summary"]
        label = row["label"]
        if "best_seed" in s:
            best = next(r for r in row["runs"] if r["seed"] == s["best_seed"])
            paths[f"{label}: f = {best['objective']:.1f}"] = np.asarray(best["path"], np.int64)
        else:
            paths[label] = np.zeros((0, 3), np.int64)
        hist = [r["history"] for r in row["runs"] if "history" in r]
        if hist and row.get("own_optimum"):
            own = row["own_optimum"]
            best_f = np.array(
                [[np.inf if v is None else v for v in h["best_objective"]] for h in hist]
            )
            lam = row["own_lambda"]
            obj = "length" if lam[1] == 0 else f"f(λ1={lam[0]:g}, λ2={lam[1]:g})"
            curves[f"{label} [{obj}]"] = {"best objective / its optimum": best_f / own}
            success[label] = {"success_rate": np.array([h["success_rate"] for h in hist])}
    where = f"{exp['map']} ({exp.get('title', '')})"
    out = [
        plot_paths(
            md.occupancy,
            paths,
            fig_dir / f"compare_paths_{n}.png",
            start=md.start,
            goal=md.goal,
            title=f"Best path of each planner on {where}; f = {lam1:g}·Σl + {lam2:g}·Σθ",
        )
    ]
    if curves:
        out.append(
            plot_convergence(
                curves,
                fig_dir / f"compare_convergence_{n}.png",
                key="best objective / its optimum",
                title=f"Convergence on {exp['map']}: best-so-far objective / exact optimum (1 = optimal)",
            )
        )
        out.append(
            plot_convergence(
                success,
                fig_dir / f"compare_success_{n}.png",
                key="success_rate",
                title=f"Share of ants reaching the goal on {exp['map']}",
            )
        )
    return out


# --------------------------------------------------------------------------- markdown


def _pm(ms, fmt: str) -> str:
    if ms is None:
        return "—"
    m, s = ms
    return f"{m:{fmt}} ± {s:{fmt}}" if s > 0 else f"{m:{fmt}}"


def _pct(v: float | None, signed: bool = False) -> str:
    if v is None:
        return "—"
    return f"{v:+.1f} %" if signed else f"{v:.1f} %"


def _time_fmt(ms) -> str:
    if ms is None:
        return "—"
    m, s = ms
    return f"{m:.3f} ± {s:.3f}" if s > 0 else f"{m:.3f}"


def render_table(exp: dict, result: dict) -> list[str]:
    """The paper-style table of one map: our rows, then the paper's."""
    lam1, lam2 = float(exp["score"]["lambda1"]), float(exp["score"]["lambda2"])
    lines = [
        "| Algorithm | Total Distance | Total Angle (°) | Attitude Change Times | "
        f"Objective f ({lam1:g}·Σl + {lam2:g}·Σθ) | Running Time (s) | Compile (s) | "
        "Success rate | Gap to optimum |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for row in result["rows"].values():
        s = row["summary"]
        colony = row["algorithm"] in COLONIES
        succ = f"{s['n_ok']}/{s['n_runs']} runs"
        if s["ant_success"] is not None:
            succ += f"; ants {100 * s['ant_success']:.0f} %"
        lines.append(
            f"| {row['label']} (ours{', ' + str(s['n_runs']) + ' seeds' if colony else ''}) "
            f"| {_pm(s['distance'], '.2f')} | {_pm(s['angle'], '.1f')} | {_pm(s['turns'], '.1f')} "
            f"| {_pm(s['objective'], '.2f')} | {_time_fmt(s['time_s'])} | "
            f"{s['compile_s']:.2f} | {succ} | {_pct(None if s['gap'] is None else 100 * s['gap'], True)} |"
        )
    for name, p in exp.get("paper", {}).get("rows", {}).items():
        label = exp["rows"].get(name, {}).get("label", name)
        if name == "aco":
            label = "ACO"
        f = lam1 * p["distance"] + lam2 * p["angle"]
        lines.append(
            f"| {label} (paper) | {p['distance']:.1f} | {p['angle']:.0f} | {p['turns']} | "
            f"{f:.2f}¹ | {p['time_s']:.3f} | — | — | — |"
        )
    return lines


def render_improvements(exp: dict, result: dict) -> list[str]:
    """TGACO's improvements over each baseline: ours, the paper's quoted, the paper's table."""
    ours = result["improvements"]
    quoted = exp.get("paper", {}).get("improvements", {})
    table = paper_improvements(exp.get("paper", {}).get("rows", {}))
    if not ours:
        return []
    head = " | ".join(label for _, label in IMPROVEMENT_KEYS)
    lines = [
        f"| TGACO improves on | {head} |",
        "|---|" + "---|" * len(IMPROVEMENT_KEYS),
    ]
    for name, imp in ours.items():
        label = result["rows"][name]["label"]
        lines.append(
            f"| {label} (ours) | " + " | ".join(_pct(imp[k]) for k, _ in IMPROVEMENT_KEYS) + " |"
        )
        base = "aco" if name.startswith("aco") else name
        if name == base and base in quoted:
            lines.append(
                f"| {label.split(' (')[0]} (paper, quoted) | "
                + " | ".join(_pct(quoted[base].get(k)) for k, _ in IMPROVEMENT_KEYS)
                + " |"
            )
        if name == base and base in table:
            lines.append(
                f"| {label.split(' (')[0]} (paper, from its table) | "
                + " | ".join(_pct(table[base].get(k)) for k, _ in IMPROVEMENT_KEYS)
                + " |"
            )
    return lines


def render_own_objective(result: dict) -> list[str]:
    """Each colony scored on the objective it optimises itself."""
    lines = [
        "| Colony | Its objective | Mean (± std) | Exact optimum of it | Gap | Best seed's gap |",
        "|---|---|---|---|---|---|",
    ]
    for row in result["rows"].values():
        if row["algorithm"] not in COLONIES or not row.get("own_optimum"):
            continue
        s = row["summary"]
        lam = row["own_lambda"]
        obj = (
            "length Σl (λ1 = 1, λ2 = 0)" if lam[1] == 0 else f"f, λ1 = {lam[0]:g}, λ2 = {lam[1]:g}"
        )
        best = None
        if "best_seed" in s:
            b = next(r for r in row["runs"] if r["seed"] == s["best_seed"])
            best = 100 * (b["own_objective"] / row["own_optimum"] - 1)
        gap = None if s["own_gap"] is None else 100 * s["own_gap"]
        lines.append(
            f"| {row['label']} | {obj} | {_pm(s['own_objective'], '.2f')} | "
            f"{row['own_optimum']:.2f} | {_pct(gap, True)} | {_pct(best, True)} |"
        )
    return lines


def _get(result: dict, row: str, key: str) -> float | None:
    r = result["rows"].get(row)
    if r is None or r["summary"][key] is None:
        return None
    v = r["summary"][key]
    return v[0] if isinstance(v, tuple | list) else v


def last_rate(row: dict) -> float:
    """The share of ants that reached the goal in the last iteration, mean over the runs."""
    rates = [r["history"]["success_rate"][-1] for r in row["runs"] if "history" in r]
    return float(np.mean(rates)) if rates else float("nan")


def render_disagreements(exps: list[dict], results: list[dict]) -> list[str]:
    """'Where we disagree with the paper, and why', with our numbers filled in.

    Each item states what our runs show beside what the paper reports; where a sentence is
    a judgement (the advantage "reproduces" or "does not"), it is chosen from the numbers.
    """
    by = {e["map"]: (e, r) for e, r in zip(exps, results, strict=True)}

    def g(m, row, key):
        return _get(by[m][1], row, key) if m in by else None

    def imp(m, base, key):
        return by[m][1]["improvements"].get(base, {}).get(key) if m in by else None

    def paper(m, row):
        return by[m][0].get("paper", {}).get("rows", {}).get(row) if m in by else None

    def quoted(m, base):
        return by[m][0].get("paper", {}).get("improvements", {}).get(base, {}) if m in by else {}

    def n(v, fmt=".1f"):
        return "—" if v is None else f"{v:{fmt}}"

    def pc(v):
        return "—" if v is None else f"{v:+.1f} %"

    def row_of(m, row):
        return by[m][1]["rows"].get(row) if m in by else None

    def best_run(m, row):
        r = row_of(m, row)
        if r is None or "best_seed" not in r["summary"]:
            return None
        ok = [x for x in r["runs"] if x["success"]]
        return min(ok, key=lambda x: (x["objective"], x["seed"]))

    maps = list(by)
    L = ["## Where we disagree with the paper, and why", ""]

    # 1. TGACO vs classic ACO (goal heuristic) -------------------------------------------
    with_aco = [m for m in maps if imp(m, "aco", "distance") is not None]
    if with_aco:
        turn_ok = all(
            (imp(m, "aco", "angle") or 0) > 0 and (imp(m, "aco", "turns") or 0) > 0
            for m in with_aco
        )
        small = [
            m
            for m in with_aco
            if quoted(m, "aco")
            and abs(imp(m, "aco", "distance")) < 0.5 * quoted(m, "aco")["distance"]
        ]
        head = (
            "TGACO's smaller angles and fewer attitude changes than classic ACO reproduce"
            if turn_ok
            else "TGACO's advantage in angles and attitude changes over classic ACO does not hold on every map"
        )
        if small:
            head += f"; its distance advantage does not (on {', '.join(small)})"
        lines = []
        for m in with_aco:
            q = quoted(m, "aco")
            txt = (
                f"  - {m}: TGACO improves on our ACO by {pc(imp(m, 'aco', 'distance'))} (distance), "
                f"{pc(imp(m, 'aco', 'angle'))} (angle), {pc(imp(m, 'aco', 'turns'))} (attitude changes), "
                f"{pc(imp(m, 'aco', 'time_s'))} (running time)"
            )
            if q:
                txt += (
                    f"; the paper quotes {q.get('distance', '—')} %, {q.get('angle', '—')} %, "
                    f"{q.get('turns', '—')} %, {q.get('time_s', '—')} %"
                )
            own = _get(by[m][1], "aco", "own_gap")
            s = row_of(m, "aco")["summary"]
            txt += (
                f". Our ACO: {n(g(m, 'aco', 'distance'), '.2f')} long ({pc(None if own is None else 100 * own)} "
                f"over the shortest path), {n(g(m, 'aco', 'angle'), '.0f')}°, "
                f"{n(g(m, 'aco', 'turns'))} changes, {100 * (s['ant_success'] or 0):.0f} % of its ants "
                f"arrive ({100 * last_rate(row_of(m, 'aco')):.0f} % in the last iteration)."
            )
            lines.append(txt)
        pa = [
            (m, paper(m, "aco"), paper(m, "astar"))
            for m in with_aco
            if paper(m, "aco") and paper(m, "astar")
        ]
        longer = ", ".join(
            f"{100 * (a['distance'] / s_['distance'] - 1):.0f} % at {m}" for m, a, s_ in pa
        )
        L += [
            f"1. **{head}.**",
            *lines,
            "   Why: our ACO uses the heuristic grid-ACO codes use, η_j = 1/d(j, goal), with "
            "β = 9, so its ants are pulled hard towards the goal and its length is within a few "
            "per cent of the shortest path on the small maps"
            + (
                f", while the paper's ACO is longer than the paper's A* by {longer}"
                if longer
                else ""
            )
            + ". Little length is left for TGACO to gain. What TGACO keeps is the turning: "
            "ACO optimises the length alone (Eq. 7 deposits Q/L_k), so among its many near-"
            "shortest staircases nothing prefers straight ones, whereas TGACO scores its paths "
            "with f (λ2 = 0.2 per degree). The paper does not say which heuristic, step budget, "
            "Q or τ0 its ACO used, so its ACO rows cannot be reproduced exactly. On the 100³ map, "
            "where the paper could not run ACO at all, ours does run, but badly: most of its ants "
            "get stuck (no anti-deadlock) until the edge pheromone of the few successful ones "
            "accumulates late in the run, and its paths wander; that part of the paper's claim "
            "holds.",
        ]

    # 2. ACO with Eq. (5) literally --------------------------------------------------------
    lines = []
    for m in maps:
        r = row_of(m, "aco-step")
        if r is None:
            continue
        s = r["summary"]
        lines.append(
            f"  - {m}: {s['n_ok']}/{s['n_runs']} runs found a path, "
            f"{100 * (s['ant_success'] or 0):.0f} % of all ants arrived"
            + (
                f"; mean length {n(g(m, 'aco-step', 'distance'), '.1f')}, "
                f"{n(g(m, 'aco-step', 'angle'), '.0f')}°, {n(g(m, 'aco-step', 'turns'))} changes"
                if s["n_ok"]
                else ""
            )
            + "."
        )
    for m in maps:
        if "aco-step" in by[m][0].get("skipped", {}):
            lines.append(f"  - {m}: not run ({by[m][0]['skipped']['aco-step']})")
    if lines:
        L += [
            "2. **ACO with Eq. (5) taken literally (η_ij = 1/d_ij) is far worse than the paper's "
            "ACO.** That heuristic has no pull towards the goal and prefers axis moves; with "
            "no anti-deadlock and a step budget of 4·(X+Y+Z) moves, most ants never arrive.",
            *lines,
            "   The paper's ACO (41.0 and 64.9 long at 20³ and 30³) lies between our two variants, "
            "so it was neither of them; the comparison of TGACO with 'ACO' depends heavily on "
            "which ACO, which the paper leaves open.",
        ]

    # 3. TGACO vs A* -------------------------------------------------------------------------
    lines = []
    for m in maps:
        if imp(m, "astar", "distance") is None:
            continue
        q = quoted(m, "astar")
        pt = paper_improvements(by[m][0].get("paper", {}).get("rows", {})).get("astar", {})
        txt = (
            f"  - {m}: TGACO vs our A*: "
            + ", ".join(pc(imp(m, "astar", k)) for k, _ in IMPROVEMENT_KEYS)
            + f" (A* {n(g(m, 'astar', 'time_s'), '.3f')} s, TGACO {n(g(m, 'tgaco', 'time_s'), '.3f')} s)"
        )
        if pt:
            txt += "; the paper's table: " + ", ".join(pc(pt.get(k)) for k, _ in IMPROVEMENT_KEYS)
        pa = paper(m, "astar")
        txt += (
            f". Our A*: {n(g(m, 'astar', 'angle'), '.0f')}°, {n(g(m, 'astar', 'turns'), '.0f')} changes"
            + (f" (paper's: {pa['angle']:.0f}°, {pa['turns']})" if pa else "")
            + "."
        )
        lines.append(txt)
    if lines:
        ms = [m for m in maps if imp(m, "astar", "distance") is not None]
        slower = [m for m in ms if (imp(m, "astar", "time_s") or 0) < 0]
        worse_angle = [m for m in ms if (imp(m, "astar", "angle") or 0) < 0]
        worse_turns = [m for m in ms if (imp(m, "astar", "turns") or 0) < 0]
        expanded = [
            r["expanded"]
            for m in ms
            for r in row_of(m, "astar")["runs"]
            if r.get("expanded") is not None
        ]
        head = "Against A* the paper's claims mostly do not reproduce"
        if slower:
            head += f": our A* is faster than TGACO on {', '.join(slower)}"
        head += "; TGACO is never shorter than A* (it cannot be)"
        worse = [
            txt
            for txt, where in (
                ("a larger total angle", worse_angle),
                ("more attitude changes", worse_turns),
            )
            if where
            for txt in [f"{txt} on {', '.join(where)}"]
        ]
        if worse:
            head += ", and it has " + " and ".join(worse)
        L += [
            f"3. **{head}.** A negative value means TGACO is worse (columns: distance, angle, "
            "attitude changes, running time):",
            *lines,
            "   Why: (a) A*'s angles and turns are those of whichever shortest path its tie-"
            "breaking returns; ours (smaller heuristic first, then the smaller flat index) "
            "returns a staircase of diagonal and axis moves with many small turns. The paper's "
            "A* has exactly 190° and 6 attitude changes on both its 20³ and 30³ maps, which "
            "suggests emptier maps, another tie-breaking, or a copied row. (b) A* on these grids "
            + (
                f"expands {min(expanded):,}–{max(expanded):,} cells"
                if expanded
                else "expands few cells"
            )
            + ", milliseconds to under a second even in pure Python; the "
            "paper's 1.285 s, 12.282 s and 'more than 10 min at 100³' describe its "
            "implementation, not the algorithm.",
        ]

    # 4. The exact optimum --------------------------------------------------------------------
    lines = []
    for m in maps:
        f_opt = g(m, "optimal", "objective")
        if f_opt is None:
            continue
        parts = []
        for row in ("tgaco", "aco", "aco-step", "astar"):
            gap = _get(by[m][1], row, "gap")
            if gap is not None:
                parts.append(f"{by[m][1]['rows'][row]['label']} {100 * gap:+.0f} %")
        b = best_run(m, "tgaco")
        lines.append(
            f"  - {m}: f* = {f_opt:.2f} (length {n(g(m, 'optimal', 'distance'), '.2f')}, "
            f"{n(g(m, 'optimal', 'angle'), '.0f')}°, {n(g(m, 'optimal', 'turns'), '.0f')} changes, "
            f"found in {n(g(m, 'optimal', 'time_s'), '.2f')} s); mean gaps: "
            + ", ".join(parts)
            + (
                f"; TGACO's best run: f = {b['objective']:.1f} ({100 * (b['objective'] / f_opt - 1):+.0f} %)"
                if b
                else ""
            )
            + "."
        )
    if lines:
        opt_turns = [g(m, "optimal", "turns") for m in maps if g(m, "optimal", "turns") is not None]
        ratios = [
            1 + _get(by[m][1], "tgaco", "gap")
            for m in maps
            if _get(by[m][1], "tgaco", "gap") is not None
        ]
        L += [
            "4. **No colony comes close to the exact optimum of the paper's own objective** "
            "(the paper never computes it). With λ1 = 0.8 and λ2 = 0.2 a degree of turning costs "
            "as much as 0.25 cells of length, so the optimum of f flies a somewhat longer path "
            f"with only {min(opt_turns):.0f}–{max(opt_turns):.0f} turns. TGACO's target guidance "
            "(Eq. 9, μ2 = 0.98, β = 9) pulls every ant along the staircase towards the goal; f "
            "acts only through the pheromone deposit, which cannot undo that pull in 50 "
            + (
                f"iterations, so TGACO's mean f ends {min(ratios):.1f}–{max(ratios):.1f}× f*."
                if ratios
                else "iterations."
            )
            + " The paper's Table 2 shows the same tension at 20³ (the f-optimising run "
            "still has 256.5° and 8 changes).",
            *lines,
        ]

    # 5. Running times ---------------------------------------------------------------------------
    lines = []
    speed = [
        paper(m, "tgaco")["time_s"] / g(m, "tgaco", "time_s")
        for m in maps
        if paper(m, "tgaco") and g(m, "tgaco", "time_s")
    ]
    for m in maps:
        pt, pa = paper(m, "tgaco"), paper(m, "aco")
        t_t, a_t = g(m, "tgaco", "time_s"), g(m, "aco", "time_s")
        txt = f"  - {m}: TGACO {n(t_t, '.3f')} s" + (f" (paper {pt['time_s']:.3f} s)" if pt else "")
        if a_t is not None:
            txt += f", ACO {n(a_t, '.3f')} s" + (f" (paper {pa['time_s']:.3f} s)" if pa else "")
            txt += f": TGACO {a_t / t_t:.0f}× faster than our ACO" + (
                f" (paper: {pa['time_s'] / pt['time_s']:.0f}×)" if pa and pt else ""
            )
        lines.append(txt + ".")
    L += [
        "5. **Running times are not comparable in absolute terms.** The paper ran on a Core i5 "
        "(2.40 GHz) under Windows 10, most likely MATLAB; we run compiled JAX (XLA on CPU) for "
        "the colonies, timed after compilation, and pure-Python A* and optimum, on 2 CPU cores "
        "shared with other jobs (the load average is in the header and in compare.json)."
        + (
            f" Our TGACO is {min(speed):.0f}–{max(speed):.0f}× faster than the paper's;"
            if speed
            else ""
        )
        + " the ratios between TGACO and ACO are the comparable part:",
        *lines,
    ]

    # 6. Means vs best runs ------------------------------------------------------------------------
    lines = []
    for m in maps:
        b, pt = best_run(m, "tgaco"), paper(m, "tgaco")
        if b is None or pt is None:
            continue
        lines.append(
            f"  - {m}: our best TGACO run (by f): {b['distance']:.2f} long, {b['angle']:.0f}°, "
            f"{b['turns']} changes; the paper: {pt['distance']}, {pt['angle']:.0f}°, {pt['turns']}."
        )
    more = [
        m
        for m in maps
        if best_run(m, "tgaco")
        and paper(m, "tgaco")
        and best_run(m, "tgaco")["turns"] > paper(m, "tgaco")["turns"]
    ]
    if lines:
        L += [
            "6. **Means or best runs?** The paper does not say whether Tables 3–5 report one run, "
            "the best of several, or a mean (Table 1 uses means of 10 runs). We report means ± "
            "std over 10 seeds (3 for ACO at 100³)"
            + (
                f"; even our best runs turn more often than the paper's on {', '.join(more)}:"
                if more
                else ":"
            ),
            *lines,
        ]

    L += [
        "7. **The maps are not the paper's.** The paper publishes no map; paper-20, paper-30 "
        "and paper-100 are the project's stand-ins, built like its Figures 7–9 from a documented "
        "generator and fixed seeds (DESIGN §6). Absolute lengths, angles and turns differ from "
        "Tables 3–5 for every planner, A* included; only the relations between planners on the "
        "same map carry over.",
        "8. **Unstated settings.** The paper gives no turn or pitch limit (we use 90° and none), "
        "no corner rule (we use strict), no Q or τ0 (we use 10 and 1), no step budget (we use "
        "4·(X+Y+Z)) and no early/late split of Eq. (11) (we use the first third); our choices "
        "are in the configs and DESIGN §2–3. It also does not say which heuristic its ACO used "
        "(items 1–2).",
        "",
    ]
    return L


def coinciding_paths(result: dict) -> list[str]:
    """A note for every pair of planners whose best paths are the same cells (one hides the other)."""
    best = []
    for row in result["rows"].values():
        s = row["summary"]
        if "best_seed" in s:
            run = next(r for r in row["runs"] if r["seed"] == s["best_seed"])
            if "path" in run:
                best.append((row["label"], run["path"]))
    return [
        f"The best path of {a} is the same as {b}'s; {b}'s line hides it."
        for i, (a, pa) in enumerate(best)
        for b, pb in best[i + 1 :]
        if pa == pb
    ]


def render_markdown(
    exps: list[dict], results: list[dict], meta: dict[str, Any], fig_rel: str
) -> str:
    """The whole ``compare.md``."""
    L = [
        "# TGACO vs classic ACO vs A* vs the exact optimum (paper Tables 3–5, Figures 7–9)",
        "",
        f"Made by: `{meta['command']}`",
        "",
        f"Code: commit `{meta.get('git', '?')}`; {meta['date']}; "
        f"{meta['env'].get('platform')}, {meta['env'].get('cpu_count')} CPUs "
        f"(load average {meta.get('load', '?')}), jax {meta['env'].get('jax')}, "
        f"devices {', '.join(meta['env'].get('devices', []))}. Total wall time "
        f"{meta.get('wall_s', 0):.0f} s. Every number comes from `compare.json` beside this file.",
        "",
    ]
    if meta.get("rendered"):
        r = meta["rendered"]
        L += [
            f"Text, tables and figures re-rendered from that `compare.json` (no planner re-run) "
            f"by `{r['command']}` at commit `{r['git']}`, {r['date']}.",
            "",
        ]
    for m in meta.get("merged", []):
        L += [
            f"Rows {', '.join(m['rows'])} (re-)run and merged into `compare.json` by `{m['command']}` "
            f"at commit `{m['git']}`, {m['date']} (load average {m['load_at_start'][0]:.1f}); "
            "every other row is as first measured.",
            "",
        ]
    if meta.get("quick"):
        L += [
            f"**Quick mode**: {QUICK['n_ants']} ants × {QUICK['n_iters']} iterations, at most "
            f"{QUICK['seeds']} seeds; a smoke test, not a result.",
            "",
        ]
    e0 = exps[0]
    lim = e0.get("limits", {})
    L += [
        "## Setup",
        "",
        "- Every planner runs through `tgaco_jax.plan` with the map's own start and goal "
        "(opposite corners) and the corner rule "
        f"`{e0.get('rule', 'strict')}`. Limits for every planner: max turn "
        f"{lim.get('max_turn_deg', 90):g}° (Eq. 2), max pitch {lim.get('max_pitch_deg', 90):g}° "
        f"(Eq. 3), L_max {lim.get('l_max', math.inf):g} (Eq. 4).",
        "- **TGACO**: node pheromone (Eq. 10–11), target guidance (Eqs. 8–9), anti-deadlock, "
        "α = 1, β = 9, ρ = 0.2, μ1 = 0.02, μ2 = 0.98, λ1 = 0.8, λ2 = 0.2.",
        "- **TGACO-plus** (the project's own, `--algorithm tgaco-plus`): faithful TGACO with the "
        "same parameters plus two switches of the shared engine — a *straightness* reward "
        "(weight 8 added to the log-weight of the move that continues the previous one, so the "
        "walk itself prefers flying straight, which the angle term of f rewards) and a "
        "*geodesic pull* (log-weight −w·(D_j − D_i) with D the exact shortest-path length to the "
        "goal, computed once per map, which leads the ants around walls; w = 12·(D(start)/octile − 1), "
        "so there is almost no pull where the obstacles hardly bend the way and a strong one "
        "through a maze). Two more switches exist "
        "(edge pheromone, path post-optimisation) but did not pay for their time in "
        "`experiments/results/ablation.md`, which measures each switch alone.",
        "- **ACO (goal heuristic)**: the `aco` preset — edge pheromone, Ant System deposit "
        "Q/L_k by every successful ant (Eq. 7), no anti-deadlock (a stuck ant fails), tabu "
        "list, objective = length; heuristic η_j = 1/d(j, goal) (Euclidean); α = 1, β = 9, ρ = 0.2.",
        "- **ACO (step heuristic, Eq. 5)**: the same with η_ij = 1/d_ij, Eq. (5) literally.",
        "- Colonies: 50 ants × 50 iterations, seeds 0..n−1 (n in each row's label); "
        "Q = 10, τ0 = 1 (project defaults). **A***: exact shortest path. **Optimal f**: the "
        "exact optimum of Eq. (1) with λ1 = 0.8, λ2 = 0.2 under the same limits (DESIGN §4).",
        "- Columns: mean ± sample std over the runs that found a path (std omitted when 0 or "
        "one run). Objective = f = 0.8·Σl + 0.2·Σθ recomputed from every row's path, whatever "
        "the planner optimised. Running Time = `runtime_s` (planning only, after compilation; "
        "all runs); Compile = `compile_s` of the first seed (plan() caches the compiled "
        "program). Success rate = runs that found a path, and the share of all ants that "
        "reached the goal. Gap to optimum = mean f / f* − 1.",
        "- Figures: the best run of each planner (by its own objective) in 3D, like the "
        "paper's Figures 7–9; convergence: each run's best-so-far objective divided by the "
        "exact optimum of the objective that colony optimises (TGACO: f; ACO: the length), "
        "mean ± std over the runs that have found a path by that iteration (so a curve starts, "
        "or jumps, when a run finds its first path); success: the share of ants per iteration "
        "that reached the goal, mean ± std over the runs.",
        "- ¹ The paper reports no objective values; its f is computed here from its distance "
        "and angle columns, on its own (unpublished) map.",
        "",
    ]
    for exp, res in zip(exps, results, strict=True):
        n = load_map(exp["map"]).occupancy.shape[0]
        L += [
            f"## {exp.get('title', exp['map'])} — map `{exp['map']}` "
            f"(paper {exp.get('paper_table', '')}, {exp.get('paper_figure', '')})",
            "",
            f"Config: `{exp['_file']}`.",
            "",
            *render_table(exp, res),
            "",
        ]
        notes = [f"- {r['label']}: {r['note']}" for r in res["rows"].values() if r["note"]]
        skipped = exp.get("skipped", {})
        notes += [f"- Not run: {k} — {v}" for k, v in skipped.items()]
        if notes:
            L += notes + [""]
        imp = render_improvements(exp, res)
        if imp:
            L += [
                "Improvements of TGACO, `(X − TGACO) / X`, recomputed from the means above; "
                "the paper's quoted figures and the same formula applied to the paper's table "
                "(a negative value: TGACO is worse):",
                "",
                *imp,
                "",
            ]
        own = render_own_objective(res)
        if len(own) > 2:
            L += [
                "Each colony on the objective it optimises itself (ACO: the length; TGACO: f), "
                "against the exact optimum of that objective under the same limits:",
                "",
                *own,
                "",
            ]
        L += [
            f"![best paths on {exp['map']}]({fig_rel}/compare_paths_{n}.png)",
            "",
            *(f"{line}\n" for line in coinciding_paths(res)),
            f"![convergence on {exp['map']}]({fig_rel}/compare_convergence_{n}.png)",
            "",
            f"![ant success on {exp['map']}]({fig_rel}/compare_success_{n}.png)",
            "",
        ]
    L += render_disagreements(exps, results)
    return "\n".join(L).rstrip() + "\n"


# --------------------------------------------------------------------------- main


def _git_commit() -> str:
    """The short commit hash, with " + uncommitted changes" when tracked files differ."""
    try:
        head = subprocess.run(
            ["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"],
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "-C", str(ROOT), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
        return head + (" + uncommitted changes" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def finish(exps: list[dict], results: list[dict], meta: dict, out: Path) -> None:
    """Summaries, improvements, figures and both output files."""
    for exp, res in zip(exps, results, strict=True):
        f_opt = optimum_of(res)
        for row in res["rows"].values():
            row["summary"] = summarise(row, f_opt)
        res["f_opt"] = f_opt
        res["improvements"] = improvements({k: r["summary"] for k, r in res["rows"].items()})
        res["figures"] = [str(p.relative_to(out)) for p in make_figures(exp, res, out / "figures")]
    write_text_atomic(out / "compare.md", render_markdown(exps, results, meta, "figures"))
    _drop_paths(results)
    for res in results:  # the histories are float32: 7 significant digits say all of it
        for row in res["rows"].values():
            for r in row["runs"]:
                for k, v in r.get("history", {}).items():
                    r["history"][k] = [None if x is None else float(f"{x:.7g}") for x in v]
    write_text_atomic(
        out / "compare.json", dump_json({"meta": meta, "configs": exps, "results": results})
    )


_NUMBER_LIST = re.compile(
    r"\[\s*([-+0-9.eE]+|null|true|false)(\s*,\s*([-+0-9.eE]+|null|true|false))*\s*\]"
)


def dump_json(obj) -> str:
    """Indented JSON with every list of plain numbers on one line (histories, cells)."""
    text = json.dumps(jsonable(obj, keep_inf=True), indent=2, ensure_ascii=False)
    return _NUMBER_LIST.sub(lambda m: " ".join(m.group(0).split()), text) + "\n"


def _drop_paths(results: list[dict]) -> None:
    """Keep the path of each row's best run only (the JSON stays small)."""
    for res in results:
        for row in res["rows"].values():
            keep = row["summary"].get("best_seed")
            for r in row["runs"]:
                if r["seed"] != keep:
                    r.pop("path", None)


def _restore(doc: dict) -> tuple[list[dict], list[dict], dict]:
    """Configs, results and meta from a ``compare.json`` (``inf`` strings back to floats)."""

    def back(v):
        if isinstance(v, dict):
            return {k: back(x) for k, x in v.items()}
        if isinstance(v, list):
            return [back(x) for x in v]
        if v == "inf":
            return math.inf
        return v

    doc = back(doc)
    exps = doc["configs"]
    for i, (exp, res) in enumerate(zip(exps, doc["results"], strict=True)):
        for row in res["rows"].values():
            row.pop("summary", None)
        # The texts (labels, notes, skipped rows, the paper's numbers) come from the config
        # file as it is now, as long as it still describes the runs that were made.
        f = ROOT / exp["_file"]
        if not f.is_file():
            continue
        fresh = load_experiment(f)
        same = set(fresh["rows"]) == set(res["rows"]) and all(
            fresh["rows"][k]["algorithm"] == r["algorithm"]
            and row_settings(fresh, fresh["rows"][k], doc["meta"]["quick"])
            == (r["params"], r["config"], r["seeds"])
            for k, r in res["rows"].items()
        )
        if not same:
            print(f"{f}: changed since the runs; keeping the stored config", file=sys.stderr)
            continue
        exps[i] = fresh
        for k, r in res["rows"].items():
            r["label"] = fresh["rows"][k].get("label", k)
            r["note"] = fresh["rows"][k].get("note", "")
    return exps, doc["results"], doc["meta"]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="tiny settings: paper-20, 2 seeds, 8 x 5")
    ap.add_argument("--out", default=str(ROOT / "experiments" / "results"), help="output folder")
    ap.add_argument(
        "--configs", nargs="+", default=None, help="experiment TOML files (default: the three)"
    )
    ap.add_argument(
        "--rows",
        help="run only these rows (comma-separated, e.g. tgaco-plus) and merge them into "
        "OUT/compare.json, keeping every other row as it was measured",
    )
    ap.add_argument(
        "--render-only",
        action="store_true",
        help="re-render compare.md and the figures from OUT/compare.json without running",
    )
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    def log(msg: str) -> None:
        print(msg, file=sys.stderr, flush=True)

    if args.render_only:
        exps, results, meta = _restore(json.loads((out / "compare.json").read_text()))
        shown = sys.argv[1:] if argv is None else list(argv)
        meta["rendered"] = {
            "command": shlex.join(["python", "experiments/compare.py", *shown]),
            "date": time.strftime("%Y-%m-%d %H:%M:%S %Z"),
            "git": _git_commit(),
        }
        finish(exps, results, meta, out)
        return 0

    if args.rows:
        wanted = set(args.rows.split(","))
        exps_old, results, meta = _restore(json.loads((out / "compare.json").read_text()))
        files = args.configs or DEFAULT_CONFIGS
        exps = [load_experiment(f) for f in files]
        shown = sys.argv[1:] if argv is None else list(argv)
        meta.setdefault("merged", []).append(
            {
                "command": shlex.join(["python", "experiments/compare.py", *shown]),
                "rows": sorted(wanted),
                "date": time.strftime("%Y-%m-%d %H:%M:%S %Z"),
                "git": _git_commit(),
                "load_at_start": [round(x, 2) for x in os.getloadavg()],
            }
        )
        for exp, res in zip(exps, results, strict=True):
            new = {n: r for n, r in exp["rows"].items() if n in wanted}
            part = run_experiment({**exp, "rows": new}, False, log)
            merged = {}
            for n in exp["rows"]:  # the config's row order
                merged[n] = part["rows"][n] if n in new else res["rows"][n]
            res["rows"] = merged
        finish(exps, results, meta, out)
        return 0

    files = args.configs or (QUICK["configs"] if args.quick else DEFAULT_CONFIGS)
    exps = [load_experiment(f) for f in files]
    argv_shown = sys.argv[1:] if argv is None else list(argv)
    meta: dict[str, Any] = {
        "command": shlex.join(["python", "experiments/compare.py", *argv_shown]),
        "quick": bool(args.quick),
        "date": time.strftime("%Y-%m-%d %H:%M:%S %Z"),
        "git": _git_commit(),
        "env": environment(),
        "load_at_start": [round(x, 2) for x in os.getloadavg()],
    }
    t0 = time.perf_counter()
    results = []
    for exp in exps:
        log(f"{exp['name']}: map {exp['map']}")
        results.append(run_experiment(exp, args.quick, log))
    meta["wall_s"] = time.perf_counter() - t0
    meta["load_at_end"] = [round(x, 2) for x in os.getloadavg()]
    meta["load"] = (
        f"{meta['load_at_start'][0]:.1f} at the start, {meta['load_at_end'][0]:.1f} at the end"
    )
    finish(exps, results, meta, out)
    log(f"wrote {out / 'compare.md'}, {out / 'compare.json'} and figures in {out / 'figures'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
