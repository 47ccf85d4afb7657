"""Dead marks and the step budget: faithful TGACO's walks on the walls maps and the paper's.

    python experiments/dead_marks.py [--seeds 3] [--maps walls-20,walls-30,paper-20,paper-30]

For every map, every step budget (the default ``4·(X+Y+Z)``, ``16·(X+Y+Z)`` and twice the
cells, ``2·N``) and both dead-mark rules (``walk``: a dead cell stays blocked for the walk, the
project's default; ``release``: the paper's §3.3, released at the next forward move, a second
death final — see ``tgaco_jax.engine.walk``), faithful TGACO (50 ants x 50 iterations, the
paper's parameters) runs ``--seeds`` seeds through ``tgaco_jax.plan``. Reported per cell:
runs that found a path, the share of walks that reached the goal, the mean distance over
A*'s, the mean f over the exact optimum's, the mean steps of a walk and the run time.

Writes ``experiments/results/dead_marks.json`` (every run, config, seeds, versions, commit)
and ``experiments/results/dead_marks.md``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from _report import command_line, env_table, md_table, write_results_json  # noqa: E402

OUT = HERE / "results"
MARKS = ("walk", "release")


def budgets(shape) -> dict[str, int]:
    s = sum(shape)
    return {"4(X+Y+Z)": 4 * s, "16(X+Y+Z)": 16 * s, "2N": 2 * int(np.prod(shape))}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--maps", default="walls-20,walls-30,paper-20,paper-30")
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args(argv)
    import tgaco_jax as tj
    from tgaco_jax.provenance import environment

    rows, table = [], []
    for name in args.maps.split(","):
        md = tj.load_map(name)
        astar = tj.plan(md, algorithm="astar")
        opt = tj.plan(md, algorithm="optimal")
        for label, b in budgets(md.occupancy.shape).items():
            for marks in MARKS:
                runs = []
                for seed in range(args.seeds):
                    t0 = time.perf_counter()
                    r = tj.plan(md, config={"max_steps": b, "dead_marks": marks}, seed=seed)
                    runs.append(
                        {
                            "seed": seed,
                            "success": r.success,
                            "distance": r.distance if r.success else None,
                            "objective": r.objective if r.success else None,
                            "walk_success": float(np.mean(r.history["success_rate"])),
                            "steps_per_walk": float(r.extras["useful_ant_steps"])
                            / (r.extras["n_ants"] * r.extras["n_iters"]),
                            "run_s": r.runtime_s,
                            "wall_s": time.perf_counter() - t0,
                        }
                    )
                    print(
                        f"{name} {label} {marks} seed {seed}: {runs[-1]}",
                        file=sys.stderr,
                        flush=True,
                    )
                ok = [x for x in runs if x["success"]]
                d = [x["distance"] / astar.distance for x in ok]
                f = [x["objective"] / opt.objective for x in ok]
                rows.append(
                    {
                        "map": name,
                        "budget": label,
                        "max_steps": b,
                        "dead_marks": marks,
                        "runs": runs,
                    }
                )
                table.append(
                    [
                        name,
                        f"{label} = {b}",
                        marks,
                        f"{len(ok)}/{len(runs)}",
                        f"{100 * np.mean([x['walk_success'] for x in runs]):.0f} %",
                        f"{np.mean(d):.2f}" if d else "—",
                        f"{np.mean(f):.2f}" if f else "—",
                        f"{np.mean([x['steps_per_walk'] for x in runs]):.0f}",
                        f"{np.mean([x['run_s'] for x in runs]):.2f}",
                    ]
                )
    env = environment()
    args.out.mkdir(parents=True, exist_ok=True)
    doc = {
        "command": command_line("dead_marks.py", argv),
        "seeds": args.seeds,
        "config": {"algorithm": "tgaco", "n_ants": 50, "n_iters": 50},
        "rows": rows,
        "environment": env,
    }
    write_results_json(args.out / "dead_marks.json", doc)
    lines = [
        "# Dead marks and the step budget (faithful TGACO)",
        "",
        f"Command: `{doc['command']}`. 50 ants x 50 iterations, the paper's parameters, "
        f"seeds 0–{args.seeds - 1}; `walk`: a dead cell stays blocked for the walk (default); "
        "`release`: the paper's §3.3 rule (released at the next forward move; a second death "
        "is final). Distance over A*'s and f over the exact optimum's: means over the runs "
        "that found a path; walk success: the share of all walks that reached the goal.",
        "",
        *md_table(
            [
                "map",
                "step budget",
                "dead marks",
                "runs with a path",
                "walks reaching the goal",
                "distance / A*",
                "f / optimum",
                "steps a walk",
                "run (s)",
            ],
            table,
            "lllrrrrrr",
        ),
        "",
        *env_table(env),
        "",
    ]
    (args.out / "dead_marks.md").write_text("\n".join(lines))
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
