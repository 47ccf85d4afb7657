"""Which results files are older than the code they measure.

    python experiments/check_results.py        # lists them; exit 1 when one is stale

A results file under ``experiments/results/`` is *stale* when

* a file it depends on — the script that writes it, the shared report helpers, the configs
  it reads — was changed by a later commit than the last one that wrote the results file, or
  has uncommitted changes now; or
* the package ``tgaco_jax/`` changed since and its *behaviour* changed with it: the behaviour
  fingerprint (:func:`golden.fingerprint`: every planner's paths, figures and histories on the
  golden maps and seeds, messages left out) of the code now differs from the one recorded in
  ``tests/golden/golden.json`` at the commit that wrote the results file. A comment, a
  refactor or a reworded message costs no regeneration.

Each line names the results file, the commit that wrote it, and what changed since. Rerun the
named command to bring it up to date. The fingerprint of the code now is computed only when
the package changed after some results file (about 30 s: ``golden.collect()``).
"""

from __future__ import annotations

import fnmatch
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: Results files (globs under experiments/results) -> what they depend on (paths or globs in
#: the repository) and the command that writes them.
PRODUCERS: dict[str, tuple[tuple[str, ...], str]] = {
    "ablation.*": (
        ("experiments/ablation.py", "configs/ablation.toml"),
        "python experiments/ablation.py",
    ),
    "figures/ablation_*": (("experiments/ablation.py",), "python experiments/ablation.py"),
    "compare.*": (("experiments/compare.py",), "python experiments/compare.py"),
    "figures/compare_*": (("experiments/compare.py",), "python experiments/compare.py"),
    "table[12].*": (
        ("experiments/paper_tables.py", "configs/table1.toml", "configs/table2.toml"),
        "python experiments/paper_tables.py",
    ),
    "figures/table1_*": (("experiments/paper_tables.py",), "python experiments/paper_tables.py"),
    "tune.*": (("configs/tune.toml",), "tgaco tune --config configs/tune.toml --out DIR"),
    "figures/tune_*": (("configs/tune.toml",), "tgaco tune --config configs/tune.toml --out DIR"),
    "scale.json": (("experiments/bench_scale.py",), "python experiments/bench_scale.py"),
    "peer.json": (
        ("experiments/bench_peer.py", "experiments/numba_tgaco.py"),
        "python experiments/bench_peer.py",
    ),
    "real_maps.*": (("experiments/real_maps.py",), "python experiments/real_maps.py"),
    "mechanisms.*": (("experiments/mechanisms.py",), "python experiments/mechanisms.py"),
    "figures/target_guidance.png": (
        ("experiments/mechanisms.py",),
        "python experiments/mechanisms.py",
    ),
    "dead_marks.*": (("experiments/dead_marks.py",), "python experiments/dead_marks.py"),
    "attitude.*": (("experiments/attitude.py",), "python experiments/attitude.py"),
    "open/*": (
        ("experiments/compare.py", "configs/compare_open_*.toml"),
        "python experiments/compare.py --configs configs/compare_open_20.toml "
        "configs/compare_open_30.toml --out experiments/results/open",
    ),
    "rad/compare.*": (
        ("experiments/compare.py", "configs/compare_*.toml"),
        "python experiments/compare.py --configs configs/compare_20.toml configs/compare_30.toml "
        "configs/compare_open_20.toml configs/compare_open_30.toml --angle-unit rad "
        "--out experiments/results/rad",
    ),
    "rad/figures/compare_*": (
        ("experiments/compare.py", "configs/compare_*.toml"),
        "python experiments/compare.py ... --angle-unit rad --out experiments/results/rad",
    ),
    "rad/table2.*": (
        ("experiments/paper_tables.py", "configs/table2.toml"),
        "python experiments/paper_tables.py --angle-unit rad",
    ),
    "rad/ablation.*": (
        ("experiments/ablation.py", "configs/ablation.toml"),
        "python experiments/ablation.py --angle-unit rad",
    ),
    "rad/figures/ablation_*": (
        ("experiments/ablation.py",),
        "python experiments/ablation.py --angle-unit rad",
    ),
}
#: Figures (globs) -> the record their run writes beside them: a figure redrawn the same to
#: the byte leaves no commit of its own, so its run's commit is its record's.
RECORDS: dict[str, str] = {
    "figures/compare_*": "compare.json",
    "figures/ablation_*": "ablation.json",
    "figures/table1_*": "table1.json",
    "figures/target_guidance.png": "mechanisms.json",
    "figures/tune_*": "tune.json",
    "open/figures/*": "open/compare.json",
    "rad/figures/compare_*": "rad/compare.json",
    "rad/figures/ablation_*": "rad/ablation.json",
}
#: What every results file depends on besides its own producer (the package is checked by
#: its behaviour instead: :data:`PACKAGE`).
COMMON = ("experiments/_report.py",)
#: The package whose changes count only when they change its behaviour fingerprint.
PACKAGE = "tgaco_jax"
GOLDEN = "tests/golden/golden.json"


def golden_fingerprint(root: Path, commit: str | None) -> str | None:
    """The behaviour fingerprint of the golden record at ``commit`` (``None``: of the code as
    it is now, computed by running the planners), ``None`` where there is no record."""
    import json

    sys.path.insert(0, str(root / "experiments"))
    try:
        import golden
    finally:
        sys.path.pop(0)
    if commit is None:
        return golden.fingerprint(golden.collect())
    try:
        text = _git("show", f"{commit}:{GOLDEN}", root=root)
    except subprocess.CalledProcessError:
        return None
    return golden.fingerprint(json.loads(text))


def _git(*args: str, root: Path = ROOT) -> str:
    return subprocess.run(
        ["git", "-C", str(root), *args], capture_output=True, text=True, check=True
    ).stdout.strip()


def last_change(paths, root: Path = ROOT) -> tuple[int, str, str]:
    """``(commit time, short commit, file)`` of the newest commit touching ``paths`` (0 and ""
    when none); uncommitted changes count as newer than any commit (``sys.maxsize``)."""
    paths = [p for p in paths if (root / p).exists()]
    if not paths:
        return 0, "", ""
    dirty = _git("status", "--porcelain", "--untracked-files=no", "--", *paths, root=root)
    if dirty:
        return sys.maxsize, "uncommitted", dirty.splitlines()[0].split(maxsplit=1)[-1]
    out = _git("log", "-1", "--format=%ct %h", "--name-only", "--", *paths, root=root)
    if not out:
        return 0, "", ""
    head, *files = out.splitlines()
    t, h = head.split()
    touched = [
        f for f in files if f and any(f == p or f.startswith(p.rstrip("/") + "/") for p in paths)
    ]
    return int(t), h, touched[0] if touched else ""


def _newer(a: str, b: str, root: Path) -> bool:
    """Whether commit ``a`` comes after commit ``b`` in the history (``b`` empty: always)."""
    if not b:
        return True
    return a != b and int(_git("rev-list", "--count", f"{b}..{a}", root=root)) > 0


def stale_results(
    root: Path = ROOT,
    producers=PRODUCERS,
    common=COMMON,
    records=RECORDS,
    package: str | None = PACKAGE,
    behaviour=golden_fingerprint,
) -> list[str]:
    """One line a stale results file (see the module docstring); empty when all are current.

    ``package``: the folder checked by behaviour, with ``behaviour(root, commit)`` the
    fingerprint at a commit (``None``: now); ``None`` checks no package."""
    results = root / "experiments" / "results"
    lines = []
    now: list[str | None] = []  # the fingerprint of the code now, computed once when needed
    for f in sorted(p for p in results.rglob("*") if p.is_file()):
        rel = f.relative_to(results).as_posix()
        match = next((v for k, v in producers.items() if fnmatch.fnmatch(rel, k)), None)
        if match is None:
            lines.append(f"{rel}: no producer known (add it to PRODUCERS)")
            continue
        deps, command = match
        written = [f.relative_to(root).as_posix()]
        record = next((r for k, r in records.items() if fnmatch.fnmatch(rel, k)), None)
        if record is not None and (results / record).is_file():
            written.append((results / record).relative_to(root).as_posix())
        t_res, h_res, _ = last_change(written, root)
        t_dep, h_dep, what = last_change([*deps, *common], root)  # by commit order, not time
        if t_res == sys.maxsize:
            continue  # rewritten in the working tree just now: newer than anything committed
        if t_dep == sys.maxsize or (h_dep and _newer(h_dep, h_res, root)):
            lines.append(
                f"{rel}: written at {h_res or 'no commit'}, but {what} changed since "
                f"({h_dep}); rerun: {command}"
            )
            continue
        if package is None:
            continue
        t_pkg, h_pkg, what = last_change([package], root)
        if not (t_pkg == sys.maxsize or (h_pkg and _newer(h_pkg, h_res, root))):
            continue  # the package has not changed since the results were written
        then = behaviour(root, h_res) if h_res else None
        if not now:
            now.append(behaviour(root, None))
        if then is None or then != now[0]:
            lines.append(
                f"{rel}: written at {h_res or 'no commit'}, but the behaviour of {package} "
                f"changed since (fingerprint {then} then, {now[0]} now; {what} changed at "
                f"{h_pkg}); rerun: {command}"
            )
    return lines


def main(argv=None) -> int:
    lines = stale_results()
    print("\n".join(lines) if lines else "every results file is current")
    return 1 if lines else 0


if __name__ == "__main__":
    sys.exit(main())
