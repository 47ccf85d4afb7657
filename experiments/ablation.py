"""Issue 8 ablation: every TGACO-plus switch alone, all together and the preset, against the optimum.

Usage (from the repository root)::

    python experiments/ablation.py                 # the full run, into experiments/results
    python experiments/ablation.py --quick         # tiny settings, into a temporary folder
    python experiments/ablation.py --out DIR --seeds 3

The variants, maps, seeds, colony size, objective and targets come from
``configs/ablation.toml`` (the script is data-driven; ``--config`` reads another file).
Every colony run goes through the public API, ``tgaco_jax.plan(map, algorithm=...,
params={...}, config={...}, seed=s)``, the way a user would call it; the exact optimum of
Eq. (1) (``algorithm="optimal"``) and A* (``algorithm="astar"``, the distance reference)
are deterministic and computed once per map. For each map it writes into ``--out``:

* ``ablation.md``: the command, the environment, the variants, one table per map (mean ± std
  over the seeds of best f, distance, total angle, turns; success rate; steady time and
  compile time; f / optimum, distance / A*, time / faithful TGACO) and the issue's targets,
  each met or missed by how much, with the decomposition of every f gap;
* ``ablation.json``: every run (metrics, path, best-so-far history), the references, the
  summaries, the targets, the configuration and the environment;
* ``figures/ablation_ratios.png``: f / optimum, distance / A* and time / faithful TGACO per
  variant per map (bars: mean; whiskers: ± std).

Runs are ordered seed-major (all variants of seed 0, then of seed 1, ...), so that load
changes on a shared machine hit every variant alike. ``runtime_s`` is the steady planning
time (after compilation); ``compile_s`` the first call's compilation (0 when a program of
the same map shape and static config was already compiled in this process). ``plan``
computes the geodesic field of the map outside ``runtime_s`` (and again on every call); its
cost is measured here once per map and reported beside the times.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))  # experiments/_report.py
from _report import (  # noqa: E402
    above_below,
    command_line,
    env_line,
    fill,
    md_table,
    mean_std,
    num,
    pm,
    write_results_json,
)

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_CONFIG = ROOT / "configs" / "ablation.toml"
DEFAULT_OUT = ROOT / "experiments" / "results"
FIGURE = "ablation_ratios.png"
#: One bar colour a variant, in the config's order.
COLORS = (
    "#7f7f7f",
    "#1f77b4",
    "#aec7e8",
    "#ff7f0e",
    "#9467bd",
    "#8c564b",
    "#e377c2",
    "#17becf",
    "#9edae5",
    "#bcbd22",
    "#dbdb8d",
    "#c49c94",
)


# ---------------------------------------------------------------- configuration


def load_spec(path: Path, *, quick: bool, seeds: int | None) -> dict[str, Any]:
    """The ablation spec: ``[run]`` (or ``[quick]``), objective, targets, variants, references."""
    from tgaco_jax.params import load_toml

    doc = load_toml(path)
    for key in ("run", "objective", "targets", "variant", "reference"):
        if key not in doc:
            raise ValueError(f"{path}: missing [{key}]")
    run = dict(doc["run"])
    if quick:
        run.update(doc.get("quick", {}))
    if seeds is not None:
        if seeds < 1:
            raise ValueError(f"--seeds must be >= 1, got {seeds}")
        run["seeds"] = seeds
    names = [v["name"] for v in doc["variant"]]
    if len(set(names)) != len(names):
        raise ValueError(f"{path}: variant names must be unique, got {names}")
    for v in doc["variant"]:
        for k in ("name", "label", "algorithm"):
            if k not in v:
                raise ValueError(f"{path}: variant {v.get('name', '?')!r} has no {k!r}")
    t = doc["targets"]
    for k in ("variant", "time_baseline"):
        if t[k] not in names:
            raise ValueError(f"{path}: targets.{k} = {t[k]!r} is not a variant")
    refs = {r["name"]: r for r in doc["reference"]}
    if set(refs) != {"optimal", "astar"}:
        raise ValueError(f"{path}: [[reference]] must be exactly 'optimal' and 'astar'")
    return {
        "name": doc.get("name", "ablation"),
        "description": doc.get("description", ""),
        "maps": list(run["maps"]),
        "seeds": int(run["seeds"]),
        "n_ants": int(run["n_ants"]),
        "n_iters": int(run["n_iters"]),
        "objective": dict(doc["objective"]),
        "targets": dict(t),
        "variants": [
            {
                "name": v["name"],
                "label": v["label"],
                "algorithm": v["algorithm"],
                "params": dict(v.get("params", {})),
                "config": dict(v.get("config", {})),
            }
            for v in doc["variant"]
        ],
        "references": [refs["optimal"], refs["astar"]],
        "file": str(path),
    }


# ---------------------------------------------------------------- running


def _record(res: Any, objective: dict[str, Any], *, wall_s: float) -> dict[str, Any]:
    """The figures of one :class:`PlanResult` (inf/NaN become None in the JSON).

    ``objective`` is Eq. (1) recomputed from the path with the exact weights of
    ``[objective]`` (``tgaco_jax.path_metrics``), the way every planner scores; the planner's
    own ``res.objective`` is kept as ``objective_reported`` (they agree: ``plan`` scores a
    colony's path with the caller's exact weights, not float32-rounded ones).
    """
    from tgaco_jax import path_metrics

    f = (
        path_metrics(res.path, objective["lambda1"], objective["lambda2"]).objective
        if res.success
        else math.inf
    )
    return {
        "success": bool(res.success),
        "objective": float(f),
        "objective_reported": float(res.objective),
        "distance": float(res.distance),
        "total_angle_deg": float(res.total_angle_deg),
        "turns": int(res.turns),
        "runtime_s": float(res.runtime_s),
        "compile_s": float(res.compile_s),
        "wall_s": float(wall_s),
        "path": np.asarray(res.path).tolist(),
        "message": res.message,
    }


def geodesic_field_seconds(map_name: str, rule: str = "strict") -> float:
    """The steady time of the geodesic field of a map (what ``plan`` adds for ``geo_field``)."""
    import jax

    from tgaco_jax.api import prepare_world
    from tgaco_jax.engine.geodesic import geodesic_field

    _, world = prepare_world(map_name, rule=rule)
    jax.block_until_ready(geodesic_field(world.legal, world.goal))  # compile
    t0 = time.perf_counter()
    jax.block_until_ready(geodesic_field(world.legal, world.goal))
    return time.perf_counter() - t0


def run_references(map_name: str, spec: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """The exact optimum of Eq. (1) and A* on one map (deterministic: once per map)."""
    from tgaco_jax import plan

    out = {}
    for ref in spec["references"]:
        t0 = time.perf_counter()
        res = plan(map_name, algorithm=ref["algorithm"], params=dict(spec["objective"]))
        out[ref["name"]] = _record(res, spec["objective"], wall_s=time.perf_counter() - t0)
        if not res.success:
            raise RuntimeError(f"{ref['algorithm']} found no path on {map_name}: {res.message}")
    return out


def run_variant(
    map_name: str, variant: dict[str, Any], seed: int, spec: dict[str, Any]
) -> dict[str, Any]:
    """One colony run through the public API, as a user would call it."""
    from tgaco_jax import plan

    params = dict(spec["objective"])
    params.update(variant["params"])
    config = dict(variant["config"])
    config.update(n_ants=spec["n_ants"], n_iters=spec["n_iters"])
    t0 = time.perf_counter()
    res = plan(map_name, algorithm=variant["algorithm"], params=params, config=config, seed=seed)
    rec = _record(res, spec["objective"], wall_s=time.perf_counter() - t0)
    best = np.asarray(res.history["best_objective"], np.float64)
    rec["best_objective_history"] = [float(x) for x in best]
    # the first iteration whose best-so-far is already the final best (None: no success)
    rec["best_found_iter"] = int(np.argmax(best <= best[-1])) if res.success else None
    rec["success_rate_history"] = [
        float(x) for x in np.asarray(res.history["success_rate"], np.float64)
    ]
    return rec


def run_all(spec: dict[str, Any], *, progress: bool = True) -> dict[str, Any]:
    """Every map: the references, the geodesic field time, then every variant × seed."""
    maps: dict[str, Any] = {}
    for m in spec["maps"]:
        t_map = time.perf_counter()
        refs = run_references(m, spec)
        geo_s = geodesic_field_seconds(m)
        runs: dict[str, list[dict[str, Any]]] = {v["name"]: [] for v in spec["variants"]}
        for seed in range(spec["seeds"]):
            for v in spec["variants"]:
                rec = run_variant(m, v, seed, spec)
                rec["seed"] = seed
                runs[v["name"]].append(rec)
                if progress:
                    f = rec["objective"]
                    print(
                        f"{m:9s} seed {seed:2d} {v['name']:14s} "
                        f"{'ok  ' if rec['success'] else 'FAIL'} f {f:8.2f} "
                        f"run {rec['runtime_s']:6.3f} s compile {rec['compile_s']:5.2f} s",
                        flush=True,
                    )
        maps[m] = {
            "references": refs,
            "geodesic_field_s": geo_s,
            "runs": runs,
            "elapsed_s": time.perf_counter() - t_map,
        }
        if progress:
            print(f"{m}: done in {maps[m]['elapsed_s']:.0f} s", flush=True)
    return maps


# ---------------------------------------------------------------- summaries


def summarize(maps: dict[str, Any], spec: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """Per map and variant: mean ± std of every figure and the three ratios."""
    base = spec["targets"]["time_baseline"]
    out: dict[str, dict[str, Any]] = {}
    for m, d in maps.items():
        opt, ast = d["references"]["optimal"], d["references"]["astar"]
        t_base = mean_std(r["runtime_s"] for r in d["runs"][base])[0]
        out[m] = {}
        for name, runs in d["runs"].items():
            ok = [r for r in runs if r["success"]]
            s: dict[str, Any] = {"n_runs": len(runs), "n_success": len(ok)}
            s["success_rate"] = len(ok) / len(runs)
            for key in ("objective", "distance", "total_angle_deg", "turns"):
                s[key] = mean_std(r[key] for r in ok)
            s["runtime_s"] = mean_std(r["runtime_s"] for r in runs)
            s["runtime_median_s"] = float(np.median([r["runtime_s"] for r in runs]))
            s["wall_s"] = mean_std(r["wall_s"] for r in runs)
            s["compile_s"] = max(r["compile_s"] for r in runs)
            s["f_ratio"] = s["objective"][0] / opt["objective"] if ok else math.nan
            s["f_ratio_std"] = s["objective"][1] / opt["objective"] if ok else math.nan
            s["f_ratio_max"] = (
                max(r["objective"] for r in ok) / opt["objective"] if ok else math.nan
            )
            s["distance_ratio"] = s["distance"][0] / ast["distance"] if ok else math.nan
            s["distance_ratio_std"] = s["distance"][1] / ast["distance"] if ok else math.nan
            s["distance_ratio_max"] = (
                max(r["distance"] for r in ok) / ast["distance"] if ok else math.nan
            )
            s["time_ratio"] = s["runtime_s"][0] / t_base
            s["time_ratio_std"] = s["runtime_s"][1] / t_base
            s["optimal_hits"] = sum(r["objective"] <= opt["objective"] + 1e-6 for r in ok)
            s["best_found_iter"] = mean_std(r["best_found_iter"] for r in ok)
            s["distinct_paths"] = len({json.dumps(r["path"]) for r in ok})
            out[m][name] = s
    return out


def evaluate_targets(
    maps: dict[str, Any], summary: dict[str, dict[str, Any]], spec: dict[str, Any]
) -> list[dict[str, Any]]:
    """The issue's targets (a), (b), (c) on the target variant: met, and by how much."""
    t = spec["targets"]
    v = t["variant"]
    out = []
    for key, maps_key, what in (
        ("a", "f_ratio", f"mean best f <= {t['f_ratio_max']:g} x optimum (every run succeeding)"),
        (
            "b",
            "distance_ratio",
            f"every run succeeds with distance <= {t['distance_ratio_max']:g} x A*",
        ),
    ):
        limit = float(t[f"{maps_key}_max"])
        for m in (m for m in t[f"{maps_key}_maps"] if m in summary):
            s = summary[m][v]
            # (a) the mean of f / optimum, (b) the worst distance / A*; inf where a run failed
            value = s["f_ratio" if key == "a" else "distance_ratio_max"]
            value = value if s["success_rate"] == 1.0 else math.inf
            rec = {"target": key, "map": m, "what": what, "value": value}
            if key == "b":
                rec.update(mean=s["distance_ratio"], success_rate=s["success_rate"])
            rec.update(limit=limit, met=bool(value <= limit), miss=max(0.0, value - limit))
            out.append(rec)
    for m in summary:
        s = summary[m][v]
        geo = maps[m]["geodesic_field_s"]
        base = summary[m][t["time_baseline"]]["runtime_s"][0]
        out.append(
            {
                "target": "c",
                "map": m,
                "what": f"mean steady time <= {t['time_ratio_max']:g} x {t['time_baseline']}",
                "value": s["time_ratio"],
                "with_field": (s["runtime_s"][0] + geo) / base,
                "limit": float(t["time_ratio_max"]),
                "met": bool(s["time_ratio"] <= t["time_ratio_max"]),
                "miss": max(0.0, s["time_ratio"] - t["time_ratio_max"]),
            }
        )
    return out


