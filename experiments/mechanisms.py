"""TGACO's own mechanisms, each switched off alone, and the sensitivity of f to its constants.

    python experiments/mechanisms.py [--seeds 10] [--maps paper-open-20,paper-open-30,paper-20,paper-30]

The paper credits TGACO's speed and quality to its mechanisms (§3: target guidance, the
anti-deadlock mechanism, the node pheromone, the early/late deposit rule of Eq. 11) but never
switches one off. Here faithful TGACO (the paper's parameters, 50 ants x 50 iterations) runs
``--seeds`` seeds on the paper-regime maps (``paper-open-20/30``: A* 1–3 % above the body
diagonal, like the paper's) and on the cluttered stand-ins (``paper-20/30``), once as it is
and once with each mechanism replaced:

* target guidance off: ``heuristic = "step"`` (η = 1/d_ij, Eq. 5, instead of Eqs. 8–9);
* anti-deadlock off: ``deadlock = "fail"`` (a stuck ant fails);
* node pheromone off: ``pheromone = "edge"`` (one τ per cell and move, Eq. 7's layout);
* the early/late rule off: ``early_fraction`` 0 (every successful ant always deposits) and
  1 (only the best-so-far path ever deposits), against the default 1/3;
* the paper's dead-mark release (``dead_marks = "release"``) instead of the project's marks
  for the walk.

Each variant is compared with TGACO seed by seed (the same seeds) with the exact Wilcoxon
signed-rank test (two-sided, all 2^n sign patterns enumerated; a failed run's f is +inf and
ranks above every finite difference; ties get their mean rank; zero differences are dropped).
Then the sensitivity of f to Q, τ0, the step budget, the early fraction, μ1/μ2 and active
limits (turn ≤ 45°, pitch ≤ 45°, L_max = 1.1·A*), on paper-open-20 and paper-20, each value
against the default by the same test. Figure 4 of the paper (the target guidance of the 26
neighbours) is drawn from the code's own ``target_guidance``. Writes
``experiments/results/mechanisms.json``, ``mechanisms.md`` and
``figures/target_guidance.png``.
"""

from __future__ import annotations

import argparse
import itertools
import math
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from _report import command_line, env_table, md_table, write_results_json  # noqa: E402

OUT = HERE / "results"
MAPS = "paper-open-20,paper-open-30,paper-20,paper-30"
SENS_MAPS = ("paper-open-20", "paper-20")
#: (label, config changes) of every mechanism variant; the first is faithful TGACO
VARIANTS = [
    ("TGACO", {}),
    ("no target guidance (η = 1/d_ij)", {"heuristic": "step"}),
    ("no anti-deadlock", {"deadlock": "fail"}),
    ("edge pheromone", {"pheromone": "edge"}),
    ("early fraction 0 (every ant always)", {"early_fraction": 0.0}),
    ("early fraction 1 (best-so-far only)", {"early_fraction": 1.0}),
    ("paper's dead-mark release", {"dead_marks": "release"}),
]


