"""Sweeps: one compile, every run equal to a single plan, sharding, chunks, resume, bad input."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from _maps import SMALL_SWEEP_TOML

from tgaco_jax.api import plan
from tgaco_jax.batch import load_sweep_config, run_memory_bytes, sweep
from tgaco_jax.cli import main
from tgaco_jax.params import Config

ROOT = Path(__file__).resolve().parents[1]
CFG = Config(n_ants=6, n_iters=4)
SETS = [{"alpha": 1.0}, {"alpha": 2.0, "beta": 5.0}, {"rho": 0.5, "max_turn_deg": 45.0}]
SEEDS = [0, 7]


def _occ():
    occ = np.zeros((8, 8, 6), bool)
    occ[3:5, 0:6, 0:5] = True
    occ[5:7, 3:8, 1:6] = True
    return occ


def _assert_same(a, b):
    """Same path and metrics; float32 histories equal up to rounding (FMA contraction may
    differ between two compiled programs)."""
    assert a.success == b.success
    np.testing.assert_array_equal(a.path, b.path)
    assert a.objective == b.objective
    for k in a.history:
        np.testing.assert_allclose(a.history[k], b.history[k], rtol=1e-6)


@pytest.mark.parametrize("width, budget_mb", [(1, 2048), (2, 2048), (0, 2048), (1, 0.2)])
def test_every_sweep_run_equals_a_single_plan(width, budget_mb):
    """Run i of a sweep (any vmap width, one or several runs a chunk) gives plan()'s path."""
    occ = _occ()
    many = SETS * 4  # 24 runs: chunks of several runs per device (the lax.map path)
    res = sweep(
        occ,
        (0, 0, 0),
        (7, 7, 5),
        many,
        SEEDS,
        CFG,
        width=width,
        budget_mb=budget_mb,
        progress=False,
    )
    assert res.chunk_size > 1 or budget_mb < 1
    assert len(res.results) == len(many) * len(SEEDS)
    for i, r in enumerate(res.results):
        single = plan(
            occ,
            (0, 0, 0),
            (7, 7, 5),
            params=many[res.set_index[i]],
            config=CFG,
            seed=int(res.seeds[i]),
        )
        _assert_same(r, single)


def test_sweep_compiles_once_for_new_parameter_values():
    """A second sweep with other values (same shape, config, chunking) does not retrace."""
    occ = _occ()
    sweep(occ, (0, 0, 0), (7, 7, 5), SETS, SEEDS, CFG, progress=False)
    other = [{"alpha": 3.0, "beta": 2.0}, {"rho": 0.9}, {"l_max": 30.0}]
    again = sweep(occ, (0, 0, 0), (7, 7, 5), other, [1, 2], CFG, progress=False)
    assert again.traces == 0 and again.compile_s == 0.0


def test_two_cpu_devices_shard_the_batch_and_agree_with_single_plans(tmp_path):
    """With 2 forced CPU devices the sweep shards over both and every run still equals plan()
    (one device) bit for bit, histories included: the device count changes no result."""
    code = textwrap.dedent(
        """
        import json, sys, numpy as np, jax
        from tgaco_jax.batch import sweep
        from tgaco_jax.api import plan
        from tgaco_jax.params import Config
        occ = np.zeros((8, 8, 6), bool); occ[3:5, 0:6, 0:5] = True
        cfg = Config(n_ants=6, n_iters=4)
        sets = [{"alpha": 1.0}, {"beta": 5.0}, {"rho": 0.5}]
        out = {"devices": len(jax.devices())}
        for w in (1, 0):
            r = sweep(occ, (0, 0, 0), (7, 7, 5), sets, [0, 1, 2], cfg, width=w, progress=False)
            out[f"n_devices_{w}"] = r.n_devices
            singles = [plan(occ, (0, 0, 0), (7, 7, 5), params=sets[r.set_index[i]], config=cfg,
                            seed=int(r.seeds[i])) for i in range(len(r.results))]
            out[f"equal_{w}"] = all(  # bit for bit: path, objective and every history
                np.array_equal(x.path, y.path) and x.objective == y.objective
                and all(np.array_equal(x.history[k], y.history[k]) for k in y.history)
                for x, y in zip(r.results, singles))
        print(json.dumps(out))
        """
    )
    env = dict(
        os.environ, XLA_FLAGS="--xla_force_host_platform_device_count=2", JAX_PLATFORMS="cpu"
    )
    p = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300
    )
    assert p.returncode == 0, p.stderr[-2000:]
    out = json.loads(p.stdout.strip().splitlines()[-1])
    assert out == {
        "devices": 2,
        "n_devices_1": 2,
        "equal_1": True,
        "n_devices_0": 2,
        "equal_0": True,
    }