# ---------------------------------------------------------------- markdown


def _switch_text(v: dict[str, Any]) -> str:
    bits = [f"`{k} = {json.dumps(x)}`" for k, x in {**v["params"], **v["config"]}.items()]
    return ", ".join(bits) if bits else "defaults"


MAP_HEAD = (
    "### {m}\n\n"
    "Exact optimum: f = {opt[objective]:.3f} (distance {opt[distance]:.2f}, angle "
    "{opt[total_angle_deg]:.0f}°, {opt[turns]} turns; {opt[runtime_s]:.2f} s). A*: distance "
    "{ast[distance]:.3f} (f = {ast[objective]:.2f}, {ast[turns]} turns; {ast[runtime_s]:.3f} s). "
    "Geodesic field (geo_field, outside runtime_s): {field_ms:.1f} ms.\n"
)
MAP_COLUMNS = (
    *("variant", "best f", "distance", "total angle (°)", "turns", "success", "steady s"),
    *("compile s", "f / opt", "dist / A*", "time / tgaco", "at opt", "found at it."),
)


def map_table(m: str, d: dict[str, Any], summ: dict[str, Any], spec: dict[str, Any]) -> str:
    """One map: the references, then a row a variant and a row a reference."""
    opt, ast = d["references"]["optimal"], d["references"]["astar"]
    rows = []
    for v in spec["variants"]:
        s = summ[v["name"]]
        name = f"**{v['name']}**" if v["name"] == spec["targets"]["variant"] else v["name"]
        rows.append(
            (name, pm(s["objective"]), pm(s["distance"]), pm(s["total_angle_deg"], 0))
            + (pm(s["turns"], 1), f"{100 * s['success_rate']:.0f} %", pm(s["runtime_s"], 3))
            + (f"{s['compile_s']:.1f}", num(s["f_ratio"]), num(s["distance_ratio"]))
            + (num(s["time_ratio"], 2), f"{s['optimal_hits']}/{s['n_runs']}")
            + (pm(s["best_found_iter"], 1),)
        )
    for ref, r in (("optimal", opt), ("astar", ast)):
        rows.append(
            (ref, f"{r['objective']:.2f}", f"{r['distance']:.2f}", f"{r['total_angle_deg']:.0f}")
            + (r["turns"], "100 %", f"{r['runtime_s']:.3f}", 0)
            + (f"{r['objective'] / opt['objective']:.3f}", f"{r['distance'] / ast['distance']:.3f}")
            + ("", "", "")
        )
    head = fill(MAP_HEAD, m=m, opt=opt, ast=ast, field_ms=1e3 * d["geodesic_field_s"])
    return "\n".join([head, *md_table(MAP_COLUMNS, rows, "l" + "r" * 12)])