def wilcoxon_exact(a, b) -> tuple[float, int]:
    """Two-sided exact Wilcoxon signed-rank p-value of paired samples ``a``, ``b`` (inf
    allowed: an infinite difference ranks highest), and the number of nonzero pairs."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    both_inf = np.isinf(a) & np.isinf(b)
    with np.errstate(invalid="ignore"):  # inf - inf, replaced by 0 (a tie)
        d = np.where(both_inf, 0.0, a - b)
    d = d[d != 0]
    n = len(d)
    if n == 0:
        return 1.0, 0
    mag = np.where(np.isinf(d), np.inf, np.abs(d))
    order = np.argsort(mag, kind="stable")
    ranks = np.empty(n)
    ranks[order] = np.arange(1, n + 1)
    for v in np.unique(mag):  # ties: the mean rank
        tie = mag == v
        ranks[tie] = ranks[tie].mean()
    w_obs = ranks[d > 0].sum()
    mean = ranks.sum() / 2
    total = 0
    hits = 0
    for signs in itertools.product((0, 1), repeat=n):
        w = float(np.dot(signs, ranks))
        hits += abs(w - mean) >= abs(w_obs - mean) - 1e-9
        total += 1
    return hits / total, n


def run_set(tj, name, seeds, config, sets):
    """f of every (set, seed) as ``float[len(sets), len(seeds)]`` (inf: no path), and the run time."""
    res = tj.sweep(name, params_batch=sets, seeds=seeds, config=config, progress=False)
    f = res.column("objective").reshape(len(sets), len(seeds))
    t = res.column("runtime_s").reshape(len(sets), len(seeds))
    return f, t


def compare_rows(f_base, f_var):
    p, n = wilcoxon_exact(f_var, f_base)
    with np.errstate(invalid="ignore"):
        diff = np.where(np.isinf(f_var) & np.isinf(f_base), 0.0, f_var - f_base)
    return p, n, float(np.median(diff))


def draw_figure4(path: Path) -> None:
    """The paper's Figure 4: T_G (Eq. 9) of the 26 neighbours, goal along (1, 1, 1) and (1, 0, 0)."""
    from matplotlib.figure import Figure

    from tgaco_jax.engine.heuristics import TG_DELTA, sign_pattern, target_guidance
    from tgaco_jax.grid import MOVES

    fig = Figure(figsize=(10, 4.6), dpi=110)
    for i, goal in enumerate(((1, 1, 1), (1, 0, 0))):
        ax = fig.add_subplot(1, 2, i + 1, projection="3d")
        pat = int(sign_pattern(np.zeros(3, np.int32), np.asarray(goal, np.int32)))
        tg = np.asarray(target_guidance(TG_DELTA[pat]))
        sc = ax.scatter(*MOVES.T, c=tg, cmap="viridis", vmin=0, vmax=1, s=120, edgecolors="k")
        ax.scatter([0], [0], [0], c="red", s=80, marker="s")
        ax.quiver(0, 0, 0, *goal, color="red", arrow_length_ratio=0.15)
        for m, v in zip(MOVES, tg, strict=True):
            ax.text(*(m * 1.18), f"{v:.2f}", fontsize=6, ha="center")
        ax.set_title(f"goal along {goal}: T_G of the 26 neighbours", fontsize=9)
        ax.set_xlabel("x")
        ax.set_ylabel("y")
        ax.set_zlabel("z")
    fig.colorbar(sc, ax=fig.axes, shrink=0.6, label="T_G = (sin((C_G − S_G)·π/6) + 1)/2")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)


