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
import subprocess
import sys
import time
import tomllib
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from tgaco_jax import ALGORITHMS, load_map, path_metrics, plan, plot_convergence, plot_paths
from tgaco_jax.params import PARAM_RANGES
from tgaco_jax.provenance import environment, write_text_atomic

sys.path.insert(0, str(Path(__file__).resolve().parent))  # experiments/_report.py
from _report import (  # noqa: E402
    MISSING,
    above_below,
    command_line,
    faster_slower,
    fill,
    finite,
    md_table,
    mean_std,
    pct,
    pm,
    span,
    write_results_json,
)

Log = Callable[[str], None]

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


def run_row(exp: dict, name: str, row: dict, quick: bool, log: Log) -> dict[str, Any]:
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
            "distance": finite(res.distance),
            "angle": finite(res.total_angle_deg),
            "turns": int(res.turns),
            "own_objective": finite(res.objective),
            "objective": finite(path_metrics(res.path, lam1, lam2).objective)
            if res.success
            else None,
            "time_s": float(res.runtime_s),
            "compile_s": float(res.compile_s),
            "wall_s": wall,
            "message": res.message,
            "path": np.asarray(res.path).tolist(),
        }
        if res.history is not None:
            rec["history"] = {k: [finite(x) for x in v] for k, v in res.history.items()}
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


def own_optimum(exp: dict, params: dict, cache: dict, log: Log) -> float | None:
    """The exact optimum of the objective a colony optimises (its own λ1, λ2, same limits)."""
    lam = (float(params.get("lambda1", 0.8)), float(params.get("lambda2", 0.2)))
    key = (exp["map"], lam)
    if key not in cache:
        p = dict(exp.get("limits", {}))
        p.update(lambda1=lam[0], lambda2=lam[1])
        res = plan(exp["map"], algorithm="optimal", params=p, rule=exp.get("rule", "strict"))
        cache[key] = finite(res.objective)
        log(f"  {exp['map']:>9} optimum of f(λ1={lam[0]:g}, λ2={lam[1]:g}) = {res.objective:.3f}")
    return cache[key]


def run_experiment(exp: dict, quick: bool, log: Log) -> dict[str, Any]:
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


def summarise(row: dict, f_opt: float | None) -> dict[str, Any]:
    """Mean ± std over the successful runs of one row, success counts and the gap to f*."""
    ok = [r for r in row["runs"] if r["success"]]
    s: dict[str, Any] = {
        k: mean_std([r[k] for r in ok], None)
        for k in ("distance", "angle", "turns", "objective", "own_objective")
    }
    s["time_s"] = mean_std([r["time_s"] for r in row["runs"]], None)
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
    out = [fig_dir / f"compare_paths_{n}.png"]
    plot_paths(
        md.occupancy,
        paths,
        out[-1],
        start=md.start,
        goal=md.goal,
        title=f"Best path of each planner on {where}; f = {lam1:g}·Σl + {lam2:g}·Σθ",
        layout="panels",
    )
    if curves:
        out.append(fig_dir / f"compare_convergence_{n}.png")
        plot_convergence(
            curves,
            out[-1],
            key="best objective / its optimum",
            best_so_far=True,
            clip=(1.0, None),
            title=f"Convergence on {exp['map']}: best-so-far objective / exact optimum (1 = optimal)",
            caption="best so far per seed; mean ± std over the seeds with a path, "
            "once all of them have one",
        )
        out.append(fig_dir / f"compare_success_{n}.png")
        plot_convergence(
            success,
            out[-1],
            key="success_rate",
            clip=(0.0, 1.0),
            ylabel="share of ants reaching the goal",
            title=f"Share of ants reaching the goal on {exp['map']}",
            caption="mean ± std over the seeds, the band clipped to [0, 1]",
        )
    return out


# --------------------------------------------------------------------------- markdown


def _pmz(ms: Sequence[float] | None, nd: int) -> str:
    """``mean ± std``, the std left out when it is 0 (one run, or every run the same)."""
    return pm(ms, nd, hide_zero_std=True)


def render_table(exp: dict, result: dict) -> list[str]:
    """The paper-style table of one map: our rows, then the paper's."""
    lam1, lam2 = float(exp["score"]["lambda1"]), float(exp["score"]["lambda2"])
    header = (
        "Algorithm",
        "Total Distance",
        "Total Angle (°)",
        "Attitude Change Times",
        f"Objective f ({lam1:g}·Σl + {lam2:g}·Σθ)",
        "Running Time (s)",
        "Compile (s)",
        "Success rate",
        "Gap to optimum",
    )
    rows = []
    for row in result["rows"].values():
        s = row["summary"]
        seeds = f", {s['n_runs']} seeds" if row["algorithm"] in COLONIES else ""
        succ = f"{s['n_ok']}/{s['n_runs']} runs"
        if s["ant_success"] is not None:
            succ += f"; ants {100 * s['ant_success']:.0f} %"
        gap = None if s["gap"] is None else 100 * s["gap"]
        rows.append(
            (f"{row['label']} (ours{seeds})", _pmz(s["distance"], 2), _pmz(s["angle"], 1))
            + (_pmz(s["turns"], 1), _pmz(s["objective"], 2), _pmz(s["time_s"], 3))
            + (f"{s['compile_s']:.2f}", succ, pct(gap, signed=True))
        )
    for name, p in exp.get("paper", {}).get("rows", {}).items():
        label = "ACO" if name == "aco" else exp["rows"].get(name, {}).get("label", name)
        f = lam1 * p["distance"] + lam2 * p["angle"]
        rows.append(
            (f"{label} (paper)", f"{p['distance']:.1f}", f"{p['angle']:.0f}", p["turns"])
            + (f"{f:.2f}¹", f"{p['time_s']:.3f}", MISSING, MISSING, MISSING)
        )
    return md_table(header, rows)


