"""Reproduce the paper's Tables 1 and 2 (§4.1) with batched sweeps, as markdown, JSON and a figure.

Usage (from the repository root)::

    python experiments/paper_tables.py                      # the full sweeps, into experiments/results
    python experiments/paper_tables.py --quick              # tiny settings, into a temporary folder
    python experiments/paper_tables.py --out DIR --width 0  # another folder; vmap width (0 = all)

It runs ``configs/table1.toml`` (α, β and ρ varied one at a time around α = 1, β = 5, ρ = 0.5,
10 seeds each) and ``configs/table2.toml`` (the distance-only objective λ1 = 1, λ2 = 0
against the comprehensive one λ1 = 0.8, λ2 = 0.2, with α = 1, β = 9, ρ = 0.2) through
:func:`tgaco_jax.batch.sweep`, the public sweep API, and writes into ``--out``:

* ``table1.md``, ``table2.md``: the paper's tables with our mean ± std (over the seeds, of
  the successful runs) beside the paper's numbers, the timing, the number of compilations,
  the devices, the environment, the command, and a comparison of the trends;
* ``table1.json``, ``table2.json``: every run (metrics, path, history, parameters, seed),
  the sweep's config and the environment;
* ``figures/table1_params.png``: mean path length against α, β and ρ (± std band, every
  run as a dot) with the paper's values as a second line.

``--quick`` overrides the sweep files with 6 ants, 3 iterations and 2 seeds and writes into a
fresh temporary folder unless ``--out`` is given (the test suite runs it that way).

The paper's maps are not published; both tables run on the built-in map ``paper-20``
(DESIGN §6), so absolute lengths differ from the paper's. The A* shortest distance of the map
is reported for scale, and lengths are also given as a ratio to it.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import tempfile
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from tgaco_jax.api import plan
from tgaco_jax.batch import SweepResult, SweepSpec, load_sweep_config, sweep
from tgaco_jax.provenance import environment, write_text_atomic

sys.path.insert(0, str(Path(__file__).resolve().parent))  # experiments/_report.py
from _report import command_line, env_table, md_table, mean_std, pm, write_results_json  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
TABLE1_CONFIG = ROOT / "configs" / "table1.toml"
TABLE2_CONFIG = ROOT / "configs" / "table2.toml"

#: Paper Table 1: mean path length (10 runs) per parameter value, the others at α = 1, β = 5, ρ = 0.5.
PAPER_TABLE1: dict[str, dict[float, float]] = {
    "alpha": {1: 35.25, 2: 36.13, 3: 36.34, 4: 36.68, 5: 36.82},
    "beta": {1: 42.55, 3: 36.83, 5: 35.87, 7: 34.81, 9: 34.01},
    "rho": {0.2: 34.84, 0.4: 34.97, 0.5: 35.43, 0.6: 35.33, 0.8: 36.13},
}
#: The paper's reading of Table 1 (§4.1: "α is near 1, β is near 9, ρ is near 0.2").
PAPER_BEST = {"alpha": 1.0, "beta": 9.0, "rho": 0.2}
#: The trend the paper reports: +1 = a larger value gives longer paths, −1 = shorter.
PAPER_TREND = {"alpha": +1, "beta": -1, "rho": +1}
TREND_WORDS = {
    "alpha": "larger α is worse",
    "beta": "larger β is better",
    "rho": "small ρ is better",
}
SYMBOL = {"alpha": "α", "beta": "β", "rho": "ρ"}
#: Paper Table 2: total distance mean, total angle mean (deg), mean attitude changes.
PAPER_TABLE2 = {
    "optimal path distance": (33.81, 376.5, 12.0),
    "optimal path comprehensive": (33.85, 256.5, 8.0),
}
#: The A* distance of the paper's own 20³ map (Table 3), assuming it is the map of Tables 1-2.
PAPER_ASTAR_20 = 33.7

#: The Table 1 figure: our runs, the paper's.
OURS_COLOR, PAPER_COLOR = "#1f77b4", "#ff7f0e"

QUICK = {"n_ants": 6, "n_iters": 3, "seeds": [0, 1]}


# ---------------------------------------------------------------- running


def load_spec(path: Path, quick: bool) -> SweepSpec:
    """The sweep of a TOML file; with ``quick`` its tiny version (``QUICK``)."""
    spec = load_sweep_config(path)
    rel = path.relative_to(ROOT) if path.is_relative_to(ROOT) else path
    spec = dataclasses.replace(spec, meta={**spec.meta, "file": str(rel)})
    if quick:
        cfg = spec.config.replace(n_ants=QUICK["n_ants"], n_iters=QUICK["n_iters"])
        spec = dataclasses.replace(spec, config=cfg, seeds=list(QUICK["seeds"]))
    return spec


def run_sweep(spec: SweepSpec, width: int | None, progress: bool) -> tuple[SweepResult, int]:
    """Run a sweep with the public API; returns it and the number of traces it compiled."""
    res = sweep(spec.map, params_batch=spec, width=width, progress=progress)
    return res, res.traces


def astar_reference(map_name: str) -> dict[str, float]:
    """The A* shortest path of the map (26 moves, strict corners), for scale."""
    r = plan(map_name, algorithm="astar")
    return {
        "distance": float(r.distance),
        "total_angle_deg": float(r.total_angle_deg),
        "turns": int(r.turns),
    }


def optimum_reference(map_name: str, lambda1: float, lambda2: float) -> dict[str, float]:
    """The exact optimum of Eq. (1) with these weights (DESIGN §4), the ceiling of any colony."""
    r = plan(map_name, algorithm="optimal", params={"lambda1": lambda1, "lambda2": lambda2})
    return {
        "distance": float(r.distance),
        "total_angle_deg": float(r.total_angle_deg),
        "turns": int(r.turns),
        "objective": float(r.objective),
    }


# ---------------------------------------------------------------- statistics


def set_values(res: SweepResult, i: int, name: str) -> np.ndarray:
    """``float[n_ok]``: metric ``name`` of the successful runs of parameter set ``i``."""
    return np.array(
        [
            float(getattr(r, name))
            for r, k in zip(res.results, res.set_index, strict=True)
            if k == i and r.success
        ]
    )


def spearman(x: np.ndarray, y: np.ndarray) -> float:
    """Spearman's rank correlation of ``x`` and ``y`` (average ranks for ties); NaN if flat."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    if len(x) < 2:
        return math.nan

    def ranks(a: np.ndarray) -> np.ndarray:
        order = np.argsort(a, kind="stable")
        r = np.empty(len(a))
        r[order] = np.arange(len(a), dtype=float)
        for v in np.unique(a):  # ties share their mean rank
            r[a == v] = r[a == v].mean()
        return r

    rx, ry = ranks(x), ranks(y)
    if rx.std() == 0 or ry.std() == 0:
        return math.nan
    return float(np.corrcoef(rx, ry)[0, 1])