def fmt_f(f_row, f_opt):
    ok = np.isfinite(f_row)
    if not ok.any():
        return "—"
    r = f_row[ok] / f_opt
    return f"{r.mean():.3f} ± {r.std(ddof=1) if ok.sum() > 1 else 0.0:.3f}"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--maps", default=MAPS)
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args(argv)
    import tgaco_jax as tj
    from tgaco_jax.params import Config
    from tgaco_jax.provenance import environment

    seeds = list(range(args.seeds))
    doc: dict = {"command": command_line("mechanisms.py", argv), "seeds": seeds}
    mech_tables, sens_tables, raw = [], [], {}
    for name in args.maps.split(","):
        md = tj.load_map(name)
        f_opt = tj.plan(md, algorithm="optimal").objective
        d_astar = tj.plan(md, algorithm="astar").distance
        f = {}
        rows = []
        for label, change in VARIANTS:
            fv, tv = run_set(tj, name, seeds, Config(**change), [{}])
            f[label] = fv[0]
            raw[f"{name}/{label}"] = {"f": fv[0].tolist(), "run_s": tv[0].tolist()}
            base = f["TGACO"]
            p, n, med = compare_rows(base, fv[0]) if label != "TGACO" else (math.nan, 0, 0.0)
            rows.append(
                [
                    label,
                    f"{int(np.isfinite(fv[0]).sum())}/{len(seeds)}",
                    fmt_f(fv[0], f_opt),
                    "" if label == "TGACO" else f"{med:+.2f}",
                    "" if label == "TGACO" else f"{p:.3f} (n = {n})",
                    "" if label == "TGACO" else ("yes" if p < 0.05 else "no"),
                    f"{np.mean(tv[0]):.3f}",
                ]
            )
            print(name, label, rows[-1], file=sys.stderr, flush=True)
        mech_tables.append((name, f_opt, d_astar, rows))
        if name not in SENS_MAPS:
            continue
        s = sum(md.occupancy.shape)
        sens = [
            ("Q", "q", [1.0, 10.0, 100.0], 10.0),
            ("τ0", "tau0", [0.1, 1.0, 10.0], 1.0),
            ("μ1 / μ2", ("mu1", "mu2"), [(0.02, 0.98), (0.5, 0.5), (0.98, 0.02)], (0.02, 0.98)),
        ]
        rows = []
        for label, key, values, default in sens:
            sets = [
                dict(zip(key, v, strict=True)) if isinstance(key, tuple) else {key: v}
                for v in values
            ]
            fv, _ = run_set(tj, name, seeds, Config(), sets)
            i0 = values.index(default)
            for v, row in zip(values, fv, strict=True):
                p, n, med = compare_rows(fv[i0], row)
                rows.append(
                    [
                        label,
                        f"{v}",
                        f"{int(np.isfinite(row).sum())}/{len(seeds)}",
                        fmt_f(row, f_opt),
                        "default" if v == default else f"{med:+.2f}",
                        "" if v == default else f"{p:.3f}",
                    ]
                )
        for label, key, values, default in (
            ("step budget", "max_steps", [2 * s, 4 * s, 16 * s], 4 * s),
            ("early fraction", "early_fraction", [0.0, 1 / 3, 2 / 3, 1.0], 1 / 3),
        ):
            per = {v: run_set(tj, name, seeds, Config(**{key: v}), [{}])[0][0] for v in values}
            for v in values:
                p, n, med = compare_rows(per[default], per[v])
                rows.append(
                    [
                        label,
                        f"{v:.3g}",
                        f"{int(np.isfinite(per[v]).sum())}/{len(seeds)}",
                        fmt_f(per[v], f_opt),
                        "default" if v == default else f"{med:+.2f}",
                        "" if v == default else f"{p:.3f}",
                    ]
                )
        limits = [
            ("turn ≤ 45°", {"max_turn_deg": 45.0}),
            ("pitch ≤ 45°", {"max_pitch_deg": 45.0}),
            ("L_max = 1.1·A*", {"l_max": 1.1 * d_astar}),
        ]
        base = f["TGACO"]
        for label, lim in limits:
            fv, _ = run_set(tj, name, seeds, Config(), [lim])
            opt = tj.plan(md, algorithm="optimal", problem=lim)
            ref = opt.objective if opt.success else f_opt
            p, n, med = compare_rows(base, fv[0])
            rows.append(
                [
                    "active limit",
                    label,
                    f"{int(np.isfinite(fv[0]).sum())}/{len(seeds)}",
                    fmt_f(fv[0], ref) + " (of its own optimum)",
                    f"{med:+.2f}",
                    f"{p:.3f}",
                ]
            )
        sens_tables.append((name, rows))
    fig = args.out / "figures" / "target_guidance.png"
    draw_figure4(fig)
    env = environment()
    doc.update(runs=raw, environment=env)
    write_results_json(args.out / "mechanisms.json", doc)
    L = [
        "# TGACO's mechanisms, each switched off alone, and the sensitivity of f",
        "",
        f"Command: `{doc['command']}`. Faithful TGACO (α = 1, β = 9, ρ = 0.2, Q = 10, τ0 = 1, "
        f"μ1 = 0.02, μ2 = 0.98, f = 0.8·Σl + 0.2·Σθ in degrees, turn ≤ 90°), 50 ants x 50 "
        f"iterations, seeds 0–{len(seeds) - 1}, every variant on the same seeds. f / optimum: "
        "mean ± std over the runs that found a path, against the exact optimum of f. Paired "
        "test: exact two-sided Wilcoxon signed-rank on f (a failed run is +inf), variant − "
        "TGACO seed by seed; Δf is the median paired difference.",
        "",
    ]
    for name, f_opt, d_astar, rows in mech_tables:
        L += [f"## {name} (optimum f = {f_opt:.2f}, A* distance {d_astar:.2f})", ""]
        L += md_table(
            [
                "variant",
                "runs with a path",
                "f / optimum",
                "Δf (median)",
                "p",
                "p < 0.05",
                "run (s)",
            ],
            rows,
            "lrrrrlr",
        )
        L.append("")
    for name, rows in sens_tables:
        L += [f"## Sensitivity on {name}", ""]
        L += md_table(
            ["constant", "value", "runs with a path", "f / optimum", "Δf vs default", "p"],
            rows,
            "llrrrr",
        )
        L.append("")
    L += [
        "## Figure 4: target guidance of the 26 neighbours",
        "",
        "Drawn from `tgaco_jax.engine.heuristics.target_guidance(TG_DELTA[pattern])`, the values "
        "the colony uses: the neighbour along the goal direction gets 1, the opposite one 0.",
        "",
        "![target guidance](figures/target_guidance.png)",
        "",
        *env_table(env),
        "",
    ]
    (args.out / "mechanisms.md").write_text("\n".join(L))
    print("\n".join(L))
    return 0


if __name__ == "__main__":
    sys.exit(main())