def render_improvements(exp: dict, result: dict) -> list[str]:
    """TGACO's improvements over each baseline: ours, the paper's quoted, the paper's table."""
    ours = result["improvements"]
    if not ours:
        return []
    sources = (
        ("paper, quoted", exp.get("paper", {}).get("improvements", {})),
        ("paper, from its table", paper_improvements(exp.get("paper", {}).get("rows", {}))),
    )
    rows = []
    for name, imp in ours.items():
        label = result["rows"][name]["label"]
        rows.append((f"{label} (ours)", *(pct(imp[k]) for k, _ in IMPROVEMENT_KEYS)))
        for what, table in sources:
            if name in table:  # the paper has one ACO: it stands beside our row named like it
                short = label.split(" (")[0]
                rows.append(
                    (f"{short} ({what})", *(pct(table[name].get(k)) for k, _ in IMPROVEMENT_KEYS))
                )
    return md_table(("TGACO improves on", *(label for _, label in IMPROVEMENT_KEYS)), rows)


def _objective_name(lam: Sequence[float], short: bool = False) -> str:
    """The objective a colony optimises, from its λ1, λ2."""
    if lam[1] == 0:
        return "length" if short else "length Σl (λ1 = 1, λ2 = 0)"
    return f"f(λ1={lam[0]:g}, λ2={lam[1]:g})" if short else f"f, λ1 = {lam[0]:g}, λ2 = {lam[1]:g}"


def render_own_objective(result: dict) -> list[str]:
    """Each colony scored on the objective it optimises itself."""
    rows = []
    for row in result["rows"].values():
        if row["algorithm"] not in COLONIES or not row.get("own_optimum"):
            continue
        s = row["summary"]
        best = None
        if "best_seed" in s:
            b = next(r for r in row["runs"] if r["seed"] == s["best_seed"])
            best = 100 * (b["own_objective"] / row["own_optimum"] - 1)
        gap = None if s["own_gap"] is None else 100 * s["own_gap"]
        rows.append(
            (row["label"], _objective_name(row["own_lambda"]), _pmz(s["own_objective"], 2))
            + (f"{row['own_optimum']:.2f}", pct(gap, signed=True), pct(best, signed=True))
        )
    header = ("Colony", "Its objective", "Mean (± std)", "Exact optimum of it", "Gap")
    return md_table((*header, "Best seed's gap"), rows)


def last_rate(row: dict) -> float:
    """The share of ants that reached the goal in the last iteration, mean over the runs."""
    rates = [r["history"]["success_rate"][-1] for r in row["runs"] if "history" in r]
    return float(np.mean(rates)) if rates else float("nan")


# ------------------------------------------------------------- where we disagree, and why
#
# Every item is a heading and one line per map, written by a template from the rows the item
# compares; every judgement in a heading ("reproduce", "faster") is chosen from the numbers.


class Maps:
    """The configs and results of every map, with the look-ups the disagreement items use."""

    def __init__(self, exps: list[dict], results: list[dict]) -> None:
        self.by = {e["map"]: (e, r) for e, r in zip(exps, results, strict=True)}
        self.maps = list(self.by)

    def row(self, m: str, row: str) -> dict | None:
        return self.by[m][1]["rows"].get(row)

    def get(self, m: str, row: str, key: str) -> float | None:
        """The mean (or the value) of summary ``key`` of a row; None when it has none."""
        r = self.row(m, row)
        v = None if r is None else r["summary"][key]
        return v[0] if isinstance(v, tuple | list) else v

    def imp(self, m: str, base: str, key: str) -> float | None:
        return self.by[m][1]["improvements"].get(base, {}).get(key)

    def imps(self, m: str, base: str) -> list[str]:
        """TGACO's improvements over ``base`` in every column, signed percentages."""
        return [pct(self.imp(m, base, k), signed=True) for k, _ in IMPROVEMENT_KEYS]

    def paper(self, m: str, row: str) -> dict | None:
        return self.by[m][0].get("paper", {}).get("rows", {}).get(row)

    def quoted(self, m: str, base: str) -> dict:
        return self.by[m][0].get("paper", {}).get("improvements", {}).get(base, {})

    def best_run(self, m: str, row: str) -> dict | None:
        """The successful run of a row with the smallest f."""
        ok = [x for x in (self.row(m, row) or {"runs": []})["runs"] if x["success"]]
        return min(ok, key=lambda x: (x["objective"], x["seed"])) if ok else None

    def label(self, m: str, row: str) -> str:
        return self.by[m][1]["rows"][row]["label"]


def _item(head: str, lines: list[str], why: str = "") -> list[str]:
    """One numbered item (the number is added by :func:`render_disagreements`)."""
    return [f"**{head}**" + (f" {why}" if why else ""), *lines]


