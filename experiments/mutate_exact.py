"""Mutation testing of the compiled exact searches (tgaco_jax/exact) against their tests.

    python experiments/mutate_exact.py    # writes experiments/results/mutation-exact.json

mutmut cannot mutate numba kernels: its trampolines are Python code a kernel cannot call.
So each mutant here is one listed change of an equation or a comparison of the kernels,
applied in a scratch git worktree of HEAD (the checkout is never touched), and the kernels'
tests are run against it (numba compiles the mutant anew there). A mutant is killed when a
test fails or the tests pass their time limit (a broken heap or parent link can loop).
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "experiments" / "results" / "mutation-exact.json"
TESTS = [
    "tests/test_exact_kernels.py",
    "tests/test_plus.py",
    "-k",
    "exact or heap or store or cap or field or search",
]
#: (name, module, the text, its mutant): each text occurs once in its module
MUTANTS = [
    ("heap: ties in h reversed", "states.py", "        return h1 < h2", "        return h1 > h2"),
    ("heap: a wrong first child", "states.py", "        c = 4 * i + 1", "        c = 4 * i + 2"),
    ("heap: a parent of five", "states.py", "        p = (i - 1) >> 2", "        p = (i - 1) // 5"),
    (
        "store: pages share records",
        "states.py",
        "    return (np.int64(p) << PAGE_BITS) | (s & (PAGE - 1))",
        "    return (np.int64(p) << PAGE_BITS) | (s & (PAGE - 2))",
    ),
    (
        "octile: √2 for √3",
        "states.py",
        "    return _SQRT3 * lo + _SQRT2 * (mid - lo) + (hi - mid)",
        "    return _SQRT2 * lo + _SQRT2 * (mid - lo) + (hi - mid)",
    ),
    (
        "heuristic: the angle bound at 120°",
        "states.py",
        "(ang if ang < 90.0 else 90.0)",
        "(ang if ang < 120.0 else 120.0)",
    ),
    (
        "successor: the direction kept",
        "states.py",
        "            dn = m if by_move else 0",
        "            dn = d if by_move else 0",
    ),
    (
        "goal: any entering move",
        "states.py",
        "            if goal_s < 0 or cur == goal_s:",
        "            if True:",
    ),
    (
        "budget: one state early",
        "states.py",
        "        if expanded == limits[0]:",
        "        if expanded == limits[0] - 1:",
    ),
    (
        "relaxation: ties re-parent",
        "states.py",
        "            if ng < rec[kn, 0]:",
        "            if ng <= rec[kn, 0]:",
    ),
    (
        "field: predecessors by the move itself",
        "field.py",
        "                    if not (word >> opposite[m]) & 1:",
        "                    if not (word >> m) & 1:",
    ),
    (
        "field: every value one bucket late",
        "field.py",
        "(k + (1 if cand < k + 2 else 2)) % 3",
        "(k + (2 if cand < k + 2 else 1)) % 3",
    ),
    (
        "field: the octile's middle",
        "field.py",
        "    mid = ax + ay + az - hi - lo",
        "    mid = ax + ay + az - hi + lo",
    ),
    (
        "field: the pruning bound inclusive of slack",
        "field.py",
        "                    if key > limit:",
        "                    if key > slack:",
    ),
]


def run_mutant(wt: Path, module: str, text: str, mutant: str, timeout: float) -> tuple[str, float]:
    """``(outcome, seconds)`` of the tests against one mutant (restored afterwards)."""
    path = wt / "tgaco_jax" / "exact" / module
    original = path.read_text(encoding="utf-8")
    assert original.count(text) == 1, f"{module}: {text!r} is not there exactly once"
    path.write_text(original.replace(text, mutant), encoding="utf-8")
    t0 = time.perf_counter()
    try:
        p = subprocess.run(
            [sys.executable, "-m", "pytest", *TESTS, "-x", "-q", "-n0", "-p", "no:cacheprovider"],
            cwd=wt,
            capture_output=True,
            text=True,
            timeout=timeout,
            # a fresh numba cache: a kernel's cache is checked against its own file only
            env={**_env(), "PYTHONPATH": str(wt), "NUMBA_CACHE_DIR": tempfile.mkdtemp()},
        )
        outcome = "survived" if p.returncode == 0 else "killed"
    except subprocess.TimeoutExpired:
        outcome = "timeout"
    finally:
        path.write_text(original, encoding="utf-8")
    return outcome, time.perf_counter() - t0


def _env() -> dict:
    import os

    return dict(os.environ)


def main() -> int:
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        wt = Path(tmp) / "wt"
        subprocess.run(
            ["git", "-C", str(ROOT), "worktree", "add", "-q", "--detach", str(wt)], check=True
        )
        try:
            outcome, base_s = run_mutant(wt, "states.py", "_NO_DIR = 26", "_NO_DIR = 26", 600)
            assert outcome == "survived", "the kernels' tests fail on the unmutated code"
            for name, module, text, mutant in MUTANTS:
                outcome, secs = run_mutant(wt, module, text, mutant, max(120.0, 4 * base_s))
                rows.append({"mutant": name, "module": module, "outcome": outcome, "s": secs})
                print(f"{outcome:9s} {secs:6.1f} s  {module}: {name}", flush=True)
        finally:
            subprocess.run(
                ["git", "-C", str(ROOT), "worktree", "remove", "--force", str(wt)], check=False
            )
    killed = sum(r["outcome"] != "survived" for r in rows)
    summary = {"mutants": len(rows), "killed": killed, "score": killed / len(rows)}
    print(summary)
    from tgaco_jax.experiment.freshness import write_record

    write_record(
        OUT,
        {"command": "python experiments/mutate_exact.py", "figures": summary, "mutants": rows},
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