def gap_text(
    m: str, summ: dict[str, Any], d: dict[str, Any], name: str, spec: dict[str, Any]
) -> str:
    """Where the f gap of a variant to the optimum comes from: λ1·Δdistance vs λ2·Δangle."""
    s, opt = summ[name], d["references"]["optimal"]
    if s["n_success"] == 0:
        return f"{name} on {m}: no successful run."
    lam1, lam2 = spec["objective"]["lambda1"], spec["objective"]["lambda2"]
    dd = s["distance"][0] - opt["distance"]
    da = s["total_angle_deg"][0] - opt["total_angle_deg"]
    return (
        f"{name} on {m}: f gap {s['objective'][0] - opt['objective']:+.2f} = "
        f"λ1·Δdistance {lam1 * dd:+.2f} (distance {s['distance'][0]:.2f} vs {opt['distance']:.2f}) "
        f"+ λ2·Δangle {lam2 * da:+.2f} (angle {s['total_angle_deg'][0]:.0f}° vs "
        f"{opt['total_angle_deg']:.0f}°, turns {s['turns'][0]:.1f} vs {opt['turns']})"
    )


def _target_row(t: dict[str, Any]) -> tuple[str, ...]:
    """One target: what it asks, what was measured, met or missed by how much."""
    val = num(t["value"], 3, missing="fails")
    if t["target"] == "b" and math.isfinite(t["value"]):
        val = f"worst {t['value']:.3f} (mean {t['mean']:.3f})"
    if t["target"] == "c":
        val = f"{t['value']:.2f} ({t['with_field']:.2f} with the field)"
    if t["met"]:
        verdict = "**met**"
    elif not math.isfinite(t["value"]):
        verdict = "**missed**: not every run succeeded"
    else:
        over = above_below(t["value"], t["limit"], 1)
        verdict = f"**missed** by {t['miss']:.3f} ({over} the limit)"
    return (f"({t['target']})", t["map"], t["what"], val, verdict)