ACO_LINE = (
    "  - {map}: TGACO improves on our ACO by {imp[0]} (distance), {imp[1]} (angle), "
    "{imp[2]} (attitude changes), {imp[3]} (running time){quoted}. Our ACO: {distance:.2f} "
    "long ({over} the shortest path), {angle:.0f}°, {turns:.1f} changes, {ants:.0f} % of its "
    "ants arrive ({last:.0f} % in the last iteration)."
)
ACO_WHY = (
    "   Why: our ACO uses the heuristic grid-ACO codes use, η_j = 1/d(j, goal), with β = 9, "
    "so its ants are pulled hard towards the goal: its mean length is {over}{paper_longer}. "
    "What TGACO keeps is the turning: ACO optimises the length alone (Eq. 7 deposits Q/L_k), "
    "so among its many near-shortest staircases nothing prefers straight ones, whereas TGACO "
    "scores its paths with f (λ2 = {lam2:g} per degree). The paper does not say which "
    "heuristic, step budget, Q or τ0 its ACO used, so its ACO rows cannot be reproduced "
    "exactly.{unpublished}"
)
ACO_UNPUBLISHED = (
    " On {map}, where the paper could not run ACO at all, ours does run: {ants:.0f} % of its "
    "ants arrive ({last:.0f} % in the last iteration; an ant that gets stuck fails, there is "
    "no anti-deadlock) and its mean path is {over} the shortest path."
)


def _aco_facts(c: Maps, m: str) -> dict[str, Any]:
    """The figures of our goal-heuristic ACO on one map, for the templates."""
    row = c.row(m, "aco")
    own = c.get(m, "aco", "own_gap")
    return {
        "map": m,
        "imp": c.imps(m, "aco"),
        "distance": c.get(m, "aco", "distance"),
        "angle": c.get(m, "aco", "angle"),
        "turns": c.get(m, "aco", "turns"),
        "over": MISSING if own is None else above_below(1 + own, 1.0, 1),
        "ants": 100 * (row["summary"]["ant_success"] or 0),
        "last": 100 * last_rate(row),
    }


def item_aco(c: Maps, lam2: float) -> list[str]:
    """TGACO against classic ACO (goal heuristic)."""
    with_aco = [m for m in c.maps if c.imp(m, "aco", "distance") is not None]
    if not with_aco:
        return []
    better = all(
        (c.imp(m, "aco", "angle") or 0) > 0 and (c.imp(m, "aco", "turns") or 0) > 0
        for m in with_aco
    )
    small = [
        m
        for m in with_aco
        if c.quoted(m, "aco")
        and abs(c.imp(m, "aco", "distance")) < 0.5 * c.quoted(m, "aco")["distance"]
    ]
    head = (
        "TGACO's smaller angles and fewer attitude changes than classic ACO reproduce"
        if better
        else "TGACO's advantage in angles and attitude changes over classic ACO does not hold on every map"
    )
    if small:
        head += (
            f"; its distance advantage does not (on {', '.join(small)}: less than half the paper's)"
        )
    facts = [_aco_facts(c, m) for m in with_aco]
    lines = []
    for f in facts:
        q = c.quoted(f["map"], "aco")
        quoted = (
            fill("; the paper quotes {distance} %, {angle} %, {turns} %, {time_s} %", q)
            if q
            else ""
        )
        lines.append(fill(ACO_LINE, f, quoted=quoted))
    paper_longer = [
        f"{above_below(c.paper(m, 'aco')['distance'], c.paper(m, 'astar')['distance'])} at {m}"
        for m in with_aco
        if c.paper(m, "aco") and c.paper(m, "astar")
    ]
    why = fill(
        ACO_WHY,
        over=", ".join(f"{f['over']} the shortest path at {f['map']}" for f in facts),
        paper_longer=(
            f", while the paper's ACO is longer than the paper's A* ({', '.join(paper_longer)})"
            if paper_longer
            else ""
        ),
        lam2=lam2,
        unpublished="".join(
            fill(ACO_UNPUBLISHED, f) for f in facts if not c.paper(f["map"], "aco")
        ),
    )
    return _item(head + ".", [*lines, why])


ACO_STEP_LINE = (
    "  - {map}: {n_ok}/{n_runs} runs found a path, {ants:.0f} % of all ants arrived{found}."
)
ACO_STEP_FOUND = "; mean length {distance:.1f}, {angle:.0f}°, {turns:.1f} changes"


