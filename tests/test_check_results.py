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
    assert cr.stale_results(repo, producers, ("tgaco_jax",)) == []
    (repo / "tgaco_jax" / "engine.py").write_text("x = 2.0\n")  # uncommitted: stale already
    (line,) = cr.stale_results(repo, producers, ("tgaco_jax",))
    assert "bench.json" in line and "uncommitted" in line
    _commit(repo, "engine change")
    (line,) = cr.stale_results(repo, producers, ("tgaco_jax",))
    assert "tgaco_jax/engine.py changed since" in line and "python experiments/bench.py" in line
    (repo / "experiments" / "results" / "other.md").write_text("?\n")
    _commit(repo, "unknown file")
    assert any("other.md: no producer known" in x for x in cr.stale_results(repo, producers, ()))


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
    assert len(cr.stale_results(repo, producers, ("tgaco_jax",), records)) == 2
    (res / "run.json").write_text('{"t": 2}\n')  # the run again: the figure came out the same
    _commit(repo, "second run")
    assert cr.stale_results(repo, producers, ("tgaco_jax",), records) == []
    assert len(cr.stale_results(repo, producers, ("tgaco_jax",), {})) == 1  # without the record