def targets_text(targets: list[dict[str, Any]], spec: dict[str, Any]) -> list[str]:
    """The issue's targets, one row each."""
    v = spec["targets"]["variant"]
    header = ("target", "map", "requirement", "measured", "verdict")
    return [
        f"## Targets of issue 8 (variant `{v}`)",
        "",
        *md_table(header, [_target_row(t) for t in targets], "lllrl"),
    ]


def _get(summ: dict[str, Any], name: str) -> dict[str, Any] | None:
    return summ.get(name)


def _fr(s: dict[str, Any] | None) -> str:
    """``f / opt`` of a summary, or its success rate when some run failed."""
    if s is None:
        return "n/a"
    if s["success_rate"] < 1.0:
        return f"{100 * s['success_rate']:.0f} % success" + (
            f", f / opt {s['f_ratio']:.3f}" if s["n_success"] else ""
        )
    return f"f / opt {s['f_ratio']:.3f}"


def _weights(spec: dict[str, Any], name: str) -> dict[str, float]:
    """The dynamic parameters a variant runs with: its algorithm's preset, then its overrides."""
    from tgaco_jax.params import PAPER_DEFAULTS, preset

    v = next(v for v in spec["variants"] if v["name"] == name)
    w = dict(PAPER_DEFAULTS)
    w.update(preset(v["algorithm"])[1])
    w.update(v["params"])
    return w