def item_aco_step(c: Maps) -> list[str]:
    """ACO with Eq. (5)'s step heuristic taken literally."""
    lines, facts = [], {}
    for m in c.maps:
        r = c.row(m, "aco-step")
        if r is None:
            continue
        s = r["summary"]
        f = {k: c.get(m, "aco-step", k) for k in ("distance", "angle", "turns")}
        facts[m] = f
        found = fill(ACO_STEP_FOUND, f) if s["n_ok"] else ""
        lines.append(fill(ACO_STEP_LINE, s, map=m, ants=100 * (s["ant_success"] or 0), found=found))
    for m in c.maps:
        if "aco-step" in c.by[m][0].get("skipped", {}):
            lines.append(f"  - {m}: not run ({c.by[m][0]['skipped']['aco-step']})")
    if not lines:
        return []
    between = [
        (m, c.paper(m, "aco")["distance"])
        for m, f in facts.items()
        if c.paper(m, "aco") and f["distance"] is not None and c.get(m, "aco", "distance")
    ]
    inside = [(m, d) for m, d in between if c.get(m, "aco", "distance") < d < facts[m]["distance"]]
    rate = [100 * (c.row(m, "aco-step")["summary"]["ant_success"] or 0) for m in facts]
    head = (
        "ACO with Eq. (5) taken literally (η_ij = 1/d_ij): only "
        f"{span(rate, unit=' %')} of its ants reach the goal."
    )
    why = (
        "That heuristic has no pull towards the goal and prefers axis moves; with no "
        "anti-deadlock and a step budget of 4·(X+Y+Z) moves, an ant that does not arrive fails."
    )
    tail = []
    if between:
        where = "mean length " + " and ".join(f"{d:.1f} at {m}" for m, d in between)
        verdict = (
            "lies between our two variants on every map, so it was neither of them"
            if len(inside) == len(between)
            else "lies between our two variants on " + (", ".join(m for m, _ in inside) or "no map")
        )
        tail = [
            f"   The paper's ACO ({where}) {verdict}; the comparison of TGACO with 'ACO' "
            "depends on which ACO, which the paper leaves open."
        ]
    return _item(head, lines + tail, why)


ASTAR_LINE = (
    "  - {map}: TGACO vs our A*: {imp} (A* {astar_s:.3f} s, TGACO {tgaco_s:.3f} s){table}. "
    "Our A*: {angle:.0f}°, {turns:.0f} changes{paper}."
)
ASTAR_WHY = (
    "   Why: (a) A*'s angles and turns are those of whichever shortest path its tie-breaking "
    "returns; ours (smaller heuristic first, then the smaller flat index) returns a staircase "
    "of diagonal and axis moves with many small turns.{paper_same} (b) A* on these grids "
    "expands {expanded} cells in {astar_s} s in pure Python; the paper's {paper_s} describe "
    "its implementation, not the algorithm."
)


def _astar_head(c: Maps, ms: list[str]) -> str:
    """The heading of the A* item, from the signs of TGACO's improvements."""
    slower = [m for m in ms if (c.imp(m, "astar", "time_s") or 0) < 0]
    head = "Against A* the paper's claims mostly do not reproduce"
    if slower:
        head += f": our A* is faster than TGACO on {', '.join(slower)}"
    head += "; TGACO is never shorter than A* (it cannot be)"
    worse = [
        f"{what} on {', '.join(where)}"
        for what, key in (("a larger total angle", "angle"), ("more attitude changes", "turns"))
        if (where := [m for m in ms if (c.imp(m, "astar", key) or 0) < 0])
    ]
    return head + (", and it has " + " and ".join(worse) if worse else "")


def item_astar(c: Maps) -> list[str]:
    """TGACO against A*."""
    ms = [m for m in c.maps if c.imp(m, "astar", "distance") is not None]
    if not ms:
        return []
    lines = []
    for m in ms:
        pt = paper_improvements(c.by[m][0].get("paper", {}).get("rows", {})).get("astar", {})
        pa = c.paper(m, "astar")
        table = "; the paper's table: " + ", ".join(
            pct(pt.get(k), signed=True) for k, _ in IMPROVEMENT_KEYS
        )
        facts = {k: c.get(m, "astar", k) for k in ("angle", "turns")}
        lines.append(
            fill(
                ASTAR_LINE,
                facts,
                map=m,
                imp=", ".join(c.imps(m, "astar")),
                astar_s=c.get(m, "astar", "time_s"),
                tgaco_s=c.get(m, "tgaco", "time_s"),
                table=table if pt else "",
                paper=fill(" (paper's: {angle:.0f}°, {turns})", pa) if pa else "",
            )
        )
    expanded = [r["expanded"] for m in ms for r in c.row(m, "astar")["runs"] if "expanded" in r]
    papers = [(m, c.paper(m, "astar")) for m in ms if c.paper(m, "astar")]
    same = {(p["angle"], p["turns"]) for _, p in papers}
    paper_same = (
        f" The paper's A* has exactly {papers[0][1]['angle']:.0f}° and {papers[0][1]['turns']} "
        f"attitude changes on all of {', '.join(m for m, _ in papers)}, which suggests emptier "
        "maps, another tie-breaking, or a copied row."
        if len(papers) > 1 and len(same) == 1
        else ""
    )
    why = fill(
        ASTAR_WHY,
        paper_same=paper_same,
        expanded=span(expanded, ",d"),
        astar_s=span([c.get(m, "astar", "time_s") for m in ms], ".3f"),
        paper_s=", ".join(f"{p['time_s']:.3f} s" for _, p in papers) or "times",
    )
    head = _astar_head(c, ms)
    note = "A negative value means TGACO is worse (columns: distance, angle, attitude changes, running time):"
    return _item(head + ".", [*lines, why], note)


