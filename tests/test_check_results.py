"""experiments/check_results.py: a results file is stale once what it depends on changed later."""

from __future__ import annotations

import importlib.util
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _load():
    spec = importlib.util.spec_from_file_location(
        "check_results", ROOT / "experiments" / "check_results.py"
    )
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _commit(repo: Path, msg: str) -> None:
    subprocess.run(["git", "-C", str(repo), "add", "-A"], check=True)
    subprocess.run(
        ["git", "-C", str(repo), "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", msg],
        check=True,
    )


def test_a_results_file_is_stale_after_its_code_changes(tmp_path):
    if shutil.which("git") is None:
        pytest.skip("git is not installed: no history to compare")
    cr = _load()
    repo = tmp_path / "r"
    (repo / "tgaco_jax").mkdir(parents=True)
    (repo / "experiments" / "results").mkdir(parents=True)
    subprocess.run(["git", "init", "-q", str(repo)], check=True)
    (repo / "tgaco_jax" / "engine.py").write_text("x = 1\n")
    (repo / "experiments" / "bench.py").write_text("print(1)\n")
    _commit(repo, "code")
    (repo / "experiments" / "results" / "bench.json").write_text("{}\n")
    _commit(repo, "results")
    producers = {"bench.json": (("experiments/bench.py",), "python experiments/bench.py")}
    assert cr.stale_results(repo, producers, ("tgaco_jax",), package=None) == []
    (repo / "tgaco_jax" / "engine.py").write_text("x = 2.0\n")  # uncommitted: stale already
    (line,) = cr.stale_results(repo, producers, ("tgaco_jax",), package=None)
    assert "bench.json" in line and "uncommitted" in line
    _commit(repo, "engine change")
    (line,) = cr.stale_results(repo, producers, ("tgaco_jax",), package=None)
    assert "tgaco_jax/engine.py changed since" in line and "python experiments/bench.py" in line
    (repo / "experiments" / "results" / "other.md").write_text("?\n")
    _commit(repo, "unknown file")
    assert any(
        "other.md: no producer known" in x
        for x in cr.stale_results(repo, producers, (), package=None)
    )


def test_a_figure_redrawn_unchanged_counts_from_its_record(tmp_path):
    """A figure whose bytes did not change has no newer commit; its run's record (the JSON
    written beside it) says when it was made."""
    if shutil.which("git") is None:
        pytest.skip("git is not installed: no history to compare")
    cr = _load()
    repo = tmp_path / "r"
    res = repo / "experiments" / "results"
    (res / "figures").mkdir(parents=True)
    (repo / "tgaco_jax").mkdir()
    subprocess.run(["git", "init", "-q", str(repo)], check=True)
    (repo / "tgaco_jax" / "engine.py").write_text("x = 1\n")
    (res / "run.json").write_text('{"t": 1}\n')
    (res / "figures" / "run_a.png").write_text("png\n")
    _commit(repo, "first run")
    (repo / "tgaco_jax" / "engine.py").write_text("x = 2\n")
    _commit(repo, "engine change")
    producers = {"run.json": ((), "run"), "figures/run_*": ((), "run")}
    records = {"figures/run_*": "run.json"}
    assert len(cr.stale_results(repo, producers, ("tgaco_jax",), records, package=None)) == 2
    (res / "run.json").write_text('{"t": 2}\n')  # the run again: the figure came out the same
    _commit(repo, "second run")
    assert cr.stale_results(repo, producers, ("tgaco_jax",), records, package=None) == []
    assert (
        len(cr.stale_results(repo, producers, ("tgaco_jax",), {}, package=None)) == 1
    )  # without the record


def test_a_package_change_counts_only_when_it_changes_the_behaviour(tmp_path):
    """A comment in the package keeps a results file current (same fingerprint); a change
    of behaviour (another fingerprint) makes it stale, and the fingerprint of the code now is
    computed once for all files."""
    if shutil.which("git") is None:
        pytest.skip("git is not installed: no history to compare")
    cr = _load()
    repo = tmp_path / "r"
    res = repo / "experiments" / "results"
    res.mkdir(parents=True)
    (repo / "tgaco_jax").mkdir()
    subprocess.run(["git", "init", "-q", str(repo)], check=True)
    (repo / "tgaco_jax" / "walk.py").write_text("x = 1\n")
    _commit(repo, "code")
    (res / "a.json").write_text("{}\n")
    (res / "b.json").write_text("{}\n")
    _commit(repo, "results")
    producers = {"*.json": ((), "run")}
    (repo / "tgaco_jax" / "walk.py").write_text("x = 1  # a comment\n")
    _commit(repo, "comment")
    calls = []

    def same(root, commit):
        calls.append(commit)
        return "f1"

    assert cr.stale_results(repo, producers, (), behaviour=same) == []
    assert calls.count(None) == 1 and len(calls) == 3  # a.json's and b.json's commit, and now
    lines = cr.stale_results(
        repo, producers, (), behaviour=lambda root, c: "f2" if c is None else "f1"
    )
    assert len(lines) == 2 and all("the behaviour of tgaco_jax changed" in x for x in lines)


def test_the_fingerprint_leaves_out_messages_only():
    """golden.fingerprint: a reworded message keeps it, a changed figure changes it."""
    import sys

    sys.path.insert(0, str(ROOT / "experiments"))
    try:
        import golden
    finally:
        sys.path.pop(0)
    rec = {"plans": {"a": {"message": "x", "distance": 1.0, "path": [[0, 0, 0]]}}}
    other = {"plans": {"a": {"message": "y", "distance": 1.0, "path": [[0, 0, 0]]}}}
    moved = {"plans": {"a": {"message": "x", "distance": 1.5, "path": [[0, 0, 0]]}}}
    assert golden.fingerprint(rec) == golden.fingerprint(other) != golden.fingerprint(moved)
