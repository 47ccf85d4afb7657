"""Flyable trajectories on every path: smoothing paths of several planners and maps.

    python experiments/bench_smooth.py [--scenarios 16]

Paths: TGACO, TGACO-plus and A* on the five built-in maps, and TGACO-plus and A* on sampled
scenarios of the MovingAI level ``../shared/data/warframe/Simple.3dmap`` (skipped when it is
absent). Each is smoothed and timed for v_max = 2 cells/s, a_max = 1 cells/s². Per path:
whether it turns and was smoothed, a dense collision check of this script's own (samples
every 0.01 cell against the closed blocked cubes), its total turning against the grid path's,
its top speed, and its flight time against the grid path flown stopping at every corner.
Also: smoothing a paper-100 path against planning it (steady, medians of 3), and a batch of
64 paths in one ``smooth_many`` call (how many programs it compiled).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from itertools import product
from pathlib import Path

import numpy as np

import tgaco_jax as tj
from tgaco_jax.api import prepare_world
from tgaco_jax.maps import load_3dmap, load_3dscen
from tgaco_jax.smooth import spline, time_parametrise

SCEN = Path(__file__).resolve().parents[2] / "shared" / "data" / "warframe" / "Simple.3dmap.3dscen"
OUT = Path(__file__).resolve().parent / "results" / "smooth.json"
FIGURES: dict = {}
V_MAX, A_MAX = 2.0, 1.0
_NEAR = np.array(list(product((-1, 0, 1), repeat=3)))


def collides(occ: np.ndarray, traj: np.ndarray, spacing: float = 0.01) -> bool:
    """Any sample of the polyline in a closed blocked cube or off the map."""
    seg = np.diff(traj, axis=0)
    n = np.maximum(1, np.ceil(np.linalg.norm(seg, axis=1) / spacing).astype(int))
    p = np.concatenate(
        [traj[:1]]
        + [
            a + np.linspace(0, 1, k + 1)[1:, None] * d
            for a, d, k in zip(traj[:-1], seg, n, strict=True)
        ]
    )
    if np.any(p <= -0.5) or np.any(p >= np.array(occ.shape) - 0.5):
        return True
    cells = np.round(p).astype(int)[:, None] + _NEAR[None]
    c = np.clip(cells, 0, np.array(occ.shape) - 1)
    blocked = occ[c[..., 0], c[..., 1], c[..., 2]] | np.any(cells != c, axis=-1)
    return bool(np.any(blocked & np.all(np.abs(p[:, None] - cells) <= 0.5, axis=-1)))


def row(where: str, algorithm: str, path: np.ndarray, occ: np.ndarray, rule: str) -> dict:
    s = tj.smooth(path, occ, rule=rule, v_max=V_MAX, a_max=A_MAX)
    grid_t = time_parametrise(path.astype(float), v_max=V_MAX, a_max=A_MAX).duration
    return {
        "where": where,
        "algorithm": algorithm,
        "cells": len(path),
        "turns": s.before["total_turning_deg"] > 0,
        "smoothed": s.smoothed,
        "curve": s.extras.get("curve", "as is"),
        "free": not collides(occ, s.trajectory),
        "turning": s.after["total_turning_deg"],
        "grid_turning": s.before["total_turning_deg"],
        "top_speed": float(np.max(s.timed.speed)),
        "flight_s": s.after["duration_s"],
        "grid_flight_s": grid_t,
        "timed_ok": s.timed_check.ok,
    }


def scenario_paths(n: int):
    occ = load_3dmap(SCEN.with_name("Simple.3dmap"))
    scen = sorted(load_3dscen(SCEN, shape=occ.shape), key=lambda s: s.optimal_cost)
    pick = scen[len(scen) // 4 :: max(1, (3 * len(scen) // 4) // n)][:n]
    return occ, [(s.start, s.goal) for s in pick]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenarios", type=int, default=16)
    a = ap.parse_args(argv)
    rows = []
    for m, alg in product(
        ["paper-20", "paper-30", "paper-100", "walls-20", "walls-30"],
        ["tgaco", "tgaco-plus", "astar"],
    ):
        r = tj.plan(m, algorithm=alg, seed=0)
        if r.success:
            _, w = prepare_world(m)
            rows.append(row(m, alg, r.path, w.occupancy, w.rule))
    if SCEN.exists():
        occ, ends = scenario_paths(a.scenarios)
        for (s, g), alg in product(ends, ["tgaco-plus", "astar"]):
            r = tj.plan(occ, s, g, algorithm=alg, seed=0)
            if r.success:
                rows.append(row("Simple", alg, r.path, occ, "strict"))
    # smoothing a paper-100 path against planning it, steady
    _, w100 = prepare_world("paper-100")
    plans = [tj.plan("paper-100", seed=s) for s in range(4)]
    plan_s = statistics.median(p.runtime_s for p in plans[1:])
    tj.smooth(plans[0].path, w100.occupancy)
    smooth_s = statistics.median(
        tj.smooth(plans[0].path, w100.occupancy).runtime_s for _ in range(3)
    )
    # a batch of 64 paths on one map in one call
    occ30 = prepare_world("paper-30")[1].occupancy
    starts = np.argwhere(~occ30[:10, :10, :4])
    plans30 = (tj.plan(occ30, tuple(c), (29, 29, 29), algorithm="astar") for c in starts)
    batch = [r.path for r in plans30 if r.success and len(r.path) > 2][:64]
    before = len(spline._COMPILED._programs)
    t0 = time.perf_counter()
    many = tj.smooth_many(batch, occ30)
    batch_s = time.perf_counter() - t0
    turning = [r for r in rows if r["turns"]]
    FIGURES.update(
        rows=rows,
        paths=len(rows),
        turning_paths=len(turning),
        smoothed=sum(r["smoothed"] for r in turning),
        free=sum(r["free"] for r in rows),
        no_more_turning=sum(r["turning"] <= r["grid_turning"] + 1e-9 for r in rows),
        within_v=sum(r["top_speed"] <= V_MAX * (1 + 1e-9) for r in rows),
        flight_ratio=sum(r["flight_s"] for r in rows) / sum(r["grid_flight_s"] for r in rows),
        plan_s=plan_s,
        smooth_s=smooth_s,
        smooth_share=smooth_s / plan_s,
        batch=len(many),
        batch_programs=len(spline._COMPILED._programs) - before,
        batch_s=batch_s,
    )
    f = FIGURES
    print(
        f"{f['paths']} paths ({f['turning_paths']} that turn): {f['smoothed']} of those smoothed; "
        f"{f['free']} collision-free under the dense check; {f['no_more_turning']} turning no more than "
        f"their grid path; {f['within_v']} within v_max; summed flight time **{f['flight_ratio']:.2f}x** "
        f"the grid paths' flown stopping at every corner.\n\n"
        f"Smoothing the paper-100 TGACO path: {smooth_s:.3f} s steady = **{f['smooth_share']:.2f}x** "
        f"its planning ({plan_s:.3f} s). A batch of {f['batch']} paths in one `smooth_many` call: "
        f"{f['batch_programs']} program compiled, {batch_s:.2f} s in all.\n\n"
        "| paths | planner | n | smoothed | spline / rounded | flight s / grid's |\n|---|---|---:|---:|---|---:|"
    )
    for (where, alg), grp in _groups(rows).items():
        kinds = f"{sum(r['curve'] == 'spline' for r in grp)} / {sum(r['curve'] == 'rounded' for r in grp)}"
        ratio = sum(r["flight_s"] for r in grp) / sum(r["grid_flight_s"] for r in grp)
        print(
            f"| {where} | {alg} | {len(grp)} | {sum(r['smoothed'] for r in grp)} | {kinds} | {ratio:.2f} |"
        )
    return 0


def _groups(rows):
    out: dict = {}
    for r in rows:
        out.setdefault(
            ("Simple" if r["where"] == "Simple" else "built-in", r["algorithm"]), []
        ).append(r)
    return out


if __name__ == "__main__":
    from tgaco_jax.experiment.freshness import record_main

    sys.exit(record_main(main, OUT, "experiments/bench_smooth.py", FIGURES))
