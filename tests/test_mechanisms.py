"""The paired test of experiments/mechanisms.py (exact Wilcoxon signed-rank), by hand."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "experiments" / "mechanisms.py"


@pytest.fixture(scope="module")
def wilcoxon():
    spec = importlib.util.spec_from_file_location("mechanisms", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.wilcoxon_exact


def test_all_pairs_one_way_give_the_smallest_p(wilcoxon):
    p, n = wilcoxon(range(1, 11), [0] * 10)
    assert n == 10 and p == pytest.approx(2 / 1024)


def test_mixed_signs_by_hand(wilcoxon):
    # ranks 1..4, W+ = 1 + 3 = 4 against a mean of 5: every pattern but W = 5 ({1,4}, {2,3})
    assert wilcoxon([1, -2, 3, -4], [0] * 4) == (pytest.approx(14 / 16), 4)


def test_ties_zeros_and_failures(wilcoxon):
    # a zero difference is dropped; two failures (inf, inf) are a tie; one failure ranks highest
    assert wilcoxon([math.inf, 1, 2], [1, 1, 1]) == (pytest.approx(0.5), 2)
    assert wilcoxon([math.inf, math.inf], [math.inf, math.inf]) == (1.0, 0)
    p, n = wilcoxon([2, 2, 2, 2, 2], [1, 1, 1, 1, 1])  # five tied positive differences
    assert n == 5 and p == pytest.approx(2 / 32)