def test_chunks_are_written_atomically_and_resume_skips_them(tmp_path):
    """Each chunk lands as one JSON file; a resumed sweep reads them back and runs nothing again."""
    occ = _occ()
    out = tmp_path / "sw"
    first = sweep(occ, (0, 0, 0), (7, 7, 5), SETS, SEEDS, CFG, out_dir=out, progress=False)
    chunks = sorted(out.glob("runs_*.json"))
    assert len(chunks) == first.n_chunks and (out / "manifest.json").exists()
    assert not list(out.glob(".*.tmp"))
    # runs.csv: one row a run, the parameters, the seed and the figures of each run
    import csv

    with (out / "runs.csv").open() as fh:
        table = list(csv.DictReader(fh))
    assert len(table) == len(first.results) == len(SETS) * len(SEEDS)
    for row, r, k, seed in zip(table, first.results, first.set_index, first.seeds, strict=True):
        assert int(row["seed"]) == int(seed) and int(row["set"]) == int(k)
        for name, v in first.spec.param_sets[int(k)].items():
            assert float(row[name]) == pytest.approx(float(v))
        assert row["success"] == str(r.success)
        if r.success:
            assert float(row["objective"]) == pytest.approx(r.objective, rel=1e-12)
            assert int(row["turns"]) == r.turns
        else:
            assert row["objective"] == "" and row["distance"] == ""
    # simulate an interruption: drop the last chunk, then resume
    chunks[-1].unlink()
    again = sweep(
        occ, (0, 0, 0), (7, 7, 5), SETS, SEEDS, CFG, out_dir=out, resume=True, progress=False
    )
    assert again.traces == 0  # the cached executable ran only the missing chunk
    for a, b in zip(first.results, again.results, strict=True):
        np.testing.assert_array_equal(a.path, b.path)
        assert a.objective == b.objective
    with pytest.raises(ValueError, match="--resume"):
        sweep(occ, (0, 0, 0), (7, 7, 5), SETS, SEEDS, CFG, out_dir=out, progress=False)
    with pytest.raises(ValueError, match="different sweep"):
        sweep(
            occ,
            (0, 0, 0),
            (7, 7, 5),
            SETS,
            [0, 1, 2],
            CFG,
            out_dir=out,
            resume=True,
            progress=False,
        )