OPTIMUM_LINE = (
    "  - {map}: f* = {objective:.2f} (length {distance:.2f}, {angle:.0f}°, {turns:.0f} changes, "
    "found in {time_s:.2f} s); mean gaps: {gaps}{best}."
)
OPTIMUM_WHY = (
    "(the paper never computes it). With λ1 = {lam1:g} and λ2 = {lam2:g} a degree of turning "
    "costs as much as {per_degree:g} cells of length, so the optimum of f trades length for "
    "turns: its path is {longer}, with only {turns} turns. TGACO's target guidance (Eq. 9, μ2 = 0.98, β = 9) "
    "pulls every ant along the staircase towards the goal; f acts only through the pheromone "
    "deposit, which does not undo that pull in the colony's iterations: TGACO's mean f ends "
    "{ratios}× f*."
)


def item_optimum(c: Maps, lam1: float, lam2: float) -> list[str]:
    """The colonies against the exact optimum of Eq. (1)."""
    ms = [m for m in c.maps if c.get(m, "optimal", "objective") is not None]
    if not ms:
        return []
    lines, colony_gaps = [], {}
    for m in ms:
        rows = [r for r in ("tgaco", "aco", "aco-step", "astar") if c.get(m, r, "gap") is not None]
        gaps = ", ".join(f"{c.label(m, r)} {100 * c.get(m, r, 'gap'):+.0f} %" for r in rows)
        for r in c.by[m][1]["rows"].values():
            if r["algorithm"] in COLONIES and r["summary"]["gap"] is not None:
                colony_gaps.setdefault(r["label"], []).append(100 * r["summary"]["gap"])
        f_opt = c.get(m, "optimal", "objective")
        b = c.best_run(m, "tgaco")
        best = (
            f"; TGACO's best run: f = {b['objective']:.1f} ({100 * (b['objective'] / f_opt - 1):+.0f} %)"
            if b
            else ""
        )
        facts = {
            k: c.get(m, "optimal", k) for k in ("objective", "distance", "angle", "turns", "time_s")
        }
        lines.append(fill(OPTIMUM_LINE, facts, map=m, gaps=gaps, best=best))
    longer = [
        f"{above_below(c.get(m, 'optimal', 'distance'), c.get(m, 'astar', 'distance'))} the shortest at {m}"
        for m in ms
        if c.get(m, "astar", "distance")
    ]
    why = fill(
        OPTIMUM_WHY,
        lam1=lam1,
        lam2=lam2,
        per_degree=lam2 / lam1,
        longer=", ".join(longer) or "as long as it needs",
        turns=span([c.get(m, "optimal", "turns") for m in ms]),
        ratios=span(
            [1 + c.get(m, "tgaco", "gap") for m in ms if c.get(m, "tgaco", "gap") is not None],
            ".1f",
        ),
    )
    gaps = "; ".join(f"{k} {span(v, '.0f', ' %')}" for k, v in colony_gaps.items())
    head = "How far each colony's mean f lies above the exact optimum of the paper's own objective"
    head += f": {gaps}" if gaps else ""
    return _item(head, lines, why)


TIMES_LINE = "  - {map}: TGACO {tgaco_s:.3f} s{paper_t}{aco}."
TIMES_ACO = ", ACO {aco_s:.3f} s{paper_a}: TGACO {speed} than our ACO{paper_speed}"


def item_times(c: Maps) -> list[str]:
    """Running times, ours and the paper's."""
    lines, speed = [], []
    for m in c.maps:
        pt, pa = c.paper(m, "tgaco"), c.paper(m, "aco")
        t_t, a_t = c.get(m, "tgaco", "time_s"), c.get(m, "aco", "time_s")
        if pt and t_t:
            speed.append(pt["time_s"] / t_t)
        aco = ""
        if a_t is not None and t_t:
            aco = fill(
                TIMES_ACO,
                aco_s=a_t,
                paper_a=f" (paper {pa['time_s']:.3f} s)" if pa else "",
                speed=faster_slower(t_t, a_t),
                paper_speed=f" (paper: {faster_slower(pt['time_s'], pa['time_s'])})"
                if pa and pt
                else "",
            )
        paper_t = f" (paper {pt['time_s']:.3f} s)" if pt else ""
        lines.append(fill(TIMES_LINE, map=m, tgaco_s=t_t, paper_t=paper_t, aco=aco))
    ours = ""
    if speed:
        word = "faster" if min(speed) > 1 else "slower" if max(speed) < 1 else "faster or slower"
        ratios = span([s if s >= 1 else 1 / s for s in speed])
        ours = f" Our TGACO is {ratios}× {word} than the paper's;"
    why = (
        "The paper ran on a Core i5 (2.40 GHz) under Windows 10, most likely MATLAB; we run "
        "compiled JAX (XLA on CPU) for the colonies, timed after compilation, and pure-Python "
        "A* and optimum, on CPU cores shared with other jobs (the load average is in the header "
        f"and in compare.json).{ours} the ratios between TGACO and ACO are the comparable part:"
    )
    return _item("Running times are not comparable in absolute terms.", lines, why)


BEST_LINE = (
    "  - {map}: our best TGACO run (by f): {distance:.2f} long, {angle:.0f}°, {turns} changes; "
    "the paper: {p[distance]}, {p[angle]:.0f}°, {p[turns]}."
)


