"""The `tgaco` command line end to end: tables, JSON, plots, exports and one-line errors."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tgaco_jax.cli import main
from tgaco_jax.maps import load_map
from tgaco_jax.metrics import check_path, path_metrics

FAST = ["--set", "n_ants=8", "--set", "n_iters=4"]


def run_cli(args, capsys):
    rc = main(args)
    out, err = capsys.readouterr()
    return rc, out, err


def test_plan_without_arguments_plans_tgaco_on_the_default_map(capsys):
    """`tgaco plan` alone: TGACO on paper-20, a readable table, exit 0."""
    rc, out, err = run_cli(["plan", *FAST], capsys)
    assert rc == 0, err
    assert "algorithm" in out and "tgaco" in out and "paper-20" in out
    for row in (
        "distance",
        "total angle (deg)",
        "attitude changes",
        "objective",
        "runtime (s)",
        "compile (s)",
    ):
        assert row in out


@pytest.mark.parametrize("algorithm", ["astar", "tgaco", "aco", "tgaco-plus", "optimal"])
def test_json_has_every_field_and_figures_come_from_the_path(tmp_path, capsys, algorithm):
    """--json: one object with the documented fields; its figures equal metrics of its path."""
    f = tmp_path / "r.json"
    rc, _, err = run_cli(
        ["plan", "--algorithm", algorithm, "--json", str(f), "--seed", "3", *FAST], capsys
    )
    assert rc == 0, err
    d = json.loads(f.read_text())
    for key in (
        "algorithm",
        "map",
        "start",
        "goal",
        "seed",
        "success",
        "path",
        "distance",
        "total_angle_deg",
        "turns",
        "objective",
        "runtime_s",
        "compile_s",
        "message",
        "rule",
        "problem",
        "params",
        "config",
        "environment",
    ):
        assert key in d, key
    assert d["algorithm"] == algorithm and d["map"] == "paper-20" and d["seed"] == 3
    md = load_map("paper-20")
    path = np.array(d["path"])
    assert d["success"] and path[0].tolist() == d["start"] and path[-1].tolist() == d["goal"]
    assert check_path(path, md.occupancy, md.start, md.goal, max_turn_deg=180.0) is None
    m = path_metrics(path, d["problem"]["lambda1"], d["problem"]["lambda2"])
    assert d["problem"]["max_turn_deg"] == 90.0 and d["rule"] == "strict"
    assert (d["params"] is None) == (algorithm in ("astar", "optimal"))
    assert d["distance"] == pytest.approx(m.distance, abs=1e-9)
    assert d["total_angle_deg"] == pytest.approx(m.total_angle_deg, abs=1e-9)
    assert d["turns"] == m.turns
    assert d["objective"] == pytest.approx(m.objective, rel=1e-7)
    assert "jax" in d["environment"] and "numpy" in d["environment"]


def test_plot_writes_a_png(tmp_path, capsys):
    """--plot writes a PNG file of the map and the path."""
    f = tmp_path / "p.png"
    rc, _, err = run_cli(["plan", "--algorithm", "astar", "--plot", str(f)], capsys)
    assert rc == 0, err
    assert f.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and f.stat().st_size > 10_000


def test_smooth_prints_before_after_and_writes_a_checked_csv(tmp_path, capsys):
    """--smooth --csv: before/after figures, a CSV trajectory that is verified collision-free."""
    from tgaco_jax.smooth import check_trajectory

    f = tmp_path / "t.csv"
    j = tmp_path / "r.json"
    rc, out, err = run_cli(
        ["plan", "--algorithm", "astar", "--smooth", "--csv", str(f), "--json", str(j)], capsys
    )
    assert rc == 0, err
    assert "length before/after" in out and "total turning (deg) before/after" in out
    traj = np.loadtxt(f, delimiter=",", skiprows=1)
    assert f.read_text().splitlines()[0] == "x,y,z" and traj.shape[1] == 3
    assert check_trajectory(traj, load_map("paper-20").occupancy) is None
    smoothing = json.loads(j.read_text())["smoothing"]
    assert smoothing["collision_free"] is True and smoothing["smoothed"] is True
    lo, hi = (np.array(v) for v in smoothing["extras"]["corridor"])
    assert lo.shape == hi.shape and lo.shape[1] == 3 and np.all(lo < hi)


def test_maps_lists_and_exports(tmp_path, capsys):
    """`tgaco maps` lists every built-in; --export writes a file that loads back identically."""
    rc, out, _ = run_cli(["maps"], capsys)
    assert rc == 0
    for name in ("paper-20", "paper-30", "paper-100", "walls-20", "walls-30"):
        assert name in out
    for suffix in (".npy", ".3dmap", ".npz"):
        f = tmp_path / f"m{suffix}"
        rc, _, err = run_cli(["maps", "--export", "walls-20", str(f)], capsys)
        assert rc == 0, err
        np.testing.assert_array_equal(load_map(str(f)).occupancy, load_map("walls-20").occupancy)


def test_plan_reads_a_map_file_with_the_papers_convention(tmp_path, capsys):
    """--free-is-one reads 1 = free, 0 = obstacle (paper §2.1)."""
    occ = np.zeros((6, 6, 6), bool)
    occ[2:4, 2:4, :] = True
    f = tmp_path / "m.npy"
    np.save(f, (~occ).astype(np.uint8))
    j = tmp_path / "r.json"
    rc, _, err = run_cli(
        ["plan", "--map", str(f), "--free-is-one", "--algorithm", "astar", "--json", str(j)], capsys
    )
    assert rc == 0, err
    assert check_path(np.array(json.loads(j.read_text())["path"]), occ) is None


def _bad_files(tmp_path):
    a2 = tmp_path / "flat.npy"
    np.save(a2, np.zeros((4, 4), bool))
    a3 = tmp_path / "odd.npy"
    np.save(a3, np.full((4, 4, 4), 7, np.int32))
    m = tmp_path / "bad.3dmap"
    m.write_text("voxel 4 4 4\n1 2 3\n1 two 3\n")
    t = tmp_path / "bad.toml"
    t.write_text("[params]\ngamma = 2\n")
    t2 = tmp_path / "bad2.toml"
    t2.write_text("[config]\nn_ants = 0\n")
    return a2, a3, m, t, t2


@pytest.mark.parametrize(
    "case, expect",
    [
        ("not3d", "3D"),
        ("notbool", "boolean-like"),
        ("bad3dmap", ":3:"),
        ("outside", "outside the map"),
        ("blocked", "blocked"),
        ("unknown_map", "paper-20"),
        ("unknown_option", "unrecognized arguments"),
        ("bad_cell", "three integers"),
        ("bad_algorithm", "invalid choice"),
        ("bad_param", "out of range"),
        ("bad_key", "unknown key"),
        ("toml_key", "gamma"),
        ("toml_value", "n_ants"),
        ("csv_without_smooth", "--csv needs --smooth"),
        ("corridor_without_plot", "--corridor needs --smooth and --plot"),
        ("huge_seed", "2**32"),
        ("json_folder", "is a folder"),
    ],
)
def test_bad_input_gives_one_line_on_stderr_and_exit_code_2(tmp_path, capsys, case, expect):
    """Every bad input: exit code 2, exactly one line on stderr naming the problem, no traceback."""
    a2, a3, m, t, t2 = _bad_files(tmp_path)
    md = load_map("paper-20")
    blocked = ",".join(str(v) for v in np.argwhere(md.occupancy)[0])
    args = {
        "not3d": ["plan", "--map", str(a2)],
        "notbool": ["plan", "--map", str(a3)],
        "bad3dmap": ["plan", "--map", str(m)],
        "outside": ["plan", "--start", "0,0,20"],
        "blocked": ["plan", "--goal", blocked],
        "unknown_map": ["plan", "--map", "paper-21"],
        "unknown_option": ["plan", "--fast"],
        "bad_cell": ["plan", "--start", "1,2"],
        "bad_algorithm": ["plan", "--algorithm", "dijkstra"],
        "bad_param": ["plan", "--set", "rho=2"],
        "bad_key": ["plan", "--set", "gamma=1"],
        "toml_key": ["plan", "--config", str(t)],
        "toml_value": ["plan", "--config", str(t2)],
        "csv_without_smooth": ["plan", "--csv", str(tmp_path / "x.csv")],
        "corridor_without_plot": ["plan", "--smooth", "--corridor"],
        "huge_seed": ["plan", "--seed", str(10**20)],
        "json_folder": ["plan", "--algorithm", "astar", "--json", str(tmp_path)],
    }[case]
    rc, out, err = run_cli(args, capsys)
    lines = err.strip().splitlines()
    assert rc == 2
    assert len(lines) == 1, err
    assert lines[0].startswith("tgaco: error:") and expect in lines[0]
    assert "Traceback" not in err


def test_console_script_runs_as_a_process(tmp_path):
    """The installed entry point: `python -m tgaco_jax.cli plan ...` exits 0 and 2 as it should."""
    ok = subprocess.run(
        [sys.executable, "-m", "tgaco_jax.cli", "plan", "--algorithm", "astar"],
        capture_output=True,
        text=True,
    )
    assert ok.returncode == 0 and "astar" in ok.stdout
    bad = subprocess.run(
        [sys.executable, "-m", "tgaco_jax.cli", "plan", "--nope"], capture_output=True, text=True
    )
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1


def test_shipped_configs_load(capsys):
    """configs/tgaco.toml and configs/aco.toml run through --config."""
    root = Path(__file__).resolve().parents[1]
    for name, alg in (("tgaco", "tgaco"), ("aco", "aco")):
        rc, out, err = run_cli(
            ["plan", "--algorithm", alg, "--config", str(root / "configs" / f"{name}.toml"), *FAST],
            capsys,
        )
        assert rc == 0, err


def test_a_bug_is_not_reported_as_bad_input(monkeypatch, capsys):
    """cli.main turns only the project's InputError (and OSError) into exit 2; a TypeError
    raised by a bug propagates with its traceback instead of posing as bad input."""
    import tgaco_jax.cli.plan

    def broken(*a, **k):
        raise TypeError("unsupported operand type(s) for +: 'int' and 'str'")

    monkeypatch.setattr(tgaco_jax.cli.plan, "plan", broken)
    with pytest.raises(TypeError, match="unsupported operand"):
        main(["plan", "--algorithm", "astar"])
    rc = main(["plan", "--algorithm", "astar", "--start", "99,0,0"])
    assert rc == 2 and "outside the map" in capsys.readouterr().err
