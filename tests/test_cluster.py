"""Sweeps on Ray (the optional ``cluster`` extra): a local Ray cluster of two workers runs the
chunks; records, store and resume are exactly those of a local sweep."""

from __future__ import annotations

import json

import numpy as np
import pytest
from _maps import SMALL_SWEEP_TOML

import tgaco_jax as tj
from tgaco_jax.batch.cluster import ray_available
from tgaco_jax.cli import main

# Ray starts its workers by fork + exec from this (JAX-threaded) process: exec follows at once
pytestmark = pytest.mark.filterwarnings("ignore:os.fork:RuntimeWarning")

KW = dict(
    params_batch=[{"beta": 3.0}, {"beta": 9.0}],
    seeds=[0, 1, 2],
    config={"n_ants": 5, "n_iters": 3},
    progress=False,
    budget_mb=4.0,  # small chunks: several tasks
)


TIMINGS = ("runtime_s", "compile_s", "digest")  # timings (and the digest, which covers them)


def _runs(folder):
    """The stored records by (set, seed), their timings left out (they are not results)."""
    out = {}
    for f in sorted(folder.glob("runs_*.json")):
        for r in json.loads(f.read_text())["runs"]:
            r = {k: v for k, v in r.items() if k not in TIMINGS}
            r["extras"] = {k: v for k, v in r["extras"].items() if k != "ant_steps_per_s"}
            out[(r["set"], r["seed"])] = r
    return out


@pytest.fixture(scope="module")
def ray_cluster():
    if not ray_available():
        pytest.skip('Ray is not installed (pip install -e ".[cluster]"): no cluster to run on')
    import ray

    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)  # two workers
    yield ray
    ray.shutdown()


def test_ray_sweep_equals_the_local_sweep_and_resumes(ray_cluster, tmp_path):
    """Every record of a Ray sweep is the local sweep's (same store files, same fingerprint);
    a resume on Ray after a lost chunk reruns only that chunk and gives the same records."""
    local = tj.sweep("paper-20", out_dir=tmp_path / "local", **KW)
    on_ray = tj.sweep("paper-20", out_dir=tmp_path / "ray", executor="ray", **KW)
    assert on_ray.n_chunks == local.n_chunks > 1
    for a, b in zip(local.results, on_ray.results, strict=True):
        assert a.objective == b.objective
        np.testing.assert_array_equal(a.path, b.path)
    want = _runs(tmp_path / "local")
    assert _runs(tmp_path / "ray") == want
    # lose one chunk, resume on Ray: the same records again
    chunks = sorted((tmp_path / "ray").glob("runs_*.json"))
    chunks[1].unlink()
    again = tj.sweep("paper-20", out_dir=tmp_path / "ray", executor="ray", resume=True, **KW)
    assert _runs(tmp_path / "ray") == want
    assert [r.objective for r in again.results] == [r.objective for r in local.results]


def test_cli_sweep_on_ray(ray_cluster, tmp_path, capsys):
    """`tgaco sweep --executor ray` runs and writes its summary like a local sweep."""
    f = tmp_path / "s.toml"
    f.write_text(SMALL_SWEEP_TOML)
    out = tmp_path / "out"
    args = ["sweep", "--config", str(f), "--out", str(out), "--no-progress", "--executor", "ray"]
    assert main(args) == 0
    assert "beta=9" in (out / "summary.md").read_text()


def test_cli_address_without_ray_executor_is_one_line(tmp_path, capsys):
    """--address belongs to --executor ray: otherwise exit 2 with one line (no Ray needed)."""
    f = tmp_path / "s.toml"
    f.write_text('map = "paper-20"\nseeds = 1\n[axes]\nbeta = [3]\n')
    code = main(["sweep", "--config", str(f), "--out", str(tmp_path / "o"), "--address", "x:1"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "--executor ray" in err[0]


def test_plan_many_on_ray_equals_local(ray_cluster):
    """plan_many's colony chunks as Ray tasks: the same results as in this process (TGACO-plus,
    so each task also makes its queries' fields)."""
    starts = np.array([[0, 0, 0], [14, 0, 13], [16, 19, 9]])
    goals = np.array([[19, 19, 19], [0, 6, 19], [16, 18, 10]])
    kw = dict(algorithm="tgaco-plus", config={"n_ants": 5, "n_iters": 2}, seeds=[0, 1, 2])
    local = tj.plan_many("paper-20", starts, goals, **kw)
    on_ray = tj.plan_many("paper-20", starts, goals, executor="ray", **kw)
    for a, b in zip(local, on_ray, strict=True):
        assert a.objective == b.objective
        np.testing.assert_array_equal(a.path, b.path)
        np.testing.assert_array_equal(a.history["ant_steps"], b.history["ant_steps"])
