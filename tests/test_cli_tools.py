"""`tgaco config`, `tgaco params` and --config by name: the shipped configurations and keys."""

from __future__ import annotations

import subprocess
import sys
import tomllib

import pytest

from tgaco_jax import configs
from tgaco_jax.cli import main
from tgaco_jax.keys import key_table
from tgaco_jax.params import COLONY_DEFAULTS, PARAM_RANGES, Config


def run_cli(args, capsys):
    rc = main(args)
    out, err = capsys.readouterr()
    return rc, out, err


def test_config_list_names_every_shipped_file_with_its_first_comment(capsys):
    rc, out, _ = run_cli(["config", "list"], capsys)
    assert rc == 0
    lines = out.splitlines()
    assert [line.split()[0] for line in lines] == configs.names()
    assert {"table1", "table2", "tune", "tgaco", "aco"} <= set(configs.names())
    table1 = next(line for line in lines if line.startswith("table1 "))
    assert "Table 1 of the paper" in table1


def test_config_show_prints_the_file_and_init_copies_it(tmp_path, capsys):
    rc, out, _ = run_cli(["config", "show", "table1"], capsys)
    assert rc == 0 and tomllib.loads(out)["name"] == "table1"
    f = tmp_path / "mine.toml"
    rc, _, _ = run_cli(["config", "init", "table1", str(f)], capsys)
    assert rc == 0 and f.read_text() == out
    f.write_text("edited")
    rc, _, err = run_cli(["config", "init", "table1", str(f)], capsys)
    assert rc == 2 and "exists" in err and "--force" in err and f.read_text() == "edited"
    rc, _, _ = run_cli(["config", "init", "table1", str(f), "--force"], capsys)
    assert rc == 0 and f.read_text() == out


def test_an_unknown_config_name_is_one_line_listing_the_shipped_ones(capsys):
    rc, _, err = run_cli(["config", "show", "tabel1"], capsys)
    assert rc == 2 and len(err.strip().splitlines()) == 1
    assert "'tabel1'" in err and "table1" in err


def test_config_option_takes_a_shipped_name_from_anywhere(tmp_path, monkeypatch, capsys):
    """--config tgaco works outside a clone (the file comes from the package data)."""
    monkeypatch.chdir(tmp_path)
    rc, out, err = run_cli(
        ["plan", "--config", "tgaco", "--set", "n_ants=4", "--set", "n_iters=2"], capsys
    )
    assert rc in (0, 1), err
    rc, _, err = run_cli(["plan", "--config", "nothing-here"], capsys)
    assert rc == 2 and "no such file, and not a shipped configuration" in err


def test_params_lists_every_set_key_with_its_default_and_range(capsys):
    rc, out, _ = run_cli(["params"], capsys)
    assert rc == 0
    keys = [line.split()[0] for line in out.splitlines()[1:]]
    fields = [f.name for f in Config.__dataclass_fields__.values()]
    assert keys == [*PARAM_RANGES, "angle_unit", *fields]
    row = {r[0]: r for r in key_table()}
    assert row["beta"][1:4] == ("colony", f"{COLONY_DEFAULTS['beta']:g}", "[0, 50]")
    assert row["rho"][3] == "[0, 1]" and row["q"][3] == "(0, inf)"
    assert row["l_max"][1:3] == ("problem", "inf")
    assert row["pheromone"][1:4] == ("config", "node", "node | edge")
    assert row["postopt"][2:4] == ("false", "true | false")
    assert all(r[4] for r in key_table())  # every key has a meaning


def test_plan_help_names_the_set_keys(capsys):
    with pytest.raises(SystemExit):
        main(["plan", "--help"])
    out = " ".join(capsys.readouterr().out.split())  # argparse wraps the help text
    assert "tgaco params" in out and "turn_penalty" in out and "n_ants" in out


def test_the_parser_and_help_do_not_import_jax():
    """Building the parser (`tgaco --help`) imports neither JAX nor matplotlib."""
    code = (
        "import sys\n"
        "from tgaco_jax.cli import build_parser\n"
        "build_parser()\n"
        "print(sorted(m for m in ('jax', 'matplotlib') if m in sys.modules))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_plan_smooth_timed_writes_a_trajectory_within_its_limits(tmp_path, capsys):
    import csv
    import json

    csv_file, js = tmp_path / "t.csv", tmp_path / "t.json"
    args = ["plan", "--algorithm", "astar", "--smooth", "--v-max", "2", "--a-max", "1"]
    rc, out, err = run_cli([*args, "--csv", str(csv_file), "--json", str(js)], capsys)
    assert rc == 0, err
    assert "flight time (s)" in out and "verified: True" in out
    with csv_file.open() as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0]) == ["t", "x", "y", "z", "vx", "vy", "vz", "speed"]
    speeds = [float(r["speed"]) for r in rows]
    assert speeds[0] == 0.0 and speeds[-1] == 0.0 and max(speeds) <= 2.0 * (1 + 1e-9)
    timed = json.loads(js.read_text())["smoothing"]["timed"]
    assert timed["v_max"] == 2.0 and timed["a_max"] == 1.0
    assert timed["duration_s"] == pytest.approx(float(rows[-1]["t"]))


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--v-max", "2", "--a-max", "1"], "--v-max needs --smooth"),
        (["--smooth", "--v-max", "2"], "--v-max needs --a-max too"),
        (["--smooth", "--a-max", "1"], "--a-max needs --v-max too"),
        (["--smooth", "--v-max", "-2", "--a-max", "1"], "--v-max must be a finite number > 0"),
    ],
)
def test_plan_timed_flags_are_checked(extra, message, capsys):
    rc, _, err = run_cli(["plan", "--algorithm", "astar", *extra], capsys)
    assert rc == 2 and message in err and len(err.strip().splitlines()) == 1


def test_plot_panels_view_and_html(tmp_path, capsys):
    pytest.importorskip("plotly")
    png, html = tmp_path / "p.png", tmp_path / "p.html"
    args = ["plan", "--algorithm", "astar", "--plot", str(png), "--html", str(html)]
    rc, _, err = run_cli([*args, "--view", "35,-110"], capsys)
    assert rc == 0, err
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    text = html.read_text()
    assert "plotly" in text.lower() and "astar" in text
    rc, _, err = run_cli(["plan", "--view", "35", "--plot", str(png)], capsys)
    assert rc == 2 and "--view: expected two finite numbers 'elev,azim'" in err
    rc, _, err = run_cli(["plan", "--view", "35,10"], capsys)
    assert rc == 2 and "--view needs --plot" in err
    rc, _, err = run_cli(["plan", "--html", str(tmp_path / "p.txt")], capsys)
    assert rc == 2 and ".html" in err
