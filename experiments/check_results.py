"""Whether every results file is current and every document says what its results say.

    python experiments/check_results.py           # exit 1 on a stale results file or a document that differs
    python experiments/check_results.py --write   # render the documents (and the reports) again

A results file is current when it was written from a clean checkout, the behaviour
fingerprint it records is the code's now, and its producer's inputs (its experiment file,
its script) are what they were at its commit (``tgaco_jax.experiment.freshness``): a comment
or a refactor of the package costs no regeneration. Every figure of README.md, BENCHMARKS.md,
TESTING.md and docs/ sits in a marker naming its results file and is rendered from it
(``tgaco_jax.experiment.render``): a hand-edited figure fails this check.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # the checkout's package, installed or not

from tgaco_jax.experiment.fingerprint import behaviour_fingerprint, fingerprint  # noqa: E402
from tgaco_jax.experiment.freshness import (  # noqa: E402
    Producer,
    records,
    rerender,
    stale_documents,
    stale_results,
)

RESULTS = ROOT / "experiments" / "results"
DOCUMENTS = ("README.md", "BENCHMARKS.md", "TESTING.md", "docs/*.md")
_BENCH = "python experiments/{0}.py"
PRODUCERS = (
    Producer(
        "*/results.json",
        ("tgaco_jax/configs/exp-{dir}.toml",),
        "tgaco experiment exp-{dir} --out experiments/results/{dir}",
    ),
    Producer(
        "peer.json",
        ("experiments/bench_peer.py", "experiments/numba_tgaco.py"),
        _BENCH.format("bench_peer"),
    ),
    *(
        Producer(f"{n}.json", (f"experiments/bench_{n}.py",), _BENCH.format(f"bench_{n}"))
        for n in ("scale", "plan", "sweep", "many", "exact", "cache", "smooth")
    ),
    Producer(
        "walk.json", ("experiments/profile_walk.py",), "python experiments/profile_walk.py --record"
    ),
    Producer("quickstart.json", ("experiments/quickstart.py",), _BENCH.format("quickstart")),
    Producer("mutation.json", ("experiments/mutation.py",), _BENCH.format("mutation")),
    Producer(
        "mutation-exact.json",
        ("experiments/mutate_exact.py",),
        "python experiments/mutate_exact.py",
    ),
)


def code_fingerprint() -> str:
    """The behaviour fingerprint of the code (its planners run once a source version); where
    JAX is not installed, that of the pinned golden record, which the suite holds the code to."""
    try:
        return behaviour_fingerprint()
    except ImportError as e:
        import json

        print(f"({e.name} is not installed: the code's fingerprint is the pinned golden record's)")
        return fingerprint(json.loads((ROOT / "tests" / "golden" / "golden.json").read_text()))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help="render the documents and reports again")
    args = ap.parse_args(argv)
    if args.write:
        rerender(RESULTS, records(RESULTS, PRODUCERS))
        stale_documents(ROOT, RESULTS, DOCUMENTS, write=True)
    lines = stale_results(ROOT, RESULTS, PRODUCERS, behaviour=code_fingerprint)
    lines += stale_documents(ROOT, RESULTS, DOCUMENTS)
    print(
        "\n".join(lines)
        if lines
        else "every results file is current; every document is what its results say"
    )
    return 1 if lines else 0


if __name__ == "__main__":
    sys.exit(main())
