"""Where a walk's time goes: one compiled walk of a colony, timed and profiled kernel by kernel.

    python experiments/profile_walk.py [--map paper-100] [--ants 50] [--reps 60]
        [--split | --both] [--draws jax.random] [--profile 30]
    python experiments/profile_walk.py --record   # walk.json: --both on three colonies

Runs faithful TGACO for ``--iteration`` iterations to get a colony with pheromone, then
times its next walk alone (compiled once; the minimum and quartile of ``--reps`` calls) and
prints the time a lane-step (an ant's step slot), the share of useful lane-steps and how many
kernels XLA split over threads (``outer_dimension_partitions``). ``--split`` compiles as XLA
does by default, else the script opts in to :func:`tgaco_jax.serial.serial_kernels` (one
core, no split); ``--both`` times the two in alternating blocks of 5 calls. ``--draws jax.random`` draws through
``jax.random`` (the same numbers); ``--profile N`` prints the N costliest kernels of a step
(JAX's profiler, about 0.25 µs of its own a kernel). Equal checksums, equal walks.
"""

from __future__ import annotations

import argparse
import collections
import glob
import gzip
import json
import os
import re
import sys
import tempfile
import time

import numpy as np

#: A kernel that XLA split into parallel tasks (an empty list means none).
SPLIT = r'"outer_dimension_partitions":\["'
#: ``--record``: the colonies timed both ways, and the figures of walk.json
CASES = (("paper-20", 50), ("paper-100", 50), ("paper-30", 1000))
FIGURES: dict = {}


def _compile(walk_fn, call, split: bool):
    """The walk compiled as XLA does by default (``split``) or for one core (opted in)."""
    import jax

    from tgaco_jax import serial

    if split:
        return jax.jit(walk_fn).lower(*call).compile()
    os.environ["TGACO_SERIAL_KERNELS"] = "1"  # this script opts in (tgaco_jax.serial)
    try:
        with serial.serial_kernels():
            return jax.jit(walk_fn).lower(*call).compile(serial.compiler_options())
    finally:
        del os.environ["TGACO_SERIAL_KERNELS"]


def _record(reps: int) -> int:
    """walk.json: every colony of :data:`CASES` timed both ways."""
    for name, ants in CASES:
        main(["--map", name, "--ants", str(ants), "--reps", str(reps), "--both"])
    return 0