def _why_a(t: dict[str, Any], doc: dict[str, Any]) -> list[str]:
    """Target (a) missed: where the f gap comes from, and what the other variants do there."""
    spec, summary = doc["spec"], doc["summary"]
    tv, m = spec["targets"]["variant"], t["map"]
    summ, d = summary[m], doc["maps"][m]
    s, opt, ast = summ[tv], d["references"]["optimal"], d["references"]["astar"]
    lines = [f"- **(a) missed on {m}**: {gap_text(m, summ, d, tv, spec)}."]
    if s["n_success"]:
        lam = spec["objective"]
        d_part = lam["lambda1"] * (s["distance"][0] - opt["distance"])
        a_part = lam["lambda2"] * (s["total_angle_deg"][0] - opt["total_angle_deg"])
        facts = {"tv": tv, "s": s, "opt": opt, "ast": ast, "d_part": d_part, "a_part": a_part}
        if a_part > d_part and s["distance"][0] < opt["distance"]:
            facts["farther"] = above_below(opt["distance"], ast["distance"], what="A*'s length")
            lines.append(fill(WHY_ANGLE, facts))
        else:
            lines.append(fill(WHY_PARTS, facts, opt_ratio=opt["distance"] / ast["distance"]))
        w_s = _weights(spec, tv)["straightness"]
        few = s["distinct_paths"] <= s["n_success"] // 2
        lines.append(
            fill(WHY_SEEDS, s, found=s["best_found_iter"][0])
            + (fill(WHY_FEW, w=w_s, e=math.exp(w_s)) if few else ".")
        )
    alone = [
        f"{n} {_fr(summ[n])} ({summ[n]['optimal_hits']}/{summ[n]['n_runs']} at the optimum)"
        for n in summ
        if n.startswith("+straightness")
    ]
    if alone:
        walls = [
            f"{n} on {w}: {_fr(summary[w][n])}"
            for w in spec["targets"]["distance_ratio_maps"]
            if w in summary
            for n in summary[w]
            if n.startswith("+straightness")
        ]
        lines.append(
            f"  The straightness reward alone: {'; '.join(alone)}; on the walls maps"
            + (f": {'; '.join(walls)}" if walls else " (not in this run)")
            + "."
        )
    trade = [n for n in summ if n.startswith(f"{tv} geodesic")]
    if trade:
        lines.append(_trade_text(trade, doc))
    return lines


WHY_ANGLE = (
    "  The gap is in the angle term: the optimum of f flies a path {farther} to make only "
    "{opt[turns]} turns, while {tv}'s paths are {s[distance_ratio]:.3f}× A* with "
    "{s[turns][0]:.1f} turns: the geodesic pull ranks moves by the remaining *shortest* "
    "distance and draws the ants towards a shorter route with more turns, which f does not prefer."
)
WHY_PARTS = (
    "  Distance part {d_part:+.2f}, angle part {a_part:+.2f}: {tv}'s paths are "
    "{s[distance_ratio]:.3f}× A* (the optimum's {opt_ratio:.3f}×)."
)
WHY_SEEDS = (
    "  {optimal_hits} of its {n_runs} runs found the optimum; the {n_runs} seeds ended on "
    "{distinct_paths} distinct paths (the final best first found at iteration {found:.1f} on "
    "average)"
)
WHY_FEW = (
    ": the straightness bonus (e^{w:g} ≈ {e:.0f} on the straight move) and the pull dominate "
    "the choice, so the seeds explore little and the pheromone does not move the colony off "
    "these few routes."
)


def _trade_text(trade: list[str], doc: dict[str, Any]) -> str:
    """The geodesic-weight variants: f / opt on every map against the worst distance / A*."""
    spec, summary = doc["spec"], doc["summary"]
    tv = spec["targets"]["variant"]
    parts = []
    for n in trade:
        per = [f"{w} {_fr(summary[w][n])}" for w in summary if n in summary[w]]
        per += [
            f"{w} worst dist / A* {summary[w][n]['distance_ratio_max']:.3f}"
            for w in spec["targets"]["distance_ratio_maps"]
            if w in summary and summary[w][n]["n_success"]
        ]
        parts.append(f"{n}: {', '.join(per)}")
    return (
        "  The geodesic weight trades one target for the other: "
        + "; ".join(parts)
        + f". The preset's weight ({tv}): "
        + ", ".join(f"{w} {_fr(summary[w][tv])}" for w in summary)
        + "."
    )


WHY_B = (
    "- **(b) missed on {map}**: success {rate:.0f} %, worst distance "
    "{s[distance_ratio_max]:.3f}× A* (mean {s[distance_ratio]:.3f}×)."
)
WHY_C = (
    "- **(c) {verdict} on {map}**: {tv} {s[runtime_s][0]:.3f} s vs {base} {b[runtime_s][0]:.3f} s "
    "steady ({t[value]:.2f}×; medians {s[runtime_median_s]:.3f} vs {b[runtime_median_s]:.3f} s); "
    "the geodesic field adds {field_ms:.0f} ms a call ({t[with_field]:.2f}×).{note}"
)
WHY_C_NOTE = (
    " Caveat: {base} succeeds in {rate:.0f} % of the runs on {map}; failing ants walk to the "
    "step budget, so its time is mostly that of failing walks."
)


def _why_bc(t: dict[str, Any], doc: dict[str, Any]) -> str:
    """Target (b) missed, or target (c) met or missed, in one line."""
    spec = doc["spec"]
    tv, base, m = spec["targets"]["variant"], spec["targets"]["time_baseline"], t["map"]
    s, b = doc["summary"][m][tv], doc["summary"][m][base]
    if t["target"] == "b":
        return fill(WHY_B, map=m, s=s, rate=100 * s["success_rate"])
    note = fill(WHY_C_NOTE, base=base, rate=100 * b["success_rate"], map=m)
    return fill(
        WHY_C,
        verdict="met" if t["met"] else f"missed by {t['miss']:.2f}",
        map=m,
        tv=tv,
        base=base,
        s=s,
        b=b,
        t=t,
        field_ms=1e3 * doc["maps"][m]["geodesic_field_s"],
        note=note if b["success_rate"] < 1.0 else "",
    )


