"""Compile once: the compile time of ``tgaco plan`` in new processes, cold, from the
persistent cache, and for a map of another shape in the same size class.

    python experiments/bench_cache.py [--map paper-30] [--classes paper-20,paper-30,paper-100]

Runs ``tgaco plan --map MAP --json OUT`` three times in fresh processes sharing one empty
persistent-cache folder (``JAX_COMPILATION_CACHE_DIR``): the first compiles and fills the
cache, the next load from it; once more with the cache off (``TGACO_COMPILATION_CACHE=0``).
For each map of ``--classes``, in a new empty cache: the map (a cold compile), then in a new
process a map of another shape of its size class (the map cut or padded to it, corners
free): one program serves both, so the second loads it from the cache.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from itertools import product
from pathlib import Path

import numpy as np

#: the results file (BENCHMARKS.md renders it) and the figures main() fills for it
OUT = Path(__file__).resolve().parent / "results" / "cache.json"
FIGURES: dict = {}


def _plan(map_name: str, env: dict, out: Path) -> dict:
    t0 = time.perf_counter()
    subprocess.run(
        [sys.executable, "-m", "tgaco_jax.cli", "plan", "--map", map_name, "--json", str(out)],
        env=env,
        check=True,
        capture_output=True,
    )
    wall = time.perf_counter() - t0
    d = json.loads(out.read_text())
    return {"compile_s": d["compile_s"], "wall_s": wall}


def _neighbour(name: str, folder: Path) -> tuple[str, tuple, tuple]:
    """A .npy map of another shape in the class of built-in ``name``: ``(file, shape, class)``."""
    from tgaco_jax.maps import load_map
    from tgaco_jax.sizes import size_of

    occ = np.asarray(load_map(name).occupancy, bool)
    size = size_of(occ.shape)
    near = [
        tuple(s + d for s, d in zip(occ.shape, ds, strict=True))
        for ds in product(*[range(-3, 4)] * 3)
    ]
    shape = max((s for s in near if size_of(s) == size), key=lambda s: abs(np.prod(s) - occ.size))
    new = np.zeros(shape, bool)
    common = tuple(slice(0, min(a, b)) for a, b in zip(shape, occ.shape, strict=True))
    new[common] = occ[common]
    new[0, 0, 0] = new[-1, -1, -1] = False
    np.save(folder / f"{name}-near.npy", new)
    return str(folder / f"{name}-near.npy"), shape, tuple(size)


def _classes(names: list[str]) -> list[dict]:
    rows = []
    for name in names:
        with tempfile.TemporaryDirectory() as tmp:
            env = dict(os.environ, JAX_COMPILATION_CACHE_DIR=str(Path(tmp) / "cache"))
            file, shape, size = _neighbour(name, Path(tmp))
            cold = _plan(name, env, Path(tmp) / "a.json")
            near = _plan(file, env, Path(tmp) / "b.json")
        rows.append(
            {
                "map": name,
                "other_shape": list(shape),
                "class": list(size),
                "cold_s": cold["compile_s"],
                "other_s": near["compile_s"],
            }
        )
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--map", default="paper-30")
    ap.add_argument("--classes", default="paper-20,paper-30,paper-100")
    a = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, JAX_COMPILATION_CACHE_DIR=str(Path(tmp) / "cache"))
        runs = [_plan(a.map, env, Path(tmp) / f"r{i}.json") for i in range(3)]
        off = _plan(a.map, dict(os.environ, TGACO_COMPILATION_CACHE="0"), Path(tmp) / "off.json")
    first, later = runs[0]["compile_s"], min(r["compile_s"] for r in runs[1:])
    rows = _classes(a.classes.split(",")) if a.classes else []
    FIGURES.update(
        first_s=first, cached_s=later, share=later / first, off_s=off["compile_s"], classes=rows
    )
    print(
        f"`tgaco plan --map {a.map}` in new processes: compile {first:.2f} s the first time "
        f"(wall {runs[0]['wall_s']:.1f} s), {later:.2f} s from the cache (wall "
        f"{min(r['wall_s'] for r in runs[1:]):.1f} s) = **{100 * later / first:.0f} %** of the "
        f"first; with the cache off {off['compile_s']:.2f} s.\n\n"
        "| map | size class (cells, steps) | cold compile s | another shape of the class | its compile s |\n"
        "|---|---|---:|---|---:|"
    )
    for r in rows:
        print(
            f"| {r['map']} | {r['class'][0]:,}, {r['class'][1]} | {r['cold_s']:.2f} | "
            f"{'x'.join(map(str, r['other_shape']))} | {r['other_s']:.2f} |"
        )
    return 0


if __name__ == "__main__":
    from tgaco_jax.experiment.freshness import record_main

    sys.exit(record_main(main, OUT, "experiments/bench_cache.py", FIGURES))