def _seed_counts(c: Maps) -> str:
    """How many seeds each colony row ran, the usual count first, then the exceptions."""
    counts = {
        (m, name): r["summary"]["n_runs"]
        for m in c.maps
        for name, r in c.by[m][1]["rows"].items()
        if r["algorithm"] in COLONIES
    }
    if not counts:
        return "the seeds of each row"
    usual = max(set(counts.values()), key=list(counts.values()).count)
    other = [f"{n} for {c.label(m, name)} at {m}" for (m, name), n in counts.items() if n != usual]
    return f"{usual} seeds" + (f" ({', '.join(other)})" if other else "")


def item_best_runs(c: Maps) -> list[str]:
    """Our means and best runs against the paper's single figures."""
    pairs = [(m, c.best_run(m, "tgaco"), c.paper(m, "tgaco")) for m in c.maps]
    pairs = [(m, b, p) for m, b, p in pairs if b and p]
    if not pairs:
        return []
    lines = [fill(BEST_LINE, b, map=m, p=p) for m, b, p in pairs]
    more = [m for m, b, p in pairs if b["turns"] > p["turns"]]
    why = (
        "The paper does not say whether Tables 3–5 report one run, the best of several, or a "
        f"mean (Table 1 uses means of 10 runs). We report means ± std over {_seed_counts(c)}"
        + (
            f"; even our best runs turn more often than the paper's on {', '.join(more)}:"
            if more
            else ":"
        )
    )
    return _item("Means or best runs?", lines, why)


UNCHANGED_ITEMS = (
    "**The maps are not the paper's.** The paper publishes no map; paper-20, paper-30 and "
    "paper-100 are the project's stand-ins, built like its Figures 7–9 from a documented "
    "generator and fixed seeds (DESIGN §6). Absolute lengths, angles and turns differ from "
    "Tables 3–5 for every planner, A* included; only the relations between planners on the "
    "same map carry over.",
    "**Unstated settings.** The paper gives no turn or pitch limit (we use 90° and none), no "
    "corner rule (we use strict), no Q or τ0 (we use 10 and 1), no step budget (we use "
    "4·(X+Y+Z)) and no early/late split of Eq. (11) (we use the first third); our choices are "
    "in the configs and DESIGN §2–3. It also does not say which heuristic its ACO used "
    "(items 1–2).",
)


def render_disagreements(exps: list[dict], results: list[dict]) -> list[str]:
    """'Where we disagree with the paper, and why', with our numbers filled in.

    The items keep their numbers (an item with nothing to report is left out, the others
    are not renumbered): 8 refers to 1–2.
    """
    c = Maps(exps, results)
    lam1, lam2 = float(exps[0]["score"]["lambda1"]), float(exps[0]["score"]["lambda2"])
    tgaco = next((c.row(m, "tgaco") for m in c.maps if c.row(m, "tgaco")), None) or {}
    lam_tgaco = tgaco.get("own_lambda", [lam1, lam2])
    items = [
        item_aco(c, lam_tgaco[1]),
        item_aco_step(c),
        item_astar(c),
        item_optimum(c, lam1, lam2),
        item_times(c),
        item_best_runs(c),
        *([text] for text in UNCHANGED_ITEMS),
    ]
    L = ["## Where we disagree with the paper, and why", ""]
    for i, item in enumerate(items, 1):
        if item:
            L += [f"{i}. {item[0]}", *item[1:]]
    return [*L, ""]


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


SETUP = """\
## Setup

- Every planner runs through `tgaco_jax.plan` with the map's own start and goal (opposite \
corners) and the corner rule `{rule}`. Limits for every planner: max turn {max_turn:g}° (Eq. 2), \
max pitch {max_pitch:g}° (Eq. 3), L_max {l_max:g} (Eq. 4).
- **TGACO**: node pheromone (Eq. 10–11), target guidance (Eqs. 8–9), anti-deadlock, α = 1, \
β = 9, ρ = 0.2, μ1 = 0.02, μ2 = 0.98, λ1 = 0.8, λ2 = 0.2.
- **TGACO-plus** (the project's own, `--algorithm tgaco-plus`): faithful TGACO with the same \
parameters plus two switches of the shared engine — a *straightness* reward (weight 8 added to \
the log-weight of the move that continues the previous one, so the walk itself prefers flying \
straight, which the angle term of f rewards) and a *geodesic pull* (log-weight −w·(D_j − D_i) \
with D the exact shortest-path length to the goal, computed once per map, which leads the ants \
around walls; w = 12·(D(start)/octile − 1), so there is almost no pull where the obstacles \
hardly bend the way and a strong one through a maze). Two more switches exist (edge pheromone, \
path post-optimisation) but did not pay for their time in `experiments/results/ablation.md`, \
which measures each switch alone.
- **ACO (goal heuristic)**: the `aco` preset — edge pheromone, Ant System deposit Q/L_k by \
every successful ant (Eq. 7), no anti-deadlock (a stuck ant fails), tabu list, objective = \
length; heuristic η_j = 1/d(j, goal) (Euclidean); α = 1, β = 9, ρ = 0.2.
- **ACO (step heuristic, Eq. 5)**: the same with η_ij = 1/d_ij, Eq. (5) literally.
- Colonies: 50 ants × 50 iterations, seeds 0..n−1 (n in each row's label); Q = 10, τ0 = 1 \
(project defaults). **A***: exact shortest path. **Optimal f**: the exact optimum of Eq. (1) \
with λ1 = 0.8, λ2 = 0.2 under the same limits (DESIGN §4).
- Columns: mean ± sample std over the runs that found a path (std omitted when 0 or one run). \
Objective = f = 0.8·Σl + 0.2·Σθ recomputed from every row's path, whatever the planner \
optimised. Running Time = `runtime_s` (planning only, after compilation; all runs); Compile = \
`compile_s` of the first seed (plan() caches the compiled program). Success rate = runs that \
found a path, and the share of all ants that reached the goal. Gap to optimum = mean f / f* − 1.
- Figures: the best run of each planner (by its own objective) in 3D, like the paper's Figures \
7–9; convergence: each run's best-so-far objective divided by the exact optimum of the \
objective that colony optimises (TGACO: f; ACO: the length), mean ± std over the runs that \
have found a path by that iteration (so a curve starts, or jumps, when a run finds its first \
path); success: the share of ants per iteration that reached the goal, mean ± std over the runs.
- ¹ The paper reports no objective values; its f is computed here from its distance and angle \
columns, on its own (unpublished) map.
"""
HEADER = (
    "# TGACO vs classic ACO vs A* vs the exact optimum (paper Tables 3–5, Figures 7–9)\n\n"
    "Made by: `{command}`\n\n"
    "Code: commit `{git}`; {date}; {env[platform]}, {env[cpu_count]} CPUs (load average "
    "{load}), jax {env[jax]}, devices {devices}. Total wall time {wall_s:.0f} s. Every number "
    "comes from `compare.json` beside this file.\n"
)
RENDERED = (
    "Text, tables and figures re-rendered from that `compare.json` (no planner re-run) by "
    "`{command}` at commit `{git}`, {date}.\n"
)
MERGED = (
    "Rows {rows} (re-)run and merged into `compare.json` by `{command}` at commit `{git}`, "
    "{date} (load average {load:.1f}); every other row is as first measured.\n"
)
QUICK_NOTE = (
    "**Quick mode**: {n_ants} ants × {n_iters} iterations, at most {seeds} seeds; a smoke "
    "test, not a result.\n"
)