def _all_vs_preset(doc: dict[str, Any]) -> str:
    """``all`` (every switch) against the preset: same paths, f and time."""
    spec, maps, summary = doc["spec"], doc["maps"], doc["summary"]
    tv = spec["targets"]["variant"]
    same, fr, tr = [], [], []
    for m in summary:
        ra, rp = maps[m]["runs"]["all"], maps[m]["runs"][tv]
        k = sum(a["path"] == p["path"] for a, p in zip(ra, rp, strict=True))
        same.append(f"{m} {k}/{len(ra)}")
        sa, sp = summary[m]["all"], summary[m][tv]
        fr.append(f"{m} {_fr(sa)} vs {_fr(sp)}")
        tr.append(f"{sa['runtime_s'][0] / sp['runtime_s'][0]:.2f}×")
    better = [
        m
        for m in summary
        if summary[m]["all"]["success_rate"] >= summary[m][tv]["success_rate"]
        and summary[m]["all"]["f_ratio"] < summary[m][tv]["f_ratio"] - 0.01
    ]
    return (
        f"- `all` vs `{tv}` (`all` = the preset's two weights plus edge pheromone and "
        f"postopt): the same final path for the same seed in {', '.join(same)} runs; "
        f"{'; '.join(fr)}; `all` takes {', '.join(tr)} the time of `{tv}`. "
        + (
            f"The two extra switches improve f by more than 0.01 on {', '.join(better)} only."
            if better
            else "The two extra switches never improve f by more than 0.01 on any map, "
            "so they do not pay for their time (the preset leaves them off)."
        )
    )


SWITCH_LINE = "- `{name}`: {across}; steady time {times} {base} ({maps})."


def discussion(doc: dict[str, Any]) -> list[str]:
    """Why each target is met or missed, and what each switch does: every number is computed."""
    spec, summary = doc["spec"], doc["summary"]
    base = spec["targets"]["time_baseline"]
    lines = ["## Why (every figure below is computed from the runs above)", ""]
    for t in doc["targets"]:
        if t["met"] and t["target"] != "c":
            continue
        lines += _why_a(t, doc) if t["target"] == "a" else [_why_bc(t, doc)]
    lines += ["", "What each switch does on its own and in the mix:", ""]
    for n in [v["name"] for v in spec["variants"]]:
        if n == base:
            continue
        lines.append(
            fill(
                SWITCH_LINE,
                name=n,
                across="; ".join(f"{m} {_fr(summary[m].get(n))}" for m in summary),
                times=", ".join(
                    f"{summary[m][n]['time_ratio']:.2f}×" for m in summary if n in summary[m]
                ),
                base=base,
                maps=", ".join(summary),
            )
        )
    if all("all" in summary[m] for m in summary):
        lines.append(_all_vs_preset(doc))
    lam = spec["objective"]
    return lines + [
        "",
        f"Scores: f is recomputed from each path with the exact weights (λ1 = "
        f"{lam['lambda1']:g}, λ2 = {lam['lambda2']:g}, float64), as "
        "`plan` scores every planner's path (the planner's own figure is kept as "
        "`objective_reported` in the JSON).",
    ]


def _presets_text(spec: dict[str, Any]) -> str:
    from tgaco_jax.params import ALGORITHM_PRESETS

    parts = []
    for alg in dict.fromkeys(v["algorithm"] for v in spec["variants"]):
        cfg, par = ALGORITHM_PRESETS[alg]
        bits = [f"{k} = {json.dumps(x)}" for k, x in {**par, **cfg}.items()]
        parts.append(f"`{alg}` {', '.join(bits) if bits else 'as is'}")
    return "; ".join(parts)


