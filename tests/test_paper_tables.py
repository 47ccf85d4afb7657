"""experiments/paper_tables.py end to end: --quick writes Tables 1 and 2 (md, json, png)."""

from __future__ import annotations

import json
import statistics
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "experiments" / "paper_tables.py"


@pytest.fixture(scope="module")
def quick_out(tmp_path_factory) -> Path:
    """The output folder of one ``--quick`` run (6 ants, 3 iterations, 2 seeds)."""
    out = tmp_path_factory.mktemp("paper_tables")
    proc = subprocess.run(
        [
            sys.executable,
            str(SCRIPT),
            "--quick",
            "--out",
            str(out),
            "--no-progress",
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return out


def test_quick_run_writes_every_output(quick_out):
    """The two tables, their JSON records and the Table 1 figure are written."""
    for name in ("table1.md", "table2.md", "table1.json", "table2.json"):
        assert (quick_out / name).stat().st_size > 0, name
    png = quick_out / "figures" / "table1_params.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_table1_has_the_papers_layout(quick_out):
    """Rows α / β / ρ, each followed by our mean path length and the paper's."""
    md = (quick_out / "table1.md").read_text()
    lines = md.splitlines()
    assert lines[0].startswith("# Table 1")
    assert "python experiments/paper_tables.py --quick" in md  # the command that made it
    for sym, values, paper in (
        (
            "α",
            "| **1** | **2** | **3** | **4** | **5** |",
            "| 35.25 | 36.13 | 36.34 | 36.68 | 36.82 |",
        ),
        (
            "β",
            "| **1** | **3** | **5** | **7** | **9** |",
            "| 42.55 | 36.83 | 35.87 | 34.81 | 34.01 |",
        ),
        (
            "ρ",
            "| **0.2** | **0.4** | **0.5** | **0.6** | **0.8** |",
            "| 34.84 | 34.97 | 35.43 | 35.33 | 36.13 |",
        ),
    ):
        i = next(k for k, line in enumerate(lines) if line.startswith(f"| **{sym}** |"))
        assert lines[i].endswith(values)
        assert lines[i + 1].startswith("| Mean path length (ours) |")
        assert lines[i + 2] == "| Mean path length (paper) " + paper
        # ours: mean ± sample std of the successful runs' distance of each set, recomputed
        # here from table1.json's runs (an independent tally of the same records)
        doc = json.loads((quick_out / "table1.json").read_text())
        name = {"α": "alpha", "β": "beta", "ρ": "rho"}[sym]
        cells = [c.strip() for c in lines[i + 1].split("|")[2:-1]]
        for cell, v in zip(cells, values.strip("| ").split(" | "), strict=True):
            dist = [
                r["distance"]
                for r in doc["runs"]
                if r["label"] == f"{name}={v.strip('*')}" and r["success"]
            ]
            assert dist, (sym, v)
            mean, sd = statistics.fmean(dist), statistics.stdev(dist) if len(dist) > 1 else 0.0
            assert cell == f"{mean:.2f} ± {sd:.2f}", cell


def test_table1_is_one_compilation(quick_out):
    """The whole Table 1 sweep (15 sets × 2 seeds) traces the batched program once."""
    doc = json.loads((quick_out / "table1.json").read_text())
    assert doc["timing"]["n_compiles"] == 1
    assert len(doc["runs"]) == 15 * 2
    assert {r["seed"] for r in doc["runs"]} == {0, 1}
    assert doc["sweep"]["config"]["n_ants"] == 6 and doc["sweep"]["config"]["n_iters"] == 3
    assert doc["environment"]["devices"]
    assert "**1**" in (quick_out / "table1.md").read_text()


def test_table2_has_both_objectives_beside_the_paper(quick_out):
    """Distance-only and comprehensive rows, ours and the paper's, with every run recorded."""
    md = (quick_out / "table2.md").read_text()
    assert (
        "| Functions | Total Distance Mean | Total Angle Mean | Average Number of UAV Attitude Changes |"
        in md
    )
    assert "| Optimal path distance, paper | 33.81 | 376.5 | 12 |" in md
    assert "| Optimal path comprehensive, paper | 33.85 | 256.5 | 8 |" in md
    doc = json.loads((quick_out / "table2.json").read_text())
    assert len(doc["runs"]) == 2 * 2
    assert {(r["params"]["lambda1"], r["params"]["lambda2"]) for r in doc["runs"]} == {
        (1.0, 0.0),
        (0.8, 0.2),
    }
