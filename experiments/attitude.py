"""Which count of "attitude changes" reproduces the paper's tables?

    python experiments/attitude.py [--seeds 5]

The paper reports, for every path, the total angle Σθ and the "attitude change times"; in 8
of its 9 table rows their ratio is 31–34° a change, below the smallest turn between two of
the 26 moves (35.26°), so the paper cannot count what ``turns`` counts (the steps whose move
differs from the previous one). ``tgaco_jax.metrics.attitude_changes`` counts three ways:
``moves`` (``turns``), ``axes`` (each changed component dx, dy, dz of the move) and
``heading_climb`` (heading and climb changes apart). This script plans paths with every
planner on the paper-like maps (cluttered ``paper-20/30`` and the paper-regime
``paper-open-20/30``; colonies over ``--seeds`` seeds) and compares, for each count, the
ratio Σθ / changes of our paths with the paper's nine. Writes
``experiments/results/attitude.json`` and ``attitude.md``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from _report import command_line, env_table, md_table, write_results_json  # noqa: E402

OUT = HERE / "results"
#: (table, row, Σθ in degrees, attitude changes) of the paper's Tables 2-5
PAPER_ROWS = [
    ("Table 2", "distance-only objective", 376.5, 12),
    ("Table 2", "comprehensive objective", 256.5, 8),
    ("Table 3", "TGACO", 135.0, 4),
    ("Table 3", "ACO", 625.0, 8),
    ("Table 3", "A*", 190.0, 6),
    ("Table 4", "TGACO", 280.0, 9),
    ("Table 4", "ACO", 735.0, 22),
    ("Table 4", "A*", 190.0, 6),
    ("Table 5", "TGACO", 3075.0, 98),
]
MAPS = ("paper-20", "paper-30", "paper-open-20", "paper-open-30")
PLANNERS = ("tgaco", "tgaco-plus", "aco", "astar", "optimal")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args(argv)
    import tgaco_jax as tj
    from tgaco_jax.metrics import ATTITUDE_COUNTS, attitude_changes, total_angle_deg
    from tgaco_jax.provenance import environment

    paper = np.array([a / n for *_, a, n in PAPER_ROWS])
    paths = []
    for m in MAPS:
        for alg in PLANNERS:
            seeds = range(args.seeds) if alg in ("tgaco", "tgaco-plus", "aco") else [0]
            for seed in seeds:
                r = tj.plan(m, algorithm=alg, seed=seed)
                if not r.success:
                    continue
                rec = {"map": m, "algorithm": alg, "seed": seed, "angle": total_angle_deg(r.path)}
                rec.update({c: attitude_changes(r.path, c) for c in ATTITUDE_COUNTS})
                paths.append(rec)
    rows = []
    for c in ATTITUDE_COUNTS:
        ratio = np.array([p["angle"] / p[c] for p in paths if p[c] > 0])
        q25, q50, q75 = np.percentile(ratio, [25, 50, 75])
        inside = float(np.mean((ratio >= 31.0) & (ratio <= 34.0)))
        rows.append(
            {
                "count": c,
                "paths": len(ratio),
                "median": float(q50),
                "q25": float(q25),
                "q75": float(q75),
                "share_31_34": inside,
                "median_minus_paper": float(q50 - np.median(paper)),
            }
        )
    best = min(rows, key=lambda r: abs(r["median_minus_paper"]))
    env = environment()
    args.out.mkdir(parents=True, exist_ok=True)
    doc = {
        "command": command_line("attitude.py", argv),
        "seeds": args.seeds,
        "paper_rows": PAPER_ROWS,
        "paper_ratio_median": float(np.median(paper)),
        "counts": rows,
        "best": best["count"],
        "paths": paths,
        "environment": env,
    }
    write_results_json(args.out / "attitude.json", doc)
    lines = [
        "# Attitude changes: which count reproduces the paper's Σθ per change",
        "",
        f"Command: `{doc['command']}`. Paths: every planner on {', '.join(MAPS)} (colonies "
        f"seeds 0–{args.seeds - 1}, 50 ants x 50 iterations), {len(paths)} paths.",
        "",
        "The paper's nine rows, Σθ / changes (degrees a change):",
        "",
        *md_table(
            ["table", "row", "Σθ (°)", "changes", "° a change"],
            [[t, r, f"{a:g}", n, f"{a / n:.1f}"] for t, r, a, n in PAPER_ROWS],
            "llrrr",
        ),
        "",
        f"Median {np.median(paper):.1f}° a change; 8 of 9 rows lie in 31–34° (Table 3's ACO: "
        "78°). Our paths, counted three ways:",
        "",
        *md_table(
            [
                "count",
                "paths",
                "median ° a change",
                "quartiles",
                "share in 31–34°",
                "median − paper's",
            ],
            [
                [
                    r["count"],
                    r["paths"],
                    f"{r['median']:.1f}",
                    f"{r['q25']:.1f}–{r['q75']:.1f}",
                    f"{100 * r['share_31_34']:.0f} %",
                    f"{r['median_minus_paper']:+.1f}",
                ]
                for r in rows
            ],
            "lrrrrr",
        ),
        "",
        f"Best fit: **{best['count']}** (its median is {abs(best['median_minus_paper']):.1f}° "
        "from the paper's). `moves` (our `turns`) can never go below 35.26° a change, so it "
        "cannot be what the paper counts; the paper's comparisons of attitude changes are "
        f"comparisons of `{best['count']}`-like counts (`PathMetrics.axis_changes`, "
        "`heading_climb_changes`).",
        "",
        *env_table(env),
        "",
    ]
    (args.out / "attitude.md").write_text("\n".join(lines))
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
