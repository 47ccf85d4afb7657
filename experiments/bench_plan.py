"""Planning speed of the JAX colony against A*, measured in one run.

    python experiments/bench_plan.py    # writes experiments/results/plan.json (BENCHMARKS.md renders it)

For paper-20, paper-30, paper-100, walls-20 and walls-30 with the paper's 50 ants x 50
iterations it reports compile seconds, steady run seconds (median over seeds, after
compilation), useful ant-steps per second (steps of ants still walking), TGACO-plus beside
faithful TGACO (its refinement and its geodesic field timed apart), A* on the same maps
(median after the first call, which loads its compiled search), the first run of a new
process against its steady, and the peak memory
of ``tgaco plan --map paper-100`` (a separate process). The compiled peer of the
same algorithm is ``bench_peer.py``'s.
"""

from __future__ import annotations

import argparse
import resource
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

OUT = Path(__file__).resolve().parent / "results" / "plan.json"


def peak_rss_mb(cmd: list[str]) -> tuple[float, int]:
    """Peak resident memory (MiB) of a child process, and its exit code."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    p = subprocess.run(cmd, capture_output=True, text=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    if p.returncode != 0:
        print(p.stderr[-2000:], file=sys.stderr)
    return max(after, before) / 1024.0, p.returncode


CLI = "from tgaco_jax.cli import main; main(['plan', '--map', {}])"
#: four ``tgaco plan`` commands in one new process, the run seconds of each on stdout
AGAIN = (
    "import json; from tgaco_jax.cli import main\nfor i in range(4):\n"
    "    main(['plan', '--map', {name!r}, '--seed', str(i), '--json', {out!r}])\n"
    "    print('RUN', json.load(open({out!r}))['runtime_s'], flush=True)"
)


def first_run(name: str, out: Path) -> tuple[float, float]:
    """The run seconds of the first ``tgaco plan --map NAME`` of a new process, and the
    median of the next three in the same process (its steady)."""
    cmd = [sys.executable, "-c", AGAIN.format(name=name, out=str(out))]
    p = subprocess.run(cmd, check=True, capture_output=True, text=True)
    runs = [float(line.split()[1]) for line in p.stdout.splitlines() if line.startswith("RUN ")]
    return runs[0], statistics.median(runs[1:])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3, help="steady runs per map (median)")
    ap.add_argument("--maps", default="paper-20,paper-30,paper-100,walls-20,walls-30")
    ap.add_argument("--out", default=str(OUT), help="the results file")
    args = ap.parse_args(argv)

    from tgaco_jax.api import plan, prepare_world
    from tgaco_jax.planners.colony import plan_colony
    from tgaco_jax.provenance import environment

    env = environment()
    lines = [
        f"Command: `python experiments/bench_plan.py --seeds {args.seeds}`. Machine: {env['processor']}, "
        f"{env['cpu_count']} cores, {env['platform']}; jax {env['jax']}, numpy {env['numpy']}, devices {env['devices']}.",
        "Colonies: the paper's 50 ants x 50 iterations, default parameters; steady = median over seeds "
        "after the compile; useful ant-steps = steps of ants still walking. A*: its own search time "
        "(`PlanResult.runtime_s`); every planner gets the precomputed legal-move mask.",
        "",
        "| map | planner | compile s | steady s | useful ant-steps/s | best f | distance | vs A* time |",
        "|---|---|---:|---:|---:|---:|---:|---:|",
    ]
    steady: dict = {}
    figs: dict = {}
    for name in args.maps.split(","):
        md, world = prepare_world(name)
        # A*'s own search time (the legal-move mask is given, as to the colonies), after a
        # first call that loads its compiled search
        a_runs = [plan(name, algorithm="astar") for _ in range(args.seeds + 1)]
        a = a_runs[-1]
        a_s = statistics.median(r.runtime_s for r in a_runs[1:])
        rows = []
        for alg in ("tgaco", "tgaco-plus"):
            runs = [plan_colony(world, algorithm=alg, seed=s) for s in range(args.seeds + 1)]
            comp = runs[0].compile_s
            times = [r.runtime_s for r in runs[1:]]
            rates = [r.extras["useful_ant_steps"] / r.runtime_s for r in runs[1:]]
            best = [r.objective for r in runs[1:]]
            dist = [r.distance for r in runs[1:]]
            st = statistics.median(times)
            steady[(name, alg)] = st
            figs[f"{name}:{alg}"] = {
                "steady_s": st,
                "compile_s": comp,
                "steps_per_s": statistics.median(rates),
                # made once per map and query (the first run), then reused
                "geodesic_s": runs[0].extras["times"]["geodesic_s"],
                "refine_s": statistics.median(
                    r.extras["times"].get("refine_s", 0.0) for r in runs[1:]
                ),
            }
            rows.append(
                f"| {name} | {alg} | {comp:.2f} | {st:.3f} | {statistics.median(rates) / 1e6:.2f} M "
                f"| {statistics.mean(best):.1f} | {statistics.mean(dist):.1f} | {st / a_s:.2f}x |"
            )
        rows.append(
            f"| {name} | astar | 0 | {a_s:.3f} | | {a.objective:.1f} | {a.distance:.1f} | 1.00x |"
        )
        figs[f"{name}:astar"] = {"steady_s": a_s}
        plus = figs[f"{name}:tgaco-plus"]
        plus["vs_tgaco"] = steady[(name, "tgaco-plus")] / steady[(name, "tgaco")]
        plus["all_phases_vs_tgaco"] = (steady[(name, "tgaco-plus")] + plus["geodesic_s"]) / steady[
            (name, "tgaco")
        ]
        lines += rows
        print("\n".join(rows), flush=True)

    lines += [
        "",
        "TGACO-plus's steady time (its run and its tube refinement) over faithful TGACO's, and "
        "with its geodesic field (made once per map and query) added: "
        + ", ".join(
            f"{n} **{figs[f'{n}:tgaco-plus']['vs_tgaco']:.2f}x** "
            f"({figs[f'{n}:tgaco-plus']['all_phases_vs_tgaco']:.2f}x; refinement "
            f"{figs[f'{n}:tgaco-plus']['refine_s']:.3f} s, field "
            f"{figs[f'{n}:tgaco-plus']['geodesic_s']:.3f} s)"
            for n in args.maps.split(",")
        )
        + ".",
    ]
    ratios, tmp = [], Path(tempfile.mkdtemp()) / "first.json"
    for name in ("paper-20", "paper-100"):  # new processes, the program from the cache
        pairs = [first_run(name, tmp) for _ in range(3)]
        ratio = statistics.median(a / b for a, b in pairs)
        one = statistics.median(a for a, _ in pairs)
        figs[f"{name}:tgaco"].update(first_s=one, first_vs_steady=ratio)
        ratios.append(f"{name} **{ratio:.2f}x**")
    lines += [
        "",
        "The first `tgaco plan` of a new process, of the next three in the same process "
        f"(median of 3 processes): {', '.join(ratios)}.",
    ]

    rss, rc = peak_rss_mb([sys.executable, "-c", CLI.format("'paper-100'")])
    figs["rss_mib"] = rss
    lines += [
        "",
        f"Peak RSS of `tgaco plan --map paper-100` (whole process): **{rss:.0f} MiB** (exit {rc}).",
    ]
    text = "\n".join(lines) + "\n"
    print(text)
    from tgaco_jax.experiment.freshness import write_record

    cmd = f"python experiments/bench_plan.py --seeds {args.seeds}"
    write_record(args.out, {"command": cmd, "figures": figs, "markdown": text})
    return 0


if __name__ == "__main__":
    sys.exit(main())