def _kernel_table(walk, args, steps_per_walk: int, top: int, hlo: str) -> list[str]:
    """The ``top`` kernels by time a step, from one profiled trace of 5 walks."""
    import jax

    with tempfile.TemporaryDirectory() as d:
        with jax.profiler.trace(d, create_perfetto_trace=True):
            for _ in range(5):
                jax.block_until_ready(walk(*args))
        trace = glob.glob(f"{d}/**/*.trace.json.gz", recursive=True)[0]
        events = json.load(gzip.open(trace))["traceEvents"]
    total: collections.Counter = collections.Counter()
    calls: collections.Counter = collections.Counter()
    for e in events:
        if e.get("ph") == "X" and not e["name"].startswith(("end:", "$")):
            total[e["name"]] += e.get("dur", 0)
            calls[e["name"]] += 1
    per_step = [(v, k) for k, v in total.items() if calls[k] // 5 == steps_per_walk]
    rows = [f"kernels a step: {len(per_step)}; the {top} costliest (µs a step, profiled):"]
    for v, k in sorted(per_step, reverse=True)[:top]:
        m = re.search(r"%" + re.escape(k) + r" = (\S+) .*?op_name=\"([^\"]*)\"", hlo)
        what = f"{m.group(1)}  {m.group(2).split('/')[-1]}" if m else ""
        rows.append(f"  {v / 5 / steps_per_walk:7.2f}  {k:36s} {what}")
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--map", default="paper-100")
    ap.add_argument("--ants", type=int, default=50)
    ap.add_argument("--iteration", type=int, default=10)
    ap.add_argument("--reps", type=int, default=60)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--split", action="store_true", help="compile as XLA does by default")
    ap.add_argument("--both", action="store_true", help="time both compilations, block by block")
    ap.add_argument("--record", action="store_true", help="write walk.json (every case, --both)")
    ap.add_argument("--draws", choices=("fused", "jax.random"), default="fused")
    ap.add_argument("--profile", type=int, default=0, metavar="N")
    args = ap.parse_args(argv)
    if args.record:
        return _record(args.reps)

    import jax

    from tgaco_jax.api import prepare_world
    from tgaco_jax.engine import colony as C
    from tgaco_jax.engine import draws
    from tgaco_jax.engine import walk as W
    from tgaco_jax.engine.ant import make_tables
    from tgaco_jax.engine.choice import make_choice
    from tgaco_jax.params import resolve
    from tgaco_jax.planners.colony import device_world

    if args.draws == "jax.random":  # the same numbers through jax.random (read when traced)
        W.walk_uniforms = draws.walk_uniforms_reference
    _, world = prepare_world(args.map)
    cfg, params, prob = resolve("tgaco", None, {"n_ants": args.ants}, None)
    dev, pd = device_world(world), prob.device()
    col = C.make_colony(cfg, dev.size)
    step, s = (
        jax.jit(col.step(dev, pd, params)),
        col.init(jax.random.key(args.seed), dev, pd, params),
    )
    for _ in range(args.iteration):
        s, _ = step(s)
    tab, ch, log_table = (
        make_tables(dev.legal, dev.goal, pd, dims=dev.dims, budget=C.walk_budget(cfg, dev.dims)),
        make_choice(params, col.plugins),
        col.log_table,
    )

    def walk_fn(key, ants, tau):
        return W.walk_colony(
            key, ants, tab, ch, tau, col.plugins, col.n_steps, cfg.chunk, log_table
        )

    call = (jax.random.fold_in(s.key, s.t), s.ants, s.tau)
    walks = {
        sp: _compile(walk_fn, call, sp) for sp in ((False, True) if args.both else (args.split,))
    }
    times: dict = {sp: [] for sp in walks}
    for _ in range(-(-args.reps // 5)):  # blocks of 5 calls, variant after variant: a
        for sp, walk in walks.items():  # split walk's threads stay awake within a block
            for _ in range(5):
                t0 = time.perf_counter()
                jax.block_until_ready(walk(*call))
                times[sp].append(time.perf_counter() - t0)
    for sp, walk in walks.items():
        hlo = walk.as_text()
        ants = jax.block_until_ready(walk(*call))
        steps = np.asarray(ants.steps)
        chunks = -(-int(steps.max()) // cfg.chunk)
        lanes = args.ants * chunks * cfg.chunk
        checksum = int(np.asarray(ants.stack).astype(np.int64).sum()) ^ int(steps.sum())
        t = np.sort(times[sp])
        variant = f"{'split' if sp else 'one core'}, draws {args.draws}, log table {log_table}"
        print(
            f"{args.map}, {args.ants} ants, the walk of iteration {args.iteration} ({variant}): "
            f"min {t[0] * 1e3:.3f} ms, quartile {t[len(t) // 4] * 1e3:.3f} ms; "
            f"{t[0] / lanes * 1e9:.0f} ns a lane-step; useful steps {steps.sum()} of {lanes} "
            f"lane-steps ({steps.sum() / lanes:.0%}); split kernels in the program: "
            f"{len(re.findall(SPLIT, hlo))}; checksum {checksum}"
        )
        if args.profile:
            print("\n".join(_kernel_table(walk, call, chunks * cfg.chunk, args.profile, hlo)))
    if args.both:
        one, split = min(times[False]), min(times[True])
        FIGURES[f"{args.map}:{args.ants}"] = dict(one_ms=1e3 * one, split_ms=1e3 * split)
        FIGURES[f"{args.map}:{args.ants}"]["ratio"] = split / one
        print(f"split / one core: {split / one:.2f}x\n")
    return 0


if __name__ == "__main__":
    if "--record" in sys.argv:
        from tgaco_jax.experiment.freshness import record_main

        OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "results", "walk.json")
        sys.exit(record_main(main, OUT, "experiments/profile_walk.py", FIGURES))
    sys.exit(main())
