"""Memory and time of TGACO on a real-voxel-map-sized world: 400 x 320 x 512 (about 65 M cells).

Usage (from the repository root)::

    python experiments/bench_large.py            # prints a markdown section
    python experiments/bench_large.py --iters 10 # a shorter run

The map is generated here from a fixed seed: sparse random boxes (about 10 % of the cells,
sides 4 to 40) with the start (40, 40, 60) and goal (240, 200, 240) kept free, about
300 cells apart (octile distance 311). The planning runs in a child process; the parent
reports the child's peak resident memory (map, legal-move mask, pheromone, the colony's
bitsets and stacks, XLA's buffers: everything).
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time

SHAPE = (400, 320, 512)
START = (40, 40, 60)
GOAL = (240, 200, 240)


def make_map(seed: int = 0):
    import numpy as np

    rng = np.random.default_rng(seed)
    occ = np.zeros(SHAPE, bool)
    while occ.mean() < 0.10:  # the mean of 65 M cells is slow: add boxes in batches
        for _ in range(200):
            size = rng.integers(4, 41, 3)
            x, y, z = (rng.integers(0, s - 4) for s in SHAPE)
            occ[x : x + size[0], y : y + size[1], z : z + size[2]] = True
    for c in (START, GOAL):
        occ[c[0] - 2 : c[0] + 3, c[1] - 2 : c[1] + 3, c[2] - 2 : c[2] + 3] = False
    return occ


def child(iters: int) -> None:
    from tgaco_jax.api import plan

    t0 = time.perf_counter()
    occ = make_map()
    t_map = time.perf_counter() - t0
    t0 = time.perf_counter()
    res = plan(occ, START, GOAL, algorithm="tgaco", config={"n_iters": iters})
    t_plan = time.perf_counter() - t0
    print(
        json.dumps(
            {
                "fill": float(occ.mean()),
                "map_s": t_map,
                "total_plan_s": t_plan,
                "runtime_s": res.runtime_s,
                "compile_s": res.compile_s,
                "success": res.success,
                "distance": res.distance,
                "message": res.message,
                "ant_steps_per_s": res.extras.get("ant_steps_per_s"),
            }
        )
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--iters", type=int, default=50)
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        child(args.iters)
        return 0
    p = subprocess.run(
        [sys.executable, __file__, "--child", "--iters", str(args.iters)],
        capture_output=True,
        text=True,
    )
    rss = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024.0
    if p.returncode != 0:
        print(p.stderr[-3000:], file=sys.stderr)
        return 1
    d = json.loads(p.stdout.strip().splitlines()[-1])
    n = SHAPE[0] * SHAPE[1] * SHAPE[2]
    print(
        "\n".join(
            [
                f"## Scale: {SHAPE[0]}x{SHAPE[1]}x{SHAPE[2]} ({n / 1e6:.1f} M cells)",
                "",
                f"Command: `python experiments/bench_large.py --iters {args.iters}`. Map: seeded random boxes, "
                f"{100 * d['fill']:.1f} % blocked, start {START} -> goal {GOAL}. TGACO, 50 ants x {args.iters} iterations.",
                "",
                f"- peak RSS of the whole process: **{rss / 1024:.2f} GiB**",
                f"- success {d['success']}, distance {d['distance']:.1f}; {d['message']}",
                f"- map generation {d['map_s']:.1f} s; plan() total {d['total_plan_s']:.1f} s "
                f"(compile {d['compile_s']:.1f} s, run {d['runtime_s']:.1f} s, "
                f"{(d['ant_steps_per_s'] or 0) / 1e6:.2f} M useful ant-steps/s)",
            ]
        )
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
