"""The Table 1 sweep (150 runs) on a local Ray cluster of two workers vs in this process.

    python experiments/bench_ray.py [--workers 2]

Needs the ``cluster`` extra (Ray). Both sweeps compile first (an untimed warm-up; a Ray
worker compiles in its own process, so its first chunk carries it — the warm-up runs one
chunk per worker) and the records are checked equal. Prints a line for BENCHMARKS.md.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args(argv)
    from tgaco_jax.batch import load_sweep_config, sweep
    from tgaco_jax.batch.cluster import ray_available

    if not ray_available():
        print('Ray is not installed: pip install -e ".[cluster]"', file=sys.stderr)
        return 2
    import ray

    spec = load_sweep_config(ROOT / "configs" / "table1.toml")
    ray.init(num_cpus=a.workers, include_dashboard=False, log_to_driver=False)
    sweep(spec.map, params_batch=spec, progress=False)  # compile here
    sweep(spec.map, params_batch=spec, progress=False, executor="ray")  # and in the workers
    t0 = time.perf_counter()
    local = sweep(spec.map, params_batch=spec, progress=False)
    t_local = time.perf_counter() - t0
    t0 = time.perf_counter()
    on_ray = sweep(spec.map, params_batch=spec, progress=False, executor="ray")
    t_ray = time.perf_counter() - t0
    same = all(
        x.objective == y.objective and (x.path == y.path).all()
        for x, y in zip(local.results, on_ray.results, strict=True)
    )
    print(
        f"Table 1 sweep ({spec.n_runs} runs, {local.n_chunks} chunks): in this process (1 CPU "
        f"device) {t_local:.1f} s, on a local Ray cluster of {a.workers} workers {t_ray:.1f} s "
        f"= **{t_local / t_ray:.2f}x**; same results: {same}."
    )
    ray.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
