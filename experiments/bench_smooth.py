"""Benchmark: smoothing long A* paths on a 100³ map (compile time and steady time).

The map: 100³, random axis-aligned boxes (sides 1–16 cells) until 25% of the cells are
blocked, NumPy seed 1, the corners (0,0,0) and (99,99,99) kept free. The paths: A*
(``tgaco_jax.planners.astar``, strict corner rule) corner to corner, and two- and three-leg
tours through fixed waypoints for longer paths. Each path is smoothed once (compiles, or
reuses the program of its length bucket) and then ``--repeat`` more times (steady; the
median is reported).

Run from the repository root:

    python experiments/bench_smooth.py [--repeat 5] [--method lbfgs] [--iterations 200]
                                       [--plot bench_smooth.png]

Prints a markdown table and the machine it ran on.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import sys
import time

import jax
import numpy as np

from tgaco_jax.planners.astar import astar
from tgaco_jax.smooth import smooth


def boxes_map(n: int, fraction: float, seed: int) -> np.ndarray:
    """``bool[n, n, n]``: random boxes until ``fraction`` of the cells are blocked."""
    rng = np.random.default_rng(seed)
    occ = np.zeros((n, n, n), bool)
    while occ.mean() < fraction:
        size = rng.integers(1, max(2, n // 6), 3)
        corner = rng.integers(0, n, 3)
        occ[tuple(slice(c, c + s) for c, s in zip(corner, size, strict=True))] = True
    occ[:2, :2, :2] = False
    occ[-2:, -2:, -2:] = False
    return occ


def free_near(occ: np.ndarray, cell) -> tuple[int, int, int]:
    """The free cell nearest to ``cell`` (Chebyshev rings), for waypoints."""
    c = np.array(cell)
    for r in range(occ.shape[0]):
        lo = np.maximum(c - r, 0)
        hi = np.minimum(c + r + 1, occ.shape)
        free = np.argwhere(~occ[lo[0] : hi[0], lo[1] : hi[1], lo[2] : hi[2]])
        if len(free):
            return tuple(int(v) for v in free[0] + lo)
    raise ValueError("the map has no free cell")


def tour(occ: np.ndarray, waypoints) -> np.ndarray:
    """A* legs through ``waypoints``, joined into one grid path ``int[K, 3]``."""
    legs = []
    for a, b in zip(waypoints[:-1], waypoints[1:], strict=True):
        r = astar(occ, a, b)
        if not r.success:
            raise RuntimeError(f"A* found no path from {a} to {b}: {r.message}")
        legs.append(r.path if not legs else r.path[1:])
    return np.concatenate(legs)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5, help="steady runs per path (median)")
    ap.add_argument("--method", default="lbfgs", choices=("lbfgs", "adam"))
    ap.add_argument("--iterations", type=int, default=200)
    ap.add_argument("--plot", metavar="PNG", help="also draw the map, the paths and trajectories")
    args = ap.parse_args(argv)

    n = 100
    t0 = time.perf_counter()
    occ = boxes_map(n, 0.25, seed=1)
    corner0, corner1 = (0, 0, 0), (n - 1, n - 1, n - 1)
    near = free_near(occ, (70, 20, 30))
    mid = free_near(occ, (n - 1, 0, n // 2))
    far = free_near(occ, (0, n - 1, n - 1))
    paths = {
        "corner to corner": tour(occ, [corner0, corner1]),
        "2 legs via (70,20,30)": tour(occ, [corner0, near, corner1]),
        "2 legs via (99,0,50)": tour(occ, [corner0, mid, corner1]),
        "3 legs via (99,0,50), (0,99,99)": tour(occ, [corner0, mid, far, corner1]),
    }
    setup_s = time.perf_counter() - t0

    rows = []
    for name, path in paths.items():
        first = smooth(path, occ, method=args.method, iterations=args.iterations)
        steady = []
        for _ in range(args.repeat):
            t = time.perf_counter()
            r = smooth(path, occ, method=args.method, iterations=args.iterations)
            steady.append(time.perf_counter() - t)
        rows.append((name, path, first, r, statistics.median(steady)))

    dev = jax.devices()[0]
    print("# Smoothing benchmark (tgaco_jax.smooth)\n")
    print(f"- command: `python {' '.join(sys.argv)}`")
    print(
        f"- machine: {platform.machine()}, {platform.processor() or 'cpu'}, "
        f"{__import__('os').cpu_count()} CPU threads, Python {platform.python_version()}, "
        f"jax {jax.__version__} on {dev.platform} ({dev.device_kind})"
    )
    print(
        f"- map: {n}³ random boxes, seed 1, {occ.mean():.1%} blocked; A* paths "
        f"(setup {setup_s:.1f} s); method {args.method}, {args.iterations} iterations; "
        f"steady = median of {args.repeat} calls\n"
    )
    print(
        "| path | cells K | points (bucket) | compile s | first call s | steady s "
        "| length before → after | turning ° before → after | max κ before → after | smoothed |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name, path, first, r, med in rows:
        b, a = r.before, r.after
        print(
            f"| {name} | {len(path)} | {r.extras.get('n_points', '-')} ({r.extras.get('bucket', '-')}) "
            f"| {first.compile_s:.2f} | {first.compile_s + first.runtime_s:.2f} | {med:.3f} "
            f"| {b['length']:.1f} → {a['length']:.1f} "
            f"| {b['total_turning_deg']:.0f} → {a['total_turning_deg']:.0f} "
            f"| {b['max_curvature']:.2f} → {a['max_curvature']:.2f} | {r.smoothed} |"
        )
    if args.plot:
        from tgaco_jax.viz import plot_paths

        plot_paths(
            occ,
            {name: path for name, path, *_ in rows},
            args.plot,
            trajectories={name: r.trajectory for name, _, _, r, _ in rows},
            start=corner0,
            goal=corner1,
            title="A* paths (thin) and their smoothed trajectories (thick)",
        )
        print(f"\npicture: {args.plot}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