def markdown(doc: dict[str, Any]) -> str:
    spec, maps, summary = doc["spec"], doc["maps"], doc["summary"]
    cfg = Path(spec["file"])
    cfg_text = cfg.relative_to(ROOT) if cfg.is_relative_to(ROOT) else cfg
    lines = [
        "# TGACO-plus ablation (issue 8)",
        "",
        f"Command: `{doc['command']}` (config `{cfg_text}`), {doc['elapsed_s']:.0f} s in all.",
        "",
        env_line(doc["environment"]),
        "",
        f"Every colony: {spec['n_ants']} ants × {spec['n_iters']} iterations, seeds 0–{spec['seeds'] - 1}, "
        f"corner rule strict, Eq. (1) with λ1 = {spec['objective']['lambda1']:g}, "
        f"λ2 = {spec['objective']['lambda2']:g}, turns ≤ {spec['objective']['max_turn_deg']:g}°, "
        f"pitch ≤ {spec['objective']['max_pitch_deg']:g}°; the other parameters are each "
        f"algorithm's preset on the paper's defaults (`configs/tgaco.toml`): {_presets_text(spec)}. "
        'The exact optimum (`algorithm="optimal"`) and A* use the same objective and limits and '
        "run once per map.",
        "",
    ]
    if doc.get("quick"):
        lines += [
            "**Quick run** (`--quick`): tiny settings for the test suite; the numbers mean nothing.",
            "",
        ]
    lines += [
        "Variants (`tgaco_jax.plan(map, algorithm=..., params={...}, config={...}, seed=s)`):",
        "",
        *md_table(
            ("variant", "algorithm", "what", "overrides"),
            [
                (v["name"], f"`{v['algorithm']}`", v["label"], _switch_text(v))
                for v in spec["variants"]
            ],
        ),
    ]
    lines += [
        "",
        "Columns: mean ± sample std over the seeds; best f, distance, angle and turns over the "
        "successful runs only; steady s = `runtime_s` (planning after compilation, every run); "
        "compile s = the first call's compilation (0 = the program of this map shape and config "
        "was already compiled in this process, e.g. walls-20 after paper-20); f / opt = mean best f "
        "over the exact optimum; dist / A* = mean distance over the A* distance; time / tgaco = "
        "mean steady time over faithful TGACO's on the same map; at opt = runs whose best f is "
        "the exact optimum; found at it. = the iteration (from 0) at which the final best path "
        "was first found. The target variant is in bold.",
        "",
        "## Results per map",
        "",
    ]
    for m in maps:
        lines += [map_table(m, maps[m], summary[m], spec), ""]
    lines += targets_text(doc["targets"], spec)
    lines += [
        "",
        "Time (c): the ratio of mean `runtime_s`; in brackets the same ratio with the geodesic "
        "field added (`plan` recomputes the field on every call outside `runtime_s`).",
        "",
    ]
    lines += discussion(doc)
    lines += ["", f"Figure: `figures/{FIGURE}`.", ""]
    return "\n".join(lines)


# ---------------------------------------------------------------- figure