def diff_se(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """``mean(b) − mean(a)`` and its standard error (Welch)."""
    if len(a) == 0 or len(b) == 0:
        return math.nan, math.nan
    va = a.var(ddof=1) / len(a) if len(a) > 1 else 0.0
    vb = b.var(ddof=1) / len(b) if len(b) > 1 else 0.0
    return float(b.mean() - a.mean()), float(math.sqrt(va + vb))


def axes_of(res: SweepResult) -> dict[str, list[tuple[float, int]]]:
    """Axis name → ``[(value, set index), ...]`` of a one-at-a-time sweep."""
    out: dict[str, list[tuple[float, int]]] = {}
    for i, m in enumerate(res.spec.meta["set_meta"]):
        out.setdefault(m["axis"], []).append((float(m["value"]), i))
    return out


def trend_of(res: SweepResult, axis: str) -> dict[str, Any]:
    """How path length moves along one axis: rank correlations, endpoint difference, best value."""
    pts = axes_of(res)[axis]
    vals = np.array([v for v, _ in pts])
    means = np.array([mean_std(set_values(res, i, "distance"))[0] for _, i in pts])
    xs = np.concatenate([np.full(len(set_values(res, i, "distance")), v) for v, i in pts])
    ys = np.concatenate([set_values(res, i, "distance") for _, i in pts])
    d, se = diff_se(set_values(res, pts[0][1], "distance"), set_values(res, pts[-1][1], "distance"))
    paper = np.array([PAPER_TABLE1[axis][v] for v in vals])
    best = float(vals[np.nanargmin(means)]) if np.isfinite(means).any() else math.nan
    sign = PAPER_TREND[axis]
    if not math.isfinite(d):
        verdict = "cannot tell (no successful runs at an end of the axis)"
    elif np.sign(d) == sign and abs(d) > 2 * se:
        verdict = "reproduced"
    elif np.sign(d) == sign:
        verdict = "same direction, but within the noise (|Δ| ≤ 2 SE)"
    elif abs(d) > 2 * se:
        verdict = "not reproduced: the opposite trend, beyond the noise"
    else:
        verdict = "not reproduced: no clear trend (|Δ| ≤ 2 SE, opposite sign)"
    return {
        "axis": axis,
        "values": vals.tolist(),
        "mean_distance": means.tolist(),
        "paper": paper.tolist(),
        "spearman_means": spearman(vals, means),
        "spearman_runs": spearman(xs, ys),
        "spearman_paper": spearman(vals, paper),
        "end_diff": d,
        "end_diff_se": se,
        "best_value": best,
        "paper_best": PAPER_BEST[axis],
        "verdict": verdict,
    }


# ---------------------------------------------------------------- output


def sweep_doc(
    res: SweepResult,
    n_compiles: int,
    command: str,
    env: dict[str, Any],
    extra: dict[str, Any],
) -> dict[str, Any]:
    """The JSON record of a sweep: its spec, timing, summary and every run."""
    spec = res.spec
    runs = []
    for r, k, s in zip(res.results, res.set_index, res.seeds, strict=True):
        d = r.to_dict()
        d = {"set": int(k), "label": spec.labels[int(k)], "seed": int(s), **d}
        d["params"] = spec.param_sets[int(k)]
        runs.append(d)
    return {
        "command": command,
        "sweep": {
            "name": spec.name,
            "description": spec.meta.get("description", ""),
            "map": spec.map,
            "algorithm": spec.algorithm,
            "mode": spec.meta.get("mode"),
            "config": dataclasses.asdict(spec.config),
            "labels": spec.labels,
            "param_sets": spec.param_sets,
            "set_meta": spec.meta.get("set_meta"),
            "seeds": spec.seeds,
            "n_runs": spec.n_runs,
            "fingerprint": spec.fingerprint(),
        },
        "timing": {
            "compile_s": res.compile_s,
            "runtime_s": res.runtime_s,
            "n_compiles": n_compiles,
            "n_chunks": res.n_chunks,
            "chunk_size": res.chunk_size,
            "n_devices": res.n_devices,
        },
        "environment": env,
        **extra,
        "summary": res.summary(),
        "runs": runs,
    }


def _base_text(spec: SweepSpec, skip: tuple[str, ...] = ()) -> str:
    """The parameters every set shares, as ``name = value`` pairs."""
    varied = {k for s in spec.param_sets for k in s if s[k] != spec.param_sets[0][k]}
    p = spec.param_sets[0]
    return ", ".join(f"{k} = {p[k]:g}" for k in p if k not in varied and k not in skip)


def _header(title: str, command: str, spec: SweepSpec) -> str:
    cfg = spec.config
    return (
        f"# {title}\n\n"
        f"Made by:\n\n```\n{command}\n```\n\n"
        f"Sweep file `{spec.meta.get('file', spec.name)}`: {spec.meta.get('description', '')}\n\n"
        f"Map `{spec.map}`, {spec.algorithm}, {cfg.n_ants} ants × {cfg.n_iters} iterations, "
        f"corner rule `{spec.rule}`, {len(spec.param_sets)} parameter sets × {len(spec.seeds)} seeds "
        f"({', '.join(map(str, spec.seeds))}) = {spec.n_runs} runs. Every set runs with the same seeds.\n"
    )


def _timing_text(res: SweepResult, n_compiles: int, env: dict[str, Any]) -> str:
    per = res.runtime_s / max(1, res.spec.n_runs)
    return (
        "## Timing\n\n"
        f"- compile: {res.compile_s:.2f} s; run: {res.runtime_s:.2f} s "
        f"({per:.3f} s per run, {res.n_chunks} chunk(s) of {res.chunk_size})\n"
        f"- compilations of the sweep (`SweepResult.traces`): "
        f"**{n_compiles}**\n"
        f"- devices: {res.n_devices} ({', '.join(env['devices'])})\n"
        f"- wall-clock times of one run of the script; on a shared CPU they vary with the "
        f"machine's load (up to 2-3× between runs); the results do not (same seeds, same paths).\n"
    )


def _env_text(env: dict[str, Any]) -> str:
    head = "## Environment\n\n`tgaco_jax.provenance.environment()`:\n\n"
    return head + "\n".join(env_table(env)) + "\n"


class RunInfo(NamedTuple):
    """How a sweep was run: its compilations, the command and the environment."""

    n_compiles: int
    command: str
    env: dict[str, Any]


def _page(title: str, res: SweepResult, run: RunInfo, body: list[str]) -> str:
    """A table's markdown: the header, ``body``, the timing and the environment."""
    head = _header(title, run.command, res.spec)
    tail = ["\n" + _timing_text(res, run.n_compiles, run.env), "\n" + _env_text(run.env)]
    return "".join([head, *body, *tail])


def table1_markdown(
    res: SweepResult, run: RunInfo, astar: dict[str, float], trends: dict[str, dict[str, Any]]
) -> str:
    """Table 1 laid out like the paper's, with the paper's numbers beside ours."""
    spec = res.spec
    axes = axes_of(res)
    n_seeds = len(spec.seeds)
    out = []
    out.append(
        f"\nBase (the paper's defaults, §4.1): α = 1, β = 5, ρ = 0.5; the rest: "
        f"{_base_text(spec, skip=('alpha', 'beta', 'rho'))}. "
        f"The A* shortest distance of `{spec.map}` is **{astar['distance']:.2f}** "
        f"(paper Table 3 gives 33.7 for A* on its own 20³ map).\n"
    )
    out.append("\n## Table 1 (layout of the paper)\n\n")
    out.append(
        f"Mean path length ± std over {n_seeds} seeds (successful runs); the paper's mean below.\n\n"
    )
    ncol = max(len(v) for v in axes.values())
    out.append("| Parameters | " + " | ".join([" "] * ncol) + " |\n")
    out.append("|---|" + "---:|" * ncol + "\n")
    for axis, pts in axes.items():
        out.append(f"| **{SYMBOL[axis]}** | " + " | ".join(f"**{v:g}**" for v, _ in pts) + " |\n")
        cells = [pm(mean_std(set_values(res, i, "distance"))) for _, i in pts]
        out.append("| Mean path length (ours) | " + " | ".join(cells) + " |\n")
        out.append(
            "| Mean path length (paper) | "
            + " | ".join(f"{PAPER_TABLE1[axis][v]:.2f}" for v, _ in pts)
            + " |\n"
        )
        ratio = [mean_std(set_values(res, i, "distance"))[0] / astar["distance"] for _, i in pts]
        out.append("| ratio to A* (ours) | " + " | ".join(f"{r:.3f}" for r in ratio) + " |\n")
        out.append(
            "| ratio to A* (paper, A* = 33.7) | "
            + " | ".join(f"{PAPER_TABLE1[axis][v] / PAPER_ASTAR_20:.3f}" for v, _ in pts)
            + " |\n"
        )

    out.append("\n## Every parameter set\n\n" + "\n".join(every_set_table(res)) + "\n")
    out.append("\n![mean path length against α, β, ρ](figures/table1_params.png)\n")
    out.append("\n## Do we reproduce the paper's trends?\n\n")
    out.append(
        "Δ = mean length at the last value of the axis − at the first, with its standard error "
        "(Welch); r_s = Spearman rank correlation of length and parameter value, over the five "
        f"means and over all {n_seeds * 5} runs. The paper's trend is reproduced when Δ has "
        "the paper's sign and |Δ| > 2 SE.\n\n"
    )
    out.append("\n".join(trends_table(trends)) + "\n")
    out.append("\n" + table1_discussion(res, astar, trends) + "\n")
    return _page("Table 1: mean path length against α, β and ρ", res, run, out)


def every_set_table(res: SweepResult) -> list[str]:
    """Table 1's parameter sets, one row each: success, length, angle, turns, objective."""
    spec = res.spec
    summary = {row["label"]: row for row in res.summary()}
    rows = []
    for axis, pts in axes_of(res).items():
        for v, i in pts:
            dist = set_values(res, i, "distance")
            rows.append(
                (f"{SYMBOL[axis]} = {v:g}", f"{100 * summary[spec.labels[i]]['success_rate']:.0f}%")
                + (pm(mean_std(dist)), f"{dist.min() if len(dist) else math.nan:.2f}")
                + (pm(mean_std(set_values(res, i, "total_angle_deg")), 1),)
                + (pm(mean_std(set_values(res, i, "turns")), 1),)
                + (pm(mean_std(set_values(res, i, "objective"))), f"{PAPER_TABLE1[axis][v]:.2f}")
            )
    header = ("set", "success", "path length", "min", "total angle (deg)", "turns", "objective")
    return md_table((*header, "paper length"), rows, "lrrrrrrr")


def trends_table(trends: dict[str, dict[str, Any]]) -> list[str]:
    """Each axis: the paper's trend and ours, with the verdict."""
    rows = [
        (SYMBOL[axis], TREND_WORDS[axis], f"{t['paper'][-1] - t['paper'][0]:+.2f}")
        + (f"{t['end_diff']:+.2f} ± {t['end_diff_se']:.2f}",)
        + (f"{t['spearman_means']:+.2f} ({t['spearman_paper']:+.2f})", f"{t['spearman_runs']:+.2f}")
        + (f"{t['best_value']:g} ({t['paper_best']:g})", t["verdict"])
        for axis, t in trends.items()
    ]
    header = ("axis", "paper's trend", "paper Δ", "our Δ ± SE", "r_s means (paper)", "r_s runs")
    return md_table((*header, "best value: ours (paper)", "verdict"), rows, "llrrrrrl")


def table1_discussion(
    res: SweepResult, astar: dict[str, float], trends: dict[str, dict[str, Any]]
) -> str:
    """A few sentences on the comparison, generated from the numbers."""
    spec = res.spec
    repro = [SYMBOL[a] for a, t in trends.items() if t["verdict"] == "reproduced"]
    weak = [SYMBOL[a] for a, t in trends.items() if t["verdict"].startswith("same direction")]
    no = [SYMBOL[a] for a, t in trends.items() if t["verdict"].startswith("not reproduced")]
    means = [m for t in trends.values() for m in t["mean_distance"] if math.isfinite(m)]
    lo, hi = (min(means), max(means)) if means else (math.nan, math.nan)
    base = [
        i for i, s in enumerate(spec.param_sets) if (s["alpha"], s["beta"], s["rho"]) == (1, 5, 0.5)
    ]
    parts = [
        f"Our map is not the paper's (its maps are unpublished): `{spec.map}` has an A* "
        f"shortest distance of {astar['distance']:.2f}, against 33.7 for the paper's 20³ map "
        f"(Table 3), so compare trends and ratios to A*, not absolute lengths. Our means lie "
        f"between {lo:.2f} and {hi:.2f} ({lo / astar['distance']:.3f}–{hi / astar['distance']:.3f} × A*); "
        f"the paper's between 34.01 and 42.55 ({34.01 / PAPER_ASTAR_20:.3f}–{42.55 / PAPER_ASTAR_20:.3f} × its A*)."
    ]
    parts.append(
        "Trends reproduced beyond the noise: "
        + (", ".join(repro) if repro else "none")
        + "; same direction but within the noise: "
        + (", ".join(weak) if weak else "none")
        + "; not reproduced: "
        + (", ".join(no) if no else "none")
        + "."
    )
    if len(base) > 1:
        parts.append(
            f"The default setting α = 1, β = 5, ρ = 0.5 appears once on each axis; with the same "
            f"seeds our {len(base)} copies are identical runs ({pm(mean_std(set_values(res, base[0], 'distance')))}), "
            "while the paper's three copies read 35.25, 35.87 and 35.43: a spread of 0.6 that "
            "is the paper's own run-to-run noise, of the size of several of its steps."
        )
    gaps = [
        abs(m / astar["distance"] - p / PAPER_ASTAR_20)
        for t in trends.values()
        for m, p in zip(t["mean_distance"], t["paper"], strict=True)
        if math.isfinite(m)
    ]
    if gaps:
        spread = (
            np.median(
                [mean_std(set_values(res, i, "distance"))[1] for i in range(len(spec.labels))]
            )
            / astar["distance"]
        )
        how = "agree within the run-to-run spread" if np.mean(gaps) < spread else "differ"
        parts.append(
            f"As a ratio to each map's A* distance the two tables {how}: over the "
            f"{len(gaps)} cells our ratio differs from the paper's by {np.mean(gaps):.3f} on "
            f"average (at most {max(gaps):.3f}); the median per-run std is {spread:.3f}."
        )
    angle = []
    for axis in trends:
        pts = axes_of(res)[axis]
        a0 = mean_std(set_values(res, pts[0][1], "total_angle_deg"))[0]
        a1 = mean_std(set_values(res, pts[-1][1], "total_angle_deg"))[0]
        angle.append(f"{SYMBOL[axis]} {pts[0][0]:g} → {pts[-1][0]:g}: {a0:.0f}° → {a1:.0f}°")
    parts.append(
        "The parameters also move the total turn angle, which the paper's Table 1 does not "
        "report (mean, first → last value): " + "; ".join(angle) + "."
    )
    parts.append(
        "Our runs optimise the comprehensive objective (λ1 = 0.8, λ2 = 0.2, the sweep file's "
        "default) and the table reports their path length, as the paper's does; the paper does "
        "not say which objective its Table 1 runs optimised."
    )
    return "\n".join("- " + p for p in parts)


def table2_markdown(
    res: SweepResult, run: RunInfo, astar: dict[str, float], optimum: dict[str, dict[str, float]]
) -> str:
    """Table 2 laid out like the paper's, with the paper's numbers beside ours."""
    spec = res.spec
    n_seeds = len(spec.seeds)
    out = []
    out.append(
        f"\nShared parameters: {_base_text(spec)}. The A* shortest distance of `{spec.map}` is "
        f"**{astar['distance']:.2f}** (total angle {astar['total_angle_deg']:.1f}°, "
        f"{astar['turns']} attitude changes).\n"
    )
    out.append("\n## Table 2 (layout of the paper)\n\n")
    out.append(
        f"Mean ± std over {n_seeds} seeds (successful runs); the paper's mean below ours.\n\n"
    )
    out.append(
        "| Functions | Total Distance Mean | Total Angle Mean | Average Number of UAV Attitude Changes | objective | success |\n"
        "|---|---:|---:|---:|---:|---:|\n"
    )
    rows = {row["label"]: row for row in res.summary()}
    for i, label in enumerate(spec.labels):
        p = spec.param_sets[i]
        row = rows[label]
        name = label[0].upper() + label[1:]
        out.append(
            f"| {name} (λ1 = {p['lambda1']:g}, λ2 = {p['lambda2']:g}), ours "
            f"| {pm(mean_std(set_values(res, i, 'distance')))} "
            f"| {pm(mean_std(set_values(res, i, 'total_angle_deg')), 1)} "
            f"| {pm(mean_std(set_values(res, i, 'turns')), 1)} "
            f"| {pm(mean_std(set_values(res, i, 'objective')))} | {100 * row['success_rate']:.0f}% |\n"
        )
        if label in PAPER_TABLE2:
            d, a, t = PAPER_TABLE2[label]
            out.append(f"| {name}, paper | {d:.2f} | {a:.1f} | {t:g} | | |\n")
        if label in optimum:
            o = optimum[label]
            out.append(
                f"| {name}, exact optimum of Eq. (1) | {o['distance']:.2f} | {o['total_angle_deg']:.1f} "
                f"| {o['turns']} | {o['objective']:.2f} | |\n"
            )
    out.append(
        '\nThe exact optimum (`plan(map, algorithm="optimal")`, DESIGN §4) minimises Eq. (1) '
        "with the row's weights under the same limits (max turn 90°); no colony can beat its objective.\n"
    )
    out.append(
        "\n## Does the comprehensive objective cut angle and turns at a small cost in distance?\n\n"
    )
    out.append("\n" + table2_discussion(res, optimum) + "\n")
    return _page("Table 2: distance-only against the comprehensive objective", res, run, out)


def table2_discussion(res: SweepResult, optimum: dict[str, dict[str, float]]) -> str:
    """The two objectives compared: the paper's differences, ours, and the exact optima's."""
    labels = res.spec.labels
    if "optimal path distance" not in labels or "optimal path comprehensive" not in labels:
        return "(the sweep does not hold the two cases of the paper)"
    i, j = labels.index("optimal path distance"), labels.index("optimal path comprehensive")
    lines = [
        "| metric | paper: comprehensive − distance | ours: comprehensive − distance (± SE) | ours, relative |",
        "|---|---:|---:|---:|",
    ]
    verdicts = {}
    for k, (name, nd) in enumerate((("distance", 2), ("total_angle_deg", 1), ("turns", 1))):
        a, b = set_values(res, i, name), set_values(res, j, name)
        d, se = diff_se(a, b)
        pa, pb = (
            PAPER_TABLE2["optimal path distance"][k],
            PAPER_TABLE2["optimal path comprehensive"][k],
        )
        rel = d / a.mean() if len(a) and a.mean() else math.nan
        lines.append(
            f"| {name} | {pb - pa:+.{nd}f} ({(pb - pa) / pa:+.1%}) | {d:+.{nd}f} ± {se:.{nd}f} | {rel:+.1%} |"
        )
        verdicts[name] = (d, se, rel)
    da, sa, ra = verdicts["total_angle_deg"]
    dt, st, rt = verdicts["turns"]
    dd, sd, rd = verdicts["distance"]
    cut = da < -2 * sa and dt < -2 * st
    small = math.isfinite(rd) and rd < 0.05
    if cut and small:
        v = (
            f"Yes: the comprehensive objective cuts the total angle by {-ra:.0%} and the attitude "
            f"changes by {-rt:.0%} (both beyond 2 SE) for {rd:+.1%} distance, as the paper reports "
            f"(−31.9 % angle, −33 % turns, +0.1 % distance)."
        )
    elif cut:
        v = (
            f"Partly: angle ({ra:+.0%}) and turns ({rt:+.0%}) fall beyond 2 SE as in the paper, "
            f"but the distance cost ({rd:+.1%}) is not small (paper +0.1 %)."
        )
    else:
        v = (
            f"No, not clearly: angle {ra:+.0%} ({da:+.1f} ± {sa:.1f}), turns {rt:+.0%} ({dt:+.1f} ± {st:.1f}), "
            f"distance {rd:+.1%}; the paper reports −31.9 % angle and −33 % turns for +0.1 % distance."
        )
    od, oc = optimum.get("optimal path distance"), optimum.get("optimal path comprehensive")
    if od and oc:
        v += (
            f" For scale, the exact optima of Eq. (1) on this map: the distance-only optimum "
            f"({od['distance']:.2f}, {od['total_angle_deg']:.0f}°, {od['turns']} turns) against "
            f"the comprehensive one ({oc['distance']:.2f}, {oc['total_angle_deg']:.0f}°, "
            f"{oc['turns']} turns): the best possible trade here costs "
            f"{oc['distance'] / od['distance'] - 1:+.1%} distance for "
            f"{oc['total_angle_deg'] / od['total_angle_deg'] - 1:+.0%} angle and "
            f"{oc['turns'] / od['turns'] - 1 if od['turns'] else math.nan:+.0%} turns."
        )
    return "\n".join(lines) + "\n\n" + v


def _legend_handles(map_name: str, n_seeds: int, astar_distance: float) -> list[Any]:
    """The legend of the Table 1 figure: ours, each run, our A*, the paper's, its A*."""
    from matplotlib.lines import Line2D

    ours_c, paper_c = OURS_COLOR, PAPER_COLOR
    return [
        Line2D(
            [],
            [],
            color=ours_c,
            lw=2,
            marker="o",
            label=f"ours ({map_name}): mean ± std, {n_seeds} seeds",
        ),
        Line2D([], [], color=ours_c, lw=0, marker="o", alpha=0.4, ms=4, label="ours: each run"),
        Line2D([], [], color=ours_c, lw=1, ls=":", label=f"A* on {map_name}: {astar_distance:.2f}"),
        Line2D(
            [], [], color=paper_c, lw=2, ls="--", marker="s", label="paper, Table 1 (its own map)"
        ),
        Line2D(
            [],
            [],
            color=paper_c,
            lw=1,
            ls=":",
            label=f"A* on the paper's map: {PAPER_ASTAR_20} (Table 3)",
        ),
    ]


def plot_table1(res: SweepResult, file: Path, astar_distance: float) -> Path:
    """Mean path length against α, β and ρ: one column per axis; top row the lengths (ours
    ± std with every run as a dot, the paper's as a second line, each map's A* dotted),
    bottom row the same as a ratio to the A* distance of each map, where the two overlay.

    A local helper until ``tgaco_jax.viz`` has a sweep plot (matplotlib imported here, Agg).
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    ours_c, paper_c = OURS_COLOR, PAPER_COLOR
    axes_pts = axes_of(res)
    n_ax = len(axes_pts)
    fig = Figure(figsize=(4.3 * n_ax, 7.4), dpi=130)
    FigureCanvasAgg(fig)
    grid = np.array(fig.subplots(2, n_ax, sharex="col", squeeze=False))
    n_seeds = len(res.spec.seeds)
    rng = np.random.default_rng(0)
    for col, (axis, pts) in enumerate(axes_pts.items()):
        vals = np.array([v for v, _ in pts])
        runs = [set_values(res, i, "distance") for _, i in pts]
        ms = np.array([mean_std(d) for d in runs])
        paper = np.array([PAPER_TABLE1[axis][v] for v in vals])
        span = vals.max() - vals.min() if len(vals) > 1 else 1.0
        for row, (scale_ours, scale_paper) in enumerate(
            ((1.0, 1.0), (astar_distance, PAPER_ASTAR_20))
        ):
            ax = grid[row, col]
            for v, d in zip(vals, runs, strict=True):
                jit = rng.uniform(-0.03, 0.03, len(d)) * span
                ax.scatter(v + jit, d / scale_ours, s=10, color=ours_c, alpha=0.3, lw=0, zorder=2)
            m, sd = ms[:, 0] / scale_ours, ms[:, 1] / scale_ours
            ax.fill_between(vals, m - sd, m + sd, color=ours_c, alpha=0.15, lw=0)
            ax.errorbar(vals, m, yerr=sd, color=ours_c, lw=2, marker="o", ms=5, capsize=3, zorder=3)
            ax.plot(
                vals, paper / scale_paper, color=paper_c, lw=2, ls="--", marker="s", ms=5, zorder=3
            )
            if row == 0:
                ax.axhline(astar_distance, color=ours_c, lw=1, ls=":")
                ax.axhline(PAPER_ASTAR_20, color=paper_c, lw=1, ls=":")
                ax.set_title(
                    f"{SYMBOL[axis]} varied ({TREND_WORDS[axis]} in the paper)", fontsize=10
                )
            else:
                ax.axhline(1.0, color="0.3", lw=1, ls=":")
                ax.set_xlabel(SYMBOL[axis], fontsize=11)
            ax.set_xticks(vals)
            ax.set_xticklabels([f"{v:g}" for v in vals])
            ax.grid(True, alpha=0.3)
    grid[0, 0].set_ylabel("mean path length")
    grid[1, 0].set_ylabel("path length / A* distance of its map")
    handles = _legend_handles(res.spec.map, n_seeds, astar_distance)
    fig.legend(handles=handles, loc="lower center", ncol=2, fontsize=8.5, frameon=False)
    cfg = res.spec.config
    fig.suptitle(
        f"Table 1: TGACO path length against α, β, ρ (the others at α = 1, β = 5, ρ = 0.5; "
        f"{cfg.n_ants} ants × {cfg.n_iters} iterations)",
        fontsize=11,
    )
    fig.tight_layout(rect=(0, 0.075, 1, 0.97))
    file.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(file, format="png")
    return file


# ---------------------------------------------------------------- main


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="Reproduce the paper's Tables 1 and 2 (§4.1).")
    ap.add_argument(
        "--quick",
        action="store_true",
        help=f"tiny settings ({QUICK['n_ants']} ants, {QUICK['n_iters']} iterations, "
        f"{len(QUICK['seeds'])} seeds); default --out is then a new temporary folder",
    )
    ap.add_argument("--out", type=Path, help="output folder (default experiments/results)")
    ap.add_argument("--width", type=int, help="runs a device advances in lockstep; 0 = all")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    ap.add_argument(
        "--angle-unit",
        choices=("deg", "rad"),
        default="deg",
        help="the unit of θ that λ2 weighs (the paper does not say): rad runs Table 2 only "
        "(Table 1 reports lengths), with λ2·π/180 per degree — the same f as angle_unit = "
        "'rad' — into experiments/results/rad by default",
    )
    args = ap.parse_args(argv)
    command = command_line("paper_tables.py", argv)
    if args.out is None:
        args.out = (
            Path(tempfile.mkdtemp(prefix="paper_tables_"))
            if args.quick
            else ROOT / "experiments" / "results" / ("rad" if args.angle_unit == "rad" else "")
        )
    out: Path = args.out
    env = environment()
    progress = not args.no_progress

    spec1 = load_spec(TABLE1_CONFIG, args.quick)
    spec2 = load_spec(TABLE2_CONFIG, args.quick)
    astar = astar_reference(spec1.map)
    if args.angle_unit == "rad":
        return table2_in_radians(spec2, args, command, env, astar, progress)

    res1, n1 = run_sweep(spec1, args.width, progress)
    trends = {axis: trend_of(res1, axis) for axis in axes_of(res1)}
    extra1 = {
        "astar": astar,
        "paper": {"table1": PAPER_TABLE1, "best": PAPER_BEST, "astar_20": PAPER_ASTAR_20},
        "trends": trends,
    }
    write_results_json(
        out / "table1.json", sweep_doc(res1, n1, command, env, extra1), one_line="runs"
    )
    plot_table1(res1, out / "figures" / "table1_params.png", astar["distance"])
    write_text_atomic(
        out / "table1.md", table1_markdown(res1, RunInfo(n1, command, env), astar, trends)
    )

    res2, n2 = run_sweep(spec2, args.width, progress)
    optimum = {
        label: optimum_reference(spec2.map, p["lambda1"], p["lambda2"])
        for label, p in zip(spec2.labels, spec2.param_sets, strict=True)
    }
    astar2 = astar if spec2.map == spec1.map else astar_reference(spec2.map)
    extra2 = {"astar": astar2, "optimum": optimum, "paper": {"table2": PAPER_TABLE2}}
    write_results_json(
        out / "table2.json", sweep_doc(res2, n2, command, env, extra2), one_line="runs"
    )
    write_text_atomic(
        out / "table2.md", table2_markdown(res2, RunInfo(n2, command, env), astar2, optimum)
    )

    print(
        f"Table 1: {spec1.n_runs} runs, {n1} compilation(s), compile {res1.compile_s:.1f} s, run {res1.runtime_s:.1f} s"
    )
    for axis, t in trends.items():
        print(f"  {axis}: {t['verdict']}")
    print(
        f"Table 2: {spec2.n_runs} runs, {n2} compilation(s), compile {res2.compile_s:.1f} s, run {res2.runtime_s:.1f} s"
    )
    print(f"wrote {out}/table1.md, table2.md, table1.json, table2.json, figures/table1_params.png")
    return 0


def table2_in_radians(spec2, args, command, env, astar, progress) -> int:
    """Table 2 with θ weighed in radians: every set's λ2 becomes λ2·π/180 per degree."""
    import math

    sets = [{**p, "lambda2": float(p["lambda2"]) * math.pi / 180.0} for p in spec2.param_sets]
    spec2 = dataclasses.replace(spec2, param_sets=sets, meta={**spec2.meta, "angle_unit": "rad"})
    out: Path = args.out
    res2, n2 = run_sweep(spec2, args.width, progress)
    optimum = {
        label: optimum_reference(spec2.map, p["lambda1"], p["lambda2"])
        for label, p in zip(spec2.labels, spec2.param_sets, strict=True)
    }
    extra2 = {
        "astar": astar,
        "optimum": optimum,
        "paper": {"table2": PAPER_TABLE2},
        "angle_unit": "rad",
    }
    write_results_json(
        out / "table2.json", sweep_doc(res2, n2, command, env, extra2), one_line="runs"
    )
    md = table2_markdown(res2, RunInfo(n2, command, env), astar, optimum)
    note = (
        '\n**θ weighed in radians** (`angle_unit = "rad"`): the comprehensive objective is '
        "f = 0.8·Σl + 0.2·Σθ[rad], i.e. λ2 = 0.2·π/180 = 0.00349 per degree below. The degree "
        "run is `experiments/results/table2.md`.\n"
    )
    lines = md.split("\n", 1)
    write_text_atomic(
        out / "table2.md", lines[0] + "\n" + note + (lines[1] if len(lines) > 1 else "")
    )
    print(f"Table 2 (θ in radians): {spec2.n_runs} runs; wrote {out}/table2.md, table2.json")
    return 0


if __name__ == "__main__":
    sys.exit(main())