def test_resume_with_other_chunking_or_another_map_never_mixes_results(tmp_path):
    """Resuming with another width/budget puts every stored run back in its own slot; the
    same sweep on an edited map is a different sweep."""
    occ = _occ()
    out = tmp_path / "sw"
    many = SETS * 3
    first = sweep(occ, (0, 0, 0), (7, 7, 5), many, SEEDS, CFG, width=3, out_dir=out, progress=False)
    files = sorted(out.glob("runs_*.json"))
    for f in files[len(files) // 2 :]:
        f.unlink()
    again = sweep(
        occ,
        (0, 0, 0),
        (7, 7, 5),
        many,
        SEEDS,
        CFG,
        width=1,
        out_dir=out,
        resume=True,
        progress=False,
    )
    for a, b in zip(first.results, again.results, strict=True):
        np.testing.assert_array_equal(a.path, b.path)
    edited = occ.copy()
    edited[1, 1, 1] = True
    with pytest.raises(ValueError, match="different sweep"):
        sweep(
            edited, (0, 0, 0), (7, 7, 5), many, SEEDS, CFG, out_dir=out, resume=True, progress=False
        )


def test_sweep_takes_a_config_dict_and_checks_seeds_and_budget():
    """config may be a dict (merged into the preset, as for plan); bad seeds/budgets are errors."""
    occ = _occ()
    r = sweep(occ, (0, 0, 0), (7, 7, 5), [{}], [0], {"n_ants": 4, "n_iters": 2}, progress=False)
    assert r.spec.config.n_ants == 4 and r.results[0].success
    for bad in ([1.7], [-1], [2**32]):
        with pytest.raises(ValueError, match="seed"):
            sweep(occ, (0, 0, 0), (7, 7, 5), [{}], bad, CFG, progress=False)
    for budget in (0, float("inf"), float("nan")):
        with pytest.raises(ValueError, match="budget"):
            sweep(occ, (0, 0, 0), (7, 7, 5), [{}], [0], CFG, budget_mb=budget, progress=False)


def test_memory_budget_splits_into_chunks_and_refuses_what_cannot_fit():
    """A tight budget gives more chunks with the same results; a budget below one run is an error."""
    occ = _occ()
    per_run_mb = run_memory_bytes(occ.shape, CFG) / 2**20
    wide = sweep(occ, (0, 0, 0), (7, 7, 5), SETS, SEEDS, CFG, width=0, progress=False)
    tight = sweep(
        occ,
        (0, 0, 0),
        (7, 7, 5),
        SETS,
        SEEDS,
        CFG,
        width=0,
        budget_mb=2.5 * per_run_mb,
        progress=False,
    )
    assert tight.n_chunks > wide.n_chunks == 1
    for a, b in zip(wide.results, tight.results, strict=True):
        assert a.objective == b.objective
    with pytest.raises(ValueError, match="more than the memory budget"):
        sweep(
            occ, (0, 0, 0), (7, 7, 5), SETS, SEEDS, CFG, budget_mb=0.5 * per_run_mb, progress=False
        )


def _write(tmp_path, text):
    f = tmp_path / "s.toml"
    f.write_text(textwrap.dedent(text))
    return f


@pytest.mark.parametrize(
    "body, message",
    [
        ("[axes]\ngamma = [1, 2]\n", "axis 'gamma' is not a parameter"),
        ("[axes]\nrho = [0.5, 1.5]\n", "out of range"),
        ("[axes]\nalpha = []\n", "axis 'alpha' is empty"),
        ('mode = "spiral"\n[axes]\nalpha = [1]\n', "mode 'spiral' is not allowed"),
        ("seeds = 0\n[axes]\nalpha = [1]\n", "seeds must be"),
        ("[config]\nn_ants = -1\n[axes]\nalpha = [1]\n", "n_ants"),
        ("colour = 1\n", "unknown key 'colour'"),
    ],
)
def test_bad_sweep_files_name_the_problem_before_anything_compiles(tmp_path, body, message):
    """Each bad sweep file is one ValueError naming the file and the key."""
    f = _write(tmp_path, 'map = "paper-20"\n' + body)
    with pytest.raises(ValueError, match=message) as e:
        load_sweep_config(f)
    assert str(f) in str(e.value)


def test_shipped_table_configs_describe_the_paper_tables():
    """table1: 15 sets (α, β, ρ one at a time around 1, 5, 0.5) × 10 seeds; table2: two objectives."""
    t1 = load_sweep_config(ROOT / "configs" / "table1.toml")
    assert t1.n_runs == 150 and t1.map == "paper-20"
    assert [s["alpha"] for s in t1.param_sets[:5]] == [1, 2, 3, 4, 5]
    assert all(s["beta"] == 5 and s["rho"] == 0.5 for s in t1.param_sets[:5])
    assert [s["rho"] for s in t1.param_sets[10:]] == [0.2, 0.4, 0.5, 0.6, 0.8]
    t2 = load_sweep_config(ROOT / "configs" / "table2.toml")
    assert [(s["lambda1"], s["lambda2"]) for s in t2.param_sets] == [(1.0, 0.0), (0.8, 0.2)]


def test_cli_sweep_writes_summary_and_resumes(tmp_path, capsys):
    """`tgaco sweep` writes manifest, chunks and summary.md; --resume reuses them; bad files exit 2."""
    f = _write(tmp_path, SMALL_SWEEP_TOML)
    out = tmp_path / "out"
    assert main(["sweep", "--config", str(f), "--out", str(out), "--no-progress"]) == 0
    text = (out / "summary.md").read_text()
    assert "beta=3" in text and "beta=9" in text
    assert main(["sweep", "--config", str(f), "--out", str(out), "--no-progress", "--resume"]) == 0
    capsys.readouterr()
    bad = _write(tmp_path, 'map = "paper-20"\n[axes]\nfoo = [1]\n')
    assert main(["sweep", "--config", str(bad), "--out", str(tmp_path / "o2")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "foo" in err[0]