def plot_ratios(summary: dict[str, dict[str, Any]], spec: dict[str, Any], file: Path) -> Path:
    """Bars of f / optimum, distance / A* and time / faithful TGACO per variant per map.

    One panel per (ratio, map): a horizontal bar per variant (named on the left, the issue's
    target variant hatched), its mean with a ± std whisker and its value written beside it.
    A bar taller than the panel's range is cut at the edge, marked with an arrow and its
    value written inside; a variant that failed in some runs carries its success rate; one
    that never succeeded gets an ✕ and no bar. A local helper (matplotlib imported here, Agg
    canvas, no pyplot), laid out by matplotlib's constrained layout so no label is clipped.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    def num_or_nan(v: Any) -> float:
        return math.nan if v is None else float(v)

    maps = list(summary)
    variants = [v["name"] for v in spec["variants"]]
    t = spec["targets"]
    target = t["variant"]
    # (key, std key, label, target line, axis start, largest axis end: longer bars are cut)
    panels = (
        ("f_ratio", "f_ratio_std", "best f / exact optimum", t["f_ratio_max"], 0.9, 2.4),
        (
            "distance_ratio",
            "distance_ratio_std",
            "distance / A*",
            t["distance_ratio_max"],
            0.9,
            1.6,
        ),
        (
            "time_ratio",
            "time_ratio_std",
            f"steady time / {t.get('time_baseline', 'tgaco')}",
            t["time_ratio_max"],
            0.0,
            8.0,
        ),
    )
    n_v = len(variants)
    fig = Figure(
        figsize=(4.0 + 3.3 * len(maps), 1.2 + 0.27 * n_v * len(panels)),
        dpi=110,
        layout="constrained",
    )
    FigureCanvasAgg(fig)
    grid = fig.subplots(len(panels), len(maps), sharey=True, squeeze=False)
    y = np.arange(n_v)[::-1]  # the first variant on top
    for pi, (key, skey, xlabel, limit, lo, cap) in enumerate(panels):
        ends = [
            num_or_nan(summary[m][v][key]) + float(np.nan_to_num(num_or_nan(summary[m][v][skey])))
            for m in maps
            for v in variants
        ]
        top = max([e for e in ends if np.isfinite(e)], default=limit)
        hi = min(cap, 1.12 * max(top, limit))  # the same range in every map's panel
        span = hi - lo
        for mi, m in enumerate(maps):
            ax = grid[pi][mi]
            for vi, v in enumerate(variants):
                s = summary[m][v]
                val, err = num_or_nan(s[key]), num_or_nan(s[skey])
                rate = num_or_nan(s["success_rate"])
                yi = y[vi]
                if not np.isfinite(val):
                    ax.plot([lo + 0.04 * span], [yi], marker="x", color="#d62728", ms=7, mew=2)
                    ax.text(
                        lo + 0.09 * span,
                        yi,
                        "every run failed",
                        va="center",
                        fontsize=7,
                        color="#d62728",
                    )
                    continue
                err = float(np.nan_to_num(err))
                cut = val > hi
                ax.barh(
                    yi,
                    min(val, hi) - lo,
                    left=lo,
                    height=0.78,
                    xerr=None if cut else err,
                    capsize=2,
                    error_kw=dict(lw=0.8),
                    color=COLORS[vi % len(COLORS)],
                    hatch="//" if v == target else None,
                    edgecolor="black" if v == target else "none",
                    linewidth=0.6,
                )
                show_rate = rate < 1.0 and key != "time_ratio"
                text = f"{val:.2f}" + (f" ({100 * rate:.0f}% ok)" if show_rate else "")
                if cut:
                    ax.text(
                        hi - 0.01 * span,
                        yi,
                        f"{text} ▶",
                        ha="right",
                        va="center",
                        fontsize=7,
                        color="white",
                        fontweight="bold",
                    )
                else:
                    # beside the whisker; inside the bar, from its left end, if no room
                    right = min(val + err, hi) + 0.015 * span
                    inside = right + 0.012 * len(text) * span > hi
                    ax.text(
                        lo + 0.015 * span if inside else right,
                        yi,
                        text,
                        ha="left",
                        va="center",
                        fontsize=7,
                        color="white" if inside else "black",
                        fontweight="bold" if inside else "normal",
                    )
            ax.axvline(1.0, color="black", lw=0.8)
            ax.axvline(limit, color="#d62728", lw=0.9, ls="--")
            ax.set_xlim(lo, hi)
            ax.set_ylim(-0.6, n_v - 0.4)
            ax.grid(axis="x", alpha=0.3)
            ax.tick_params(axis="x", labelsize=8)
            ax.set_xlabel(xlabel, fontsize=9)
            if pi == 0:
                ax.set_title(m, fontsize=11)
            if mi == 0:
                ax.set_yticks(y, variants, fontsize=8.5)
            else:
                ax.tick_params(axis="y", left=False)
    fig.suptitle(
        f"TGACO-plus ablation: {spec['n_ants']} ants × {spec['n_iters']} iterations, "
        f"{spec['seeds']} seeds\nbars: mean, whiskers: ± std; ✕: every run failed; "
        f"red dashes: the issue's targets; ▶: the bar goes on beyond the panel; hatched: {target}",
        fontsize=10,
    )
    file.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(file)
    return file


# ---------------------------------------------------------------- main


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="tiny settings (the test suite)")
    ap.add_argument("--out", help="output folder (default experiments/results; --quick: a tmp dir)")
    ap.add_argument("--seeds", type=int, help="seeds per variant (default: the config's)")
    ap.add_argument("--config", default=str(DEFAULT_CONFIG), help="the ablation TOML")
    ap.add_argument(
        "--render",
        metavar="JSON",
        help="re-render ablation.md and the figure from an ablation.json (no runs); into --out "
        "or the JSON's folder",
    )
    ap.add_argument("--no-progress", action="store_true", help="no line per run")
    ap.add_argument(
        "--angle-unit",
        choices=("deg", "rad"),
        default="deg",
        help="the unit of θ that λ2 weighs (the paper does not say): rad scores and runs every "
        "planner with λ2·π/180 per degree — the same f as angle_unit = 'rad' — into "
        "experiments/results/rad by default",
    )
    args = ap.parse_args(argv)

    from tgaco_jax.provenance import environment, write_text_atomic

    if args.render:
        doc = json.loads(Path(args.render).read_text())
        doc["summary"] = summarize(doc["maps"], doc["spec"])
        doc["targets"] = evaluate_targets(doc["maps"], doc["summary"], doc["spec"])
        out = Path(args.out) if args.out else Path(args.render).parent
        write_text_atomic(out / "ablation.md", markdown(doc))
        plot_ratios(doc["summary"], doc["spec"], out / "figures" / FIGURE)
        print(f"rendered {out / 'ablation.md'}, {out / 'figures' / FIGURE}")
        return 0

    spec = load_spec(Path(args.config), quick=args.quick, seeds=args.seeds)
    if args.angle_unit == "rad":
        spec["objective"]["lambda2"] = float(spec["objective"]["lambda2"]) * math.pi / 180.0
        spec["angle_unit"] = "rad"
    if args.out:
        out = Path(args.out)
    elif args.quick:
        out = Path(tempfile.mkdtemp(prefix="ablation_quick_"))
    else:
        out = DEFAULT_OUT / ("rad" if args.angle_unit == "rad" else "")
    command = command_line("ablation.py", argv)

    t0 = time.perf_counter()
    maps = run_all(spec, progress=not args.no_progress)
    summary = summarize(maps, spec)
    targets = evaluate_targets(maps, summary, spec)
    doc = {
        "command": command,
        "quick": bool(args.quick),
        "environment": environment(),
        "spec": spec,
        "config_toml": Path(args.config).read_text(),
        "elapsed_s": time.perf_counter() - t0,
        "maps": maps,
        "summary": summary,
        "targets": targets,
    }
    md = markdown(doc)
    if spec.get("angle_unit") == "rad":
        head, _, rest = md.partition("\n")
        md = (
            f'{head}\n\n**θ weighed in radians** (`angle_unit = "rad"`): f = 0.8·Σl + '
            "0.2·Σθ[rad], i.e. λ2 = 0.2·π/180 = 0.00349 per degree below, for every planner and "
            "the optimum. The degree run is `experiments/results/ablation.md`.\n" + rest
        )
    write_text_atomic(out / "ablation.md", md)
    write_results_json(out / "ablation.json", doc, indent=1)
    plot_ratios(summary, spec, out / "figures" / FIGURE)
    print(f"wrote {out / 'ablation.md'}, {out / 'ablation.json'}, {out / 'figures' / FIGURE}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