def render_header(meta: dict[str, Any], e0: dict) -> list[str]:
    """The title, the provenance of the numbers and the setup."""
    env = meta["env"]
    head = {"git": "?", "load": "?", "wall_s": 0, **meta}
    L = [fill(HEADER, head, devices=", ".join(env.get("devices", [])))]
    if meta.get("rendered"):
        L.append(fill(RENDERED, meta["rendered"]))
    for m in meta.get("merged", []):
        L.append(fill(MERGED, m, rows=", ".join(m["rows"]), load=m["load_at_start"][0]))
    if meta.get("quick"):
        L.append(fill(QUICK_NOTE, QUICK))
    lim = e0.get("limits", {})
    L.append(
        fill(
            SETUP,
            rule=e0.get("rule", "strict"),
            max_turn=lim.get("max_turn_deg", 90),
            max_pitch=lim.get("max_pitch_deg", 90),
            l_max=lim.get("l_max", math.inf),
        )
    )
    return L


def render_map(exp: dict, res: dict, fig_rel: str) -> list[str]:
    """One map's section: the table, the notes, the improvements, the own objectives, figures."""
    n = load_map(exp["map"]).occupancy.shape[0]
    L = [
        f"## {exp.get('title', exp['map'])} — map `{exp['map']}` "
        f"(paper {exp.get('paper_table', '')}, {exp.get('paper_figure', '')})",
        "",
        f"Config: `{exp['_file']}`.",
        "",
        *render_table(exp, res),
        "",
    ]
    notes = [f"- {r['label']}: {r['note']}" for r in res["rows"].values() if r["note"]]
    notes += [f"- Not run: {k} — {v}" for k, v in exp.get("skipped", {}).items()]
    if notes:
        L += notes + [""]
    imp = render_improvements(exp, res)
    if imp:
        L += [
            "Improvements of TGACO, `(X − TGACO) / X`, recomputed from the means above; the "
            "paper's quoted figures and the same formula applied to the paper's table (a "
            "negative value: TGACO is worse):",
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
    return L + [
        f"![best paths on {exp['map']}]({fig_rel}/compare_paths_{n}.png)",
        "",
        *(f"{line}\n" for line in coinciding_paths(res)),
        f"![convergence on {exp['map']}]({fig_rel}/compare_convergence_{n}.png)",
        "",
        f"![ant success on {exp['map']}]({fig_rel}/compare_success_{n}.png)",
        "",
    ]


def render_markdown(
    exps: list[dict], results: list[dict], meta: dict[str, Any], fig_rel: str
) -> str:
    """The whole ``compare.md``."""
    L = render_header(meta, exps[0])
    unit = meta.get("angle_unit", "deg")
    L += [
        f"**θ in f is weighed in {'radians' if unit == 'rad' else 'degrees'}** "
        f'(`angle_unit = "{unit}"`; the paper does not say which). '
        + (
            "Every λ2 below is per degree: λ2 = 0.2 per radian is 0.2·π/180 = 0.00349 per "
            "degree, the same f. The degree run is `experiments/results/compare.md`."
            if unit == "rad"
            else "The radian run is `experiments/results/rad/compare.md`."
        ),
        "",
    ]
    for exp, res in zip(exps, results, strict=True):
        L += render_map(exp, res, fig_rel)
    L += render_disagreements(exps, results)
    return "\n".join(L).rstrip() + "\n"


# --------------------------------------------------------------------------- main


def _git(*args: str) -> str:
    """The output of ``git -C ROOT *args``."""
    cmd = ["git", "-C", str(ROOT), *args]
    return subprocess.run(
        cmd, capture_output=True, text=True, timeout=10, check=True
    ).stdout.strip()


def _git_commit() -> str:
    """The short commit hash, with " + uncommitted changes" when tracked files differ."""
    try:
        dirty = _git("status", "--porcelain", "--untracked-files=no")
        return _git("rev-parse", "--short", "HEAD") + (" + uncommitted changes" if dirty else "")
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
    doc = {"meta": meta, "configs": exps, "results": results}  # the environment is in meta
    write_results_json(out / "compare.json", doc, env_key=None, keep_inf=True)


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

    def back(v: Any) -> Any:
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


def _log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def _stamp(argv: list[str] | None) -> dict[str, Any]:
    """The command, date and commit of this call."""
    return {
        "command": command_line("compare.py", argv),
        "date": time.strftime("%Y-%m-%d %H:%M:%S %Z"),
        "git": _git_commit(),
    }


def _load_avg() -> list[float]:
    return [round(x, 2) for x in os.getloadavg()]


def merge_rows(args: argparse.Namespace, argv: list[str] | None, out: Path) -> None:
    """``--rows``: run only these rows and merge them into ``OUT/compare.json``."""
    wanted = set(args.rows.split(","))
    _, results, meta = _restore(json.loads((out / "compare.json").read_text()))
    exps = [load_experiment(f) for f in args.configs or DEFAULT_CONFIGS]
    stamp = {**_stamp(argv), "rows": sorted(wanted), "load_at_start": _load_avg()}
    meta.setdefault("merged", []).append(stamp)
    for exp, res in zip(exps, results, strict=True):
        new = {n: r for n, r in exp["rows"].items() if n in wanted}
        part = run_experiment({**exp, "rows": new}, False, _log)
        # the config's row order
        res["rows"] = {n: part["rows"][n] if n in new else res["rows"][n] for n in exp["rows"]}
    finish(exps, results, meta, out)


def in_radians(exp: dict) -> dict:
    """The experiment with θ weighed in radians: every λ2 (the score's, each row's) becomes
    λ2·π/180 per degree — exactly f with ``angle_unit = "rad"`` (the planners weigh degrees
    with ``Problem.lambda2_per_deg``, the same number), so every text below that says "per
    degree" stays true."""
    out = {**exp, "score": dict(exp["score"]), "rows": {}}
    k = math.pi / 180.0
    out["score"]["lambda2"] = float(exp["score"]["lambda2"]) * k
    out["score"]["angle_unit"] = "rad"
    for name, row in exp["rows"].items():
        r = {**row, "params": dict(row.get("params", {}))}
        if r["algorithm"] in COLONIES or r["algorithm"] == "optimal":
            # a colony without its own λ2 optimises its preset's (TGACO 0.2, ACO 0: length)
            lam2 = float(r["params"].get("lambda2", 0.0 if r["algorithm"] == "aco" else 0.2))
            r["params"]["lambda2"] = lam2 * k
        out["rows"][name] = r
    out["name"] = f"{exp['name']}_rad"
    return out


def run_all(args: argparse.Namespace, argv: list[str] | None, out: Path) -> None:
    """Every row of every config, then both output files and the figures."""
    files = args.configs or (QUICK["configs"] if args.quick else DEFAULT_CONFIGS)
    exps = [load_experiment(f) for f in files]
    if args.angle_unit == "rad":
        exps = [in_radians(e) for e in exps]
    meta: dict[str, Any] = {
        **_stamp(argv),
        "angle_unit": args.angle_unit,
        "quick": bool(args.quick),
        "env": environment(),
        "load_at_start": _load_avg(),
    }
    t0 = time.perf_counter()
    results = []
    for exp in exps:
        _log(f"{exp['name']}: map {exp['map']}")
        results.append(run_experiment(exp, args.quick, _log))
    meta["wall_s"] = time.perf_counter() - t0
    meta["load_at_end"] = _load_avg()
    meta["load"] = (
        f"{meta['load_at_start'][0]:.1f} at the start, {meta['load_at_end'][0]:.1f} at the end"
    )
    finish(exps, results, meta, out)
    _log(f"wrote {out / 'compare.md'}, {out / 'compare.json'} and figures in {out / 'figures'}")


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
        "--angle-unit",
        choices=("deg", "rad"),
        default="deg",
        help="the unit of θ that λ2 weighs in f (the paper does not say): rad runs every row "
        "with λ2·π/180 per degree, the same f as angle_unit = 'rad' (use another --out)",
    )
    ap.add_argument(
        "--render-only",
        action="store_true",
        help="re-render compare.md and the figures from OUT/compare.json without running",
    )
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.render_only:
        exps, results, meta = _restore(json.loads((out / "compare.json").read_text()))
        meta["rendered"] = _stamp(argv)
        finish(exps, results, meta, out)
    elif args.rows:
        merge_rows(args, argv, out)
    else:
        run_all(args, argv, out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
