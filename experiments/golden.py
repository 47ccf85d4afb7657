"""Golden results: what every planner returns on fixed maps and seeds, to pin a refactor.

    python experiments/golden.py --write    # record tests/golden/golden.json
    python experiments/golden.py            # compare the current code with it

The record holds, for tgaco, tgaco-plus, aco, astar and optimal on paper-20, paper-30 and
walls-20 with seeds 0-2, and for one small sweep: success, path, the figures of Eq. (1), the
message and the colonies' per-iteration history (timings are left out: they are not results).
A check prints every difference and exits 1 when there is one.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

import tgaco_jax as tj

GOLDEN = Path(__file__).resolve().parents[1] / "tests" / "golden" / "golden.json"
MAPS = ("paper-20", "paper-30", "walls-20")
ALGORITHMS = ("tgaco", "tgaco-plus", "aco", "astar", "optimal")
SEEDS = (0, 1, 2)
#: extras that are timings or depend on the machine, never results
TIMING_EXTRAS = {"ant_steps_per_s", "traces", "times"}


def _num(v):
    v = float(v)
    return v if math.isfinite(v) else ("inf" if v > 0 else "-inf")


def record(res) -> dict:
    """The result-defining part of a :class:`PlanResult` (no timings)."""
    d = {
        "success": bool(res.success),
        "path": np.asarray(res.path).tolist(),
        "distance": _num(res.distance),
        "total_angle_deg": _num(res.total_angle_deg),
        "turns": int(res.turns),
        "objective": _num(res.objective),
        "message": res.message,
    }
    if res.history is not None:
        d["history"] = {k: [_num(x) for x in np.asarray(v)] for k, v in sorted(res.history.items())}
    extras = {k: v for k, v in res.extras.items() if k not in TIMING_EXTRAS}
    if "refine" in extras:  # the tube refinement's wall time is a timing too
        extras["refine"] = {k: v for k, v in extras["refine"].items() if k != "seconds"}
    d["extras"] = json.loads(json.dumps(extras, default=float))
    return d


def collect(*, plans: bool = True, sweeps: bool = True) -> dict:
    out: dict = {"plans": {}, "sweep": None}
    if plans:
        for m in MAPS:
            for a in ALGORITHMS:
                for s in SEEDS if a not in ("astar", "optimal") else (0,):
                    out["plans"][f"{a}/{m}/{s}"] = record(tj.plan(m, algorithm=a, seed=s))
    if sweeps:
        res = tj.sweep(
            "paper-20",
            params_batch=[{"alpha": 1.0}, {"alpha": 2.0, "rho": 0.3}],
            seeds=[0, 1],
            config={"n_iters": 10},
            progress=False,
        )
        out["sweep"] = [record(r) for r in res.results]
    return out


def fingerprint(golden: dict) -> str:
    """The behaviour fingerprint of a golden record: a hash of every path, figure, history and
    extra, the messages left out (a reworded message is not a change of behaviour)."""
    import hashlib

    def strip(v):
        if isinstance(v, dict):
            return {k: strip(x) for k, x in v.items() if k != "message"}
        if isinstance(v, list):
            return [strip(x) for x in v]
        return v

    body = json.dumps(strip(golden), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(body.encode()).hexdigest()[:16]


def compare(old, new, where="") -> list[str]:
    """Every difference between two records, as ``where: old != new`` lines."""
    if isinstance(old, dict) and isinstance(new, dict):
        diffs = []
        for k in sorted(set(old) | set(new)):
            if k not in old or k not in new:
                diffs.append(f"{where}/{k}: only in {'new' if k in new else 'old'}")
            else:
                diffs += compare(old[k], new[k], f"{where}/{k}")
        return diffs
    if isinstance(old, list) and isinstance(new, list) and len(old) == len(new):
        diffs = []
        for i, (a, b) in enumerate(zip(old, new, strict=True)):
            diffs += compare(a, b, f"{where}[{i}]")
        return diffs[:3] + ([f"{where}: ... {len(diffs) - 3} more"] if len(diffs) > 3 else [])
    return [] if old == new else [f"{where}: {str(old)[:80]} != {str(new)[:80]}"]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help="record the golden file")
    ap.add_argument("--file", type=Path, default=GOLDEN)
    args = ap.parse_args(argv)
    new = collect()
    if args.write:
        args.file.parent.mkdir(parents=True, exist_ok=True)
        args.file.write_text(json.dumps(new, indent=1) + "\n")
        print(f"wrote {args.file}: {len(new['plans'])} plans, {len(new['sweep'])} sweep runs")
        return 0
    diffs = compare(json.loads(args.file.read_text()), new)
    for line in diffs:
        print(line)
    print(f"{len(diffs)} difference(s) against {args.file}")
    return 1 if diffs else 0


if __name__ == "__main__":
    sys.exit(main())
